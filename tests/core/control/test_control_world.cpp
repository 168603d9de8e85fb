// The carry controller in the simulated world (sim/world): the human leads the lifted
// table along parcours 1 (a straight line, a 90 degree left turn, a second line) and
// parcours 2 (two gates, a 90 and a 180 degree turn); the robot follows with arm
// compliance (x, y, yaw) and base following only. The robot loop
// here uses device data only (encoders, trunk, torso); ground truth is read for scoring.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/control/carry_controller.hpp"
#include "hw/robot/urdf_loader.hpp"
#include "sim/world/world.hpp"

namespace cocarry {
namespace {

struct DragTrial {
  sim::WorldScore score;
  sim::HumanPhase human_phase = sim::HumanPhase::wait_for_grasp;
  double max_hand_displacement_m = 0;  // hands vs their lift-time position, base frame, while following
  double max_hand_drop_m = 0;          // the same, downward only: the table's weight held in z
  double walk_s = 0;
  int invalid_cycles = 0;
  double end_s = 0;
};

DragTrial run_drag(const std::string& parcours, double max_s, const CarryControllerParams& control = {}) {
  sim::WorldParams params;
  params.start_grasped = true;
  const hw::RobotDescription robot = hw::load_default_robot();
  sim::World world(sim::load_builtin_parcours(parcours), robot, params);
  const RobotDevices& dev = world.devices();
  CarryController controller(robot.model, control);

  CarryControlInput in;
  CarryControlOutput out;
  ArmJointState js[2];
  ScalarJointState trunk, torso;
  auto read = [&] {
    dev.left_arm->read(js[0]);
    dev.right_arm->read(js[1]);
    dev.trunk_lift->read(trunk);
    dev.torso_yaw->read(torso);
    in.q_left_rad = js[0].position_rad;
    in.q_right_rad = js[1].position_rad;
    in.effort_left_nm = js[0].effort_nm;
    in.effort_right_nm = js[1].effort_nm;
    in.trunk_height_m = trunk.position;
    in.torso_yaw_rad = torso.position;
  };
  read();
  // Targets: the grasp posture, in torso_link.
  for (Side side : {Side::left, Side::right}) {
    Eigen::VectorXd q(kArmDof);
    for (int i = 0; i < kArmDof; ++i) q[i] = js[static_cast<int>(side)].position_rad[i];
    (side == Side::left ? in.T_torso_left_target : in.T_torso_right_target) =
        forward_kinematics(robot.model.arm(side), q);
  }
  in.dt_s = world.dt_s();
  const double trunk0 = trunk.position;
  Eigen::Vector3d mid0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d hand_lift[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  int phase = 0;  // 0 wait for the human to lift, 1 lifting, 2 following
  double load0_z = 0;
  DragTrial r;
  const bool verbose = std::getenv("COCARRY_VERBOSE") != nullptr;
  for (int step = 0; world.now_s() < max_s; ++step) {
    read();
    in.left_compliance = in.right_compliance = phase == 2 ? kCarryCompliance : kStiff;
    in.follow_base = phase == 2;
    if (controller.update(in, out) == ControlStatus::invalid_input) ++r.invalid_cycles;
    dev.left_arm->write(out.left);
    dev.right_arm->write(out.right);
    dev.base->write(out.base);
    const Eigen::Vector3d mid = 0.5 * (out.p_base_left_hand + out.p_base_right_hand);
    const double load_z = out.left_status.external_wrench[2] + out.right_status.external_wrench[2];
    if (step == 0) mid0 = mid;
    if (step == 200) load0_z = load_z;
    // The human's lift tilts the table (the hands move) and shifts its weight onto the
    // robot's hands (the servo loads change).
    if (phase == 0 && step > 200 && ((mid - mid0).norm() > 0.004 || std::abs(load_z - load0_z) > 5.0)) {
      dev.trunk_lift->write(trunk0 + 0.15);
      phase = 1;
    } else if (phase == 1 && trunk.position >= trunk0 + 0.15 - 1e-3) {
      phase = 2;
      hand_lift[0] = out.p_base_left_hand;
      hand_lift[1] = out.p_base_right_hand;
    }
    if (phase == 2) {
      r.max_hand_displacement_m =
          std::max({r.max_hand_displacement_m, (out.p_base_left_hand - hand_lift[0]).norm(),
                    (out.p_base_right_hand - hand_lift[1]).norm()});
      r.max_hand_drop_m = std::max({r.max_hand_drop_m, hand_lift[0].z() - out.p_base_left_hand.z(),
                                    hand_lift[1].z() - out.p_base_right_hand.z()});
      if (world.human().phase() == sim::HumanPhase::walk) r.walk_s += world.dt_s();
    }
    world.step();
    if (verbose && step % 500 == 0) {
      const Vector6d& d = out.left_status.displacement;
      std::printf(
          "t=%6.2f human=%s phase=%d base=(%.2f %.2f %.2f) cmd=(%.2f %.2f %.2f) d=(%.3f %.3f %.3f) "
          "left d=(%.3f %.3f %.3f | %.2f %.2f %.2f) lim=(%.1f %.1f %.1f %.1f %.1f %.1f %.1f) F=%.1f\n",
          world.now_s(), sim::to_string(world.human().phase()), phase, world.base().x_m(), world.base().y_m(),
          world.base().yaw_rad(), out.base.vx_m_s, out.base.vy_m_s, out.base.wz_rad_s,
          out.base_status.displacement_m.x(), out.base_status.displacement_m.y(),
          out.base_status.displacement_rad, d[0], d[1], d[2], d[3], d[4], d[5], out.left.torque_limit_nm[0],
          out.left.torque_limit_nm[1], out.left.torque_limit_nm[2], out.left.torque_limit_nm[3],
          out.left.torque_limit_nm[4], out.left.torque_limit_nm[5], out.left.torque_limit_nm[6],
          (world.human_grip(0).force_on_table_n + world.human_grip(1).force_on_table_n).head<2>().norm());
    }
    const sim::HumanPhase hp = world.human().phase();
    if (hp == sim::HumanPhase::at_goal || hp == sim::HumanPhase::lower) break;
  }
  r.score = world.score();
  r.human_phase = world.human().phase();
  r.end_s = world.now_s();
  return r;
}

class ControlWorld : public ::testing::TestWithParam<const char*> {};

TEST_P(ControlWorld, HumanDragsRobotToTheGoal) {
  const DragTrial r = run_drag(GetParam(), 200.0);
  std::printf("%s drag: end %.1f s (human %s), walked %.1f s, waypoints", GetParam(), r.end_s,
              sim::to_string(r.human_phase), r.walk_s);
  for (double w : r.score.waypoint_times_s) std::printf(" %.1f", w);
  std::printf(
      " s, max hand displacement %.3f m (drop %.3f m), grip stretch %.3f m, lost grip %d, collisions %zu, "
      "force peak %.1f "
      "mean %.1f N\n",
      r.max_hand_displacement_m, r.max_hand_drop_m, r.score.max_grip_stretch_m, r.score.robot_lost_grip,
      r.score.collisions.size(), r.score.peak_interaction_force_n, r.score.mean_interaction_force_n);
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

}  // namespace
}  // namespace cocarry
