// Arm compliance plus base following, closed loop: the human drags the lifted table
// along a straight line and a 90 degree turn; the robot's hands are coupled to the
// table's handles by stiff springs. The servos are the minimal model of servo_model.hpp
// and the base integrates its command; test_control_world.cpp is the same in sim/world.
#include <gtest/gtest.h>

#include <cmath>

#include "core/control/carry_controller.hpp"
#include "tests/core/control/servo_model.hpp"
#include "tests/core/control/test_arm.hpp"

namespace cocarry {
namespace {

struct Planar {
  double x = 0, y = 0, yaw = 0;
  Eigen::Isometry3d iso() const {
    return Eigen::Translation3d(x, y, 0) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  }
};

// The table's pose over time (world = base frame at lift time): 1.2 m straight ahead at
// 0.3 m/s, then a left turn of 90 degrees on a 1 m radius at the same speed, then rest.
Planar table_pose(double t) {
  constexpr double kV = 0.3, kStraight = 1.2, kRadius = 1.0;
  const double s = kV * t;
  if (s <= kStraight) return {s, 0, 0};
  const double a = std::min((s - kStraight) / kRadius, M_PI / 2);
  return {kStraight + kRadius * std::sin(a), kRadius * (1 - std::cos(a)), a};
}

TEST(Drag, LineAndTurnKeepHandsNearGraspPose) {
  const RobotModel model = test::test_robot();
  CarryController controller(model);
  test::ServoArmModel arm[2] = {{model.left_arm, test::carry_posture(Side::left)},
                                {model.right_arm, test::carry_posture(Side::right)}};
  CarryControlInput in;
  in.T_torso_left_target = forward_kinematics(model.left_arm, arm[0].q);
  in.T_torso_right_target = forward_kinematics(model.right_arm, arm[1].q);
  in.left_compliance = in.right_compliance = kCarryCompliance;
  in.follow_base = true;
  const Eigen::Isometry3d T_base_torso = model.T_base_torso(0, 0);
  // Handles in the table frame = hand positions at lift time (table frame = world then).
  const Eigen::Vector3d handle[2] = {T_base_torso * in.T_torso_left_target.translation(),
                                     T_base_torso * in.T_torso_right_target.translation()};
  const Eigen::Vector3d grasp_torso[2] = {in.T_torso_left_target.translation(),
                                          in.T_torso_right_target.translation()};

  constexpr double kDt = 0.001, kSpring = 1500, kMaxForce = 40;
  Planar base;
  CarryControlOutput out;
  double max_hand_offset = 0, max_force = 0;
  for (int k = 0; k < static_cast<int>(14.0 / kDt); ++k) {
    const double t = k * kDt;
    for (int i = 0; i < kArmDof; ++i) {
      in.q_left_rad[i] = arm[0].q[i];
      in.q_right_rad[i] = arm[1].q[i];
    }
    ASSERT_NE(controller.update(in, out), ControlStatus::invalid_input);
    const Eigen::Isometry3d T_world_table = table_pose(t).iso();
    const Eigen::Isometry3d T_world_torso = base.iso() * T_base_torso;
    for (int a = 0; a < 2; ++a) {
      const Eigen::Vector3d hand_w = T_world_torso * arm[a].hand().translation();
      Eigen::Vector3d f_w = kSpring * (T_world_table * handle[a] - hand_w);
      if (f_w.norm() > kMaxForce) f_w *= kMaxForce / f_w.norm();
      max_force = std::max(max_force, f_w.norm());
      Vector6d wrench = Vector6d::Zero();
      wrench.head<3>() = T_world_torso.linear().transpose() * f_w;
      arm[a].step(a == 0 ? out.left : out.right, wrench, kDt);
      max_hand_offset = std::max(max_hand_offset, (arm[a].hand().translation() - grasp_torso[a]).norm());
    }
    const Eigen::Vector2d v =
        Eigen::Rotation2Dd(base.yaw) * Eigen::Vector2d(out.base.vx_m_s, out.base.vy_m_s);
    base.x += v.x() * kDt;
    base.y += v.y() * kDt;
    base.yaw += out.base.wz_rad_s * kDt;
  }
  const Planar end = table_pose(14.0);
  std::printf(
      "drag: max hand offset %.3f m, max force %.1f N, base end (%.2f, %.2f, %.2f rad), table (%.2f, %.2f, "
      "%.2f)\n",
      max_hand_offset, max_force, base.x, base.y, base.yaw, end.x, end.y, end.yaw);
  EXPECT_LT(max_hand_offset, 0.25);  // measured 0.20 m at the end of the turn
  // The base ends where the table puts it: same pose relative to the table as at lift.
  EXPECT_NEAR(base.yaw, end.yaw, 0.15);
  EXPECT_LT(std::hypot(base.x - end.x, base.y - end.y), 0.15);
}

}  // namespace
}  // namespace cocarry
