#include "sim/sensors/demo_world.hpp"

#include <cmath>
#include <numbers>

namespace cocarry::sim {

namespace {

Eigen::Isometry3d at(const Eigen::Vector3d& p) { return Eigen::Isometry3d(Eigen::Translation3d(p)); }

// A cylinder part spanning a to b.
BodyPart segment(const std::string& name, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius_m,
                 Rgb rgb) {
  BodyPart part;
  part.name = name;
  part.shape.kind = ShapeKind::cylinder;
  part.shape.size_m = Eigen::Vector3d(radius_m, radius_m, (b - a).norm());
  part.rgb = rgb;
  part.T_world_part = at(0.5 * (a + b));
  part.T_world_part.rotate(Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), b - a));
  return part;
}

BodyPart box(const std::string& name, const Eigen::Vector3d& centre, const Eigen::Vector3d& size, Rgb rgb) {
  BodyPart part;
  part.name = name;
  part.shape.kind = ShapeKind::box;
  part.shape.size_m = size;
  part.rgb = rgb;
  part.T_world_part = at(centre);
  return part;
}

}  // namespace

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

WorldGroundTruth make_demo_carry_world(double t_s, const DemoCarryParams& p) {
  WorldGroundTruth gt;
  gt.stamp_s = t_s;
  // Room 12 m x 5 m with obstacle disks beside the path.
  const double hx = 6.0, hy = 2.5;
  gt.walls = {{{-hx, -hy}, {hx, -hy}, 0.1, 1.2},
              {{hx, -hy}, {hx, hy}, 0.1, 1.2},
              {{hx, hy}, {-hx, hy}, 0.1, 1.2},
              {{-hx, hy}, {-hx, -hy}, 0.1, 1.2}};
  gt.obstacles = {{{0.5, 1.2}, 0.25, 0.8}, {{1.5, -1.1}, 0.25, 0.8}, {{3.5, 0.9}, 0.3, 0.8}};

  const double cx = p.start_x_m + p.speed_m_s * t_s;  // table centre x
  // Table: top upper surface at 0.72 m, robot at the -x end, person at the +x end.
  TableGroundTruth& table = gt.table;
  table.T_world_table = at({cx, 0, table.height_m});
  table.parts.push_back(box("table_top", {cx, 0, table.height_m - 0.5 * table.top_thickness_m},
                            {table.length_m, table.width_m, table.top_thickness_m}, {170, 110, 60}));
  const double lx = 0.5 * table.length_m - 0.06, ly = 0.5 * table.width_m - 0.06;
  int leg = 0;
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d foot(cx + sx * lx, sy * ly, 0.0);
      table.leg_feet_world_m[static_cast<std::size_t>(leg++)] = foot;
      table.parts.push_back(segment("table_leg_" + std::to_string(leg), foot,
                                    foot + Eigen::Vector3d(0, 0, table.height_m - table.top_thickness_m),
                                    table.leg_radius_m, {60, 60, 60}));
    }

  // Person walking at the +x end, facing +x, hands behind on the table's edge.
  HumanGroundTruth& human = gt.human;
  const double hxp = cx + 0.5 * table.length_m + 0.3;
  human.T_world_human = at({hxp, 0, 0});
  const double phase = 2.0 * std::numbers::pi * 0.9 * t_s;  // ~0.9 strides per second
  const Rgb trousers{40, 50, 90}, shirt{180, 40, 40}, skin{220, 180, 150};
  for (int side = 0; side < 2; ++side) {
    const double y = side == 0 ? 0.1 : -0.1;
    const double swing = 0.25 * std::sin(phase + side * std::numbers::pi);
    const Eigen::Vector3d hip(hxp, y, 0.9), knee(hxp + 0.5 * swing, y, 0.47), ankle(hxp + swing, y, 0.05);
    human.parts.push_back(
        segment(side == 0 ? "human_left_thigh" : "human_right_thigh", hip, knee, 0.07, trousers));
    human.parts.push_back(
        segment(side == 0 ? "human_left_shin" : "human_right_shin", knee, ankle, 0.055, trousers));
  }
  human.parts.push_back(box("human_trunk", {hxp, 0, 1.2}, {0.22, 0.4, 0.6}, shirt));
  BodyPart head;
  head.name = "human_head";
  head.shape.kind = ShapeKind::sphere;
  head.shape.size_m = Eigen::Vector3d::Constant(0.11);
  head.rgb = skin;
  head.T_world_part = at({hxp, 0, 1.65});
  human.parts.push_back(head);
  for (int side = 0; side < 2; ++side) {
    const double y = side == 0 ? 0.24 : -0.24;
    const Eigen::Vector3d shoulder(hxp, y, 1.45), elbow(hxp - 0.1, y, 1.1),
        hand(cx + 0.5 * table.length_m - 0.03, side == 0 ? 0.2 : -0.2, table.height_m + 0.02);
    human.hand_world_m[static_cast<std::size_t>(side)] = hand;
    human.parts.push_back(
        segment(side == 0 ? "human_left_upper_arm" : "human_right_upper_arm", shoulder, elbow, 0.045, shirt));
    human.parts.push_back(
        segment(side == 0 ? "human_left_forearm" : "human_right_forearm", elbow, hand, 0.04, skin));
  }

  // Robot at the -x end: base, trunk, torso, head, two arms gripping the table edge.
  RobotGroundTruth& robot = gt.robot;
  const double bx = cx - 0.5 * table.length_m - 0.55;
  robot.T_world_base = at({bx, 0, 0});
  robot.T_world_base_laser = at({bx + 0.25, 0, 0.24});
  robot.T_world_chest_laser = at({bx + 0.05, 0, 1.0});
  const Rgb grey{90, 90, 95}, white{230, 230, 230};
  robot.links.push_back(box("base", {bx, 0, 0.15}, {0.6, 0.45, 0.3}, grey));
  robot.links.push_back(box("trunk", {bx - 0.1, 0, 0.6}, {0.12, 0.2, 0.6}, grey));
  robot.links.push_back(box("torso", {bx, 0, 1.05}, {0.2, 0.36, 0.35}, white));
  const Eigen::Vector3d eye(bx + 0.05, 0, p.camera_height_m);
  robot.links.push_back(box("head", eye, {0.12, 0.28, 0.08}, {20, 20, 20}));
  const Eigen::Vector3d target =
      eye + Eigen::Vector3d(std::cos(p.head_tilt_rad), 0, -std::sin(p.head_tilt_rad));
  robot.T_world_camera = look_at(eye, target);
  for (int side = 0; side < 2; ++side) {
    const double y = side == 0 ? 0.23 : -0.23;
    const Eigen::Vector3d shoulder(bx, y, 1.15), elbow(bx + 0.12, y, 0.9),
        hand(cx - 0.5 * table.length_m + 0.02, side == 0 ? 0.22 : -0.22, table.height_m + 0.02);
    const std::string s = side == 0 ? "left_" : "right_";
    robot.links.push_back(segment(s + "upper_arm", shoulder, elbow, 0.04, white));
    robot.links.push_back(segment(s + "forearm", elbow, hand - Eigen::Vector3d(0.08, 0, 0), 0.035, white));
    robot.links.push_back(box(s + "hand", hand - Eigen::Vector3d(0.04, 0, 0), {0.1, 0.05, 0.08}, grey));
    robot.T_world_hand[static_cast<std::size_t>(side)] = at(hand);
  }
  return gt;
}

}  // namespace cocarry::sim
