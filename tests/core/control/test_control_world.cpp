// The carry controller in the simulated world (sim/world): the human leads the lifted
// table along parcours 1 (a straight line, a 90 degree left turn, a second line) and
// parcours 2 (two gates, a 90 and a 180 degree turn); the robot follows with arm
// compliance (x, y, yaw) and base following only, in the carry task's grasp posture. The
// robot loop (carry_world.hpp) uses device data only (encoders, servo loads, trunk,
// torso); ground truth is read for judging.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "tests/core/control/carry_world.hpp"

namespace cocarry {
namespace {

struct DragTrial {
  sim::WorldScore score;
  sim::HumanPhase human_phase = sim::HumanPhase::wait_for_grasp;
  double max_hand_displacement_m = 0;  // hands vs their lift-time position, base frame, while following
  double max_hand_drop_m = 0;          // the same, downward only: the table's weight held in z
  double max_hand_line_turn_rad = 0;   // rotation of the line between the hands vs lift time
  double walk_s = 0;
  int invalid_cycles = 0;
  double end_s = 0;
};

DragTrial run_drag(const std::string& parcours, double max_s, const CarryControllerParams& control = {}) {
  test::CarryWorld cw(parcours, test::carry_posture_params(), control);
  cw.follow_base = true;
  DragTrial r;
  const bool verbose = std::getenv("COCARRY_VERBOSE") != nullptr;
  Eigen::Vector3d hand_lift[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double line_lift = 0;
  bool following = false;
  const sim::World& world = cw.world();
  for (long step = 0; world.now_s() < max_s; ++step) {
    cw.step();
    if (cw.stage() != test::CarryStage::carrying) continue;
    // Judged on ground truth: the hands in the base frame against the lift-time pose.
    const Eigen::Vector3d left = cw.hand_in_base(Side::left), right = cw.hand_in_base(Side::right);
    if (!following) {
      following = true;
      hand_lift[0] = left;
      hand_lift[1] = right;
      line_lift = cw.hand_line_yaw();
    }
    r.max_hand_displacement_m =
        std::max({r.max_hand_displacement_m, (left - hand_lift[0]).norm(), (right - hand_lift[1]).norm()});
    r.max_hand_drop_m =
        std::max({r.max_hand_drop_m, hand_lift[0].z() - left.z(), hand_lift[1].z() - right.z()});
    r.max_hand_line_turn_rad = std::max(r.max_hand_line_turn_rad, std::abs(cw.hand_line_yaw() - line_lift));
    if (world.human().phase() == sim::HumanPhase::walk) r.walk_s += world.dt_s();
    if (verbose && step % 500 == 0) {
      const CarryControlOutput& out = cw.output();
      std::printf(
          "t=%6.2f human=%s base=(%.2f %.2f %.2f) cmd=(%.2f %.2f %.2f) d=(%.3f %.3f %.3f) F=%.1f\n",
          world.now_s(), sim::to_string(world.human().phase()), world.base().x_m(), world.base().y_m(),
          world.base().yaw_rad(), out.base.vx_m_s, out.base.vy_m_s, out.base.wz_rad_s,
          out.base_status.displacement_m.x(), out.base_status.displacement_m.y(),
          out.base_status.displacement_rad,
          (world.human_grip(0).force_on_table_n + world.human_grip(1).force_on_table_n).head<2>().norm());
    }
    const sim::HumanPhase hp = world.human().phase();
    if (hp == sim::HumanPhase::at_goal || hp == sim::HumanPhase::lower) break;
  }
  r.score = world.score();
  r.human_phase = world.human().phase();
  r.end_s = world.now_s();
  r.invalid_cycles = cw.invalid_cycles();
  return r;
}

class ControlWorld : public ::testing::TestWithParam<const char*> {};

TEST_P(ControlWorld, HumanDragsRobotToTheGoal) {
  const DragTrial r = run_drag(GetParam(), 200.0);
  std::printf("%s drag: end %.1f s (human %s), walked %.1f s, waypoints", GetParam(), r.end_s,
              sim::to_string(r.human_phase), r.walk_s);
  for (double w : r.score.waypoint_times_s) std::printf(" %.1f", w);
  std::printf(
      " s, max hand displacement %.3f m (drop %.3f m, hand line turned %.3f rad), grip stretch %.3f m, lost "
      "grip "
      "%d, collisions %zu, force peak %.1f mean %.1f N\n",
      r.max_hand_displacement_m, r.max_hand_drop_m, r.max_hand_line_turn_rad, r.score.max_grip_stretch_m,
      r.score.robot_lost_grip, r.score.collisions.size(), r.score.peak_interaction_force_n,
      r.score.mean_interaction_force_n);
  EXPECT_EQ(r.invalid_cycles, 0);
  EXPECT_FALSE(r.score.robot_lost_grip);
  EXPECT_TRUE(r.human_phase == sim::HumanPhase::at_goal || r.human_phase == sim::HumanPhase::lower)
      << sim::to_string(r.human_phase);
  ASSERT_FALSE(r.score.waypoint_times_s.empty());
  for (double w : r.score.waypoint_times_s) EXPECT_GT(w, 0.0);  // every waypoint (the turns) passed
  EXPECT_LT(r.max_hand_displacement_m, 0.1);                    // the hands stayed near the grasp pose
  EXPECT_LT(r.max_hand_drop_m, 0.03);                           // the weight was held in z
  EXPECT_EQ(r.score.collisions.size(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Parcours, ControlWorld, ::testing::Values("parcours1", "parcours2"));

// The carry task's base setting (core/task carry_control_params): small dead ranges and a
// brake margin, so the base may drive at the human's pace from the few centimetres the
// arms yield; the hands must still stay near the grasp pose when the human stops and turns.
TEST(ControlWorld, HumanDragsAtTheirPaceWithABrakeMargin) {
  CarryControllerParams control;
  control.base.dead_range_m = 0.002;
  control.base.dead_range_rad = 0.004;
  control.base.brake_margin_m = 0.1;
  const DragTrial plain = run_drag("parcours1", 200.0);
  const DragTrial r = run_drag("parcours1", 200.0, control);
  std::printf(
      "parcours1 drag with a 0.1 m brake margin: walked %.1f s (without: %.1f s), max hand displacement %.3f "
      "m "
      "(drop %.3f m, hand line %.3f rad), force peak %.1f mean %.1f N (without: %.1f, %.1f N)\n",
      r.walk_s, plain.walk_s, r.max_hand_displacement_m, r.max_hand_drop_m, r.max_hand_line_turn_rad,
      r.score.peak_interaction_force_n, r.score.mean_interaction_force_n,
      plain.score.peak_interaction_force_n, plain.score.mean_interaction_force_n);
  EXPECT_EQ(r.invalid_cycles, 0);
  EXPECT_FALSE(r.score.robot_lost_grip);
  EXPECT_TRUE(r.human_phase == sim::HumanPhase::at_goal || r.human_phase == sim::HumanPhase::lower);
  EXPECT_LT(r.walk_s, 0.7 * plain.walk_s);
  EXPECT_LT(r.score.mean_interaction_force_n, 0.6 * plain.score.mean_interaction_force_n);
  EXPECT_LT(r.max_hand_displacement_m, 0.1);  // measured 0.029 m
  EXPECT_LT(r.max_hand_line_turn_rad, 0.15);
  EXPECT_LT(r.max_hand_drop_m, 0.03);
  EXPECT_EQ(r.score.collisions.size(), 0u);
}

// A force-driven drag: the human only holds their end up (no horizontal force); a
// scripted pull at the table's far end leads it, first straight ahead, then with a
// sideways share that turns it through 90 degrees, then lets go. Arm compliance and base
// following must bring the robot along with the hands near their lift-time pose.
TEST(ControlWorld, ForceDrivenDragAlongALineAndThroughATurn) {
  sim::WorldParams params = test::carry_posture_params();
  params.human = test::holding_only_human(sim::HumanParams{}.hand_damping_n_s_m);
  test::CarryWorld cw("parcours1", params);
  cw.follow_base = true;
  ASSERT_TRUE(cw.lift_and_settle(1.0));
  sim::World& world = cw.world();
  const Eigen::Vector3d left0 = cw.hand_in_base(Side::left), right0 = cw.hand_in_base(Side::right);
  const double line0 = cw.hand_line_yaw();
  const Eigen::Vector3d base0(world.base().x_m(), world.base().y_m(), world.base().yaw_rad());
  const double yaw_table0 = world.table().yaw_rad();
  constexpr double forward_n = 25.0, side_n = 10.0;
  sim::TableWrench pull;
  pull.at_com = false;
  pull.point_table_m =
      Eigen::Vector3d(0.5 * params.table.length_m - 0.04, 0, -0.5 * params.table.top_thickness_m);
  double max_offset = 0, max_line = 0, line_end_x = 0, line_end_y = 0, line_end_yaw = 0;
  int stage = 0;  // 0 straight, 1 turning, 2 let go
  double turn_s = -1;
  double stage_start = world.now_s();
  const double t_end_max = world.now_s() + 60.0;
  while (world.now_s() < t_end_max) {
    const double turned = world.table().yaw_rad() - yaw_table0;
    if (stage == 0 && world.now_s() - stage_start > 8.0) {
      stage = 1;
      line_end_x = world.base().x_m() - base0.x();
      line_end_y = world.base().y_m() - base0.y();
      line_end_yaw = world.base().yaw_rad() - base0.z();
      stage_start = world.now_s();
    } else if (stage == 1 && turned > M_PI / 2) {
      stage = 2;
      turn_s = world.now_s() - stage_start;
      stage_start = world.now_s();
      world.clear_table_wrench();
    } else if (stage == 2 && world.now_s() - stage_start > 4.0) {
      break;
    }
    if (stage < 2 && std::lround(world.now_s() / world.dt_s()) % 10 == 0) {
      // Along (and, turning, across) the table's heading, re-aimed every 10 ms.
      pull.force_world_n =
          world.table().T_world_table().linear() * Eigen::Vector3d(forward_n, stage == 1 ? side_n : 0, 0);
      pull.until_s = std::numeric_limits<double>::infinity();
      world.apply_table_wrench(pull);
    }
    cw.step();
    max_offset = std::max({max_offset, (cw.hand_in_base(Side::left) - left0).norm(),
                           (cw.hand_in_base(Side::right) - right0).norm()});
    max_line = std::max(max_line, std::abs(cw.hand_line_yaw() - line0));
  }
  const double base_turned = world.base().yaw_rad() - base0.z();
  const double end_offset =
      std::max((cw.hand_in_base(Side::left) - left0).norm(), (cw.hand_in_base(Side::right) - right0).norm());
  const double end_speed = std::hypot(world.base().twist().vx_m_s, world.base().twist().vy_m_s);
  std::printf(
      "force-driven drag (%.0f N ahead, %.0f N sideways in the turn): %.2f m straight in 8 s "
      "(off line %.3f m, %.3f rad), the base turned %.2f rad in %.1f s; max hand offset %.3f m, "
      "hand line %.3f rad; at rest %.3f m, base %.3f m/s\n",
      forward_n, side_n, line_end_x, line_end_y, line_end_yaw, base_turned, turn_s, max_offset, max_line,
      end_offset, end_speed);
  EXPECT_EQ(cw.invalid_cycles(), 0);
  EXPECT_TRUE(world.robot_grip(Side::left).attached && world.robot_grip(Side::right).attached);
  EXPECT_GT(line_end_x, 0.5);             // measured 0.73 m: the pull brought the robot along ...
  EXPECT_LT(std::abs(line_end_y), 0.02);  // ... straight
  EXPECT_LT(std::abs(line_end_yaw), 0.02);
  EXPECT_NEAR(base_turned, M_PI / 2, 0.15);  // and through the turn with the table
  EXPECT_LT(max_offset, 0.05);               // measured 0.031 m
  EXPECT_LT(max_line, 0.1);
  EXPECT_LT(end_offset, 0.01);  // let go: back at the grasp pose ...
  EXPECT_LT(end_speed, 0.01);   // ... and standing
}

}  // namespace
}  // namespace cocarry
