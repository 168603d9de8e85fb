#include <gtest/gtest.h>

#include <random>

#include "core/control/arm_compliance.hpp"
#include "tests/core/control/servo_model.hpp"
#include "tests/core/control/test_arm.hpp"

namespace cocarry {
namespace {

using test::anthropomorphic_arm;
using test::carry_posture;

constexpr int kX = 0, kY = 1, kZ = 2, kRoll = 3, kPitch = 4, kYaw = 5;
constexpr int kShoulderPitch = 0, kShoulderRoll = 1, kShoulderYaw = 2, kElbow = 3, kWristPitch = 5;

Eigen::Isometry3d displaced(const Eigen::Isometry3d& T, const Vector6d& d) {
  Eigen::Isometry3d out = T;
  out.translation() += d.head<3>();
  if (d.tail<3>().norm() > 0)
    out.linear() =
        Eigen::AngleAxisd(d.tail<3>().norm(), d.tail<3>().normalized()).toRotationMatrix() * T.linear();
  return out;
}

TEST(ArmCompliance, RejectsBadParams) {
  ArmComplianceParams p;
  p.compliant_gain[2] = -1;
  EXPECT_THROW(ArmCompliance(anthropomorphic_arm(Side::left), p), std::invalid_argument);
  ArmComplianceParams q;
  q.lead_time_s = 0;
  EXPECT_THROW(ArmCompliance(anthropomorphic_arm(Side::left), q), std::invalid_argument);
  ArmComplianceParams c;
  c.compliant_damping_compensation = 1.5;
  EXPECT_THROW(ArmCompliance(anthropomorphic_arm(Side::left), c), std::invalid_argument);
}

TEST(ArmCompliance, ActivationRowsSumToOne) {
  ArmCompliance arm(anthropomorphic_arm(Side::right));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.4, 0.4), d(-0.05, 0.05);
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  bool some_row_uneven = false;
  for (int trial = 0; trial < 50; ++trial) {
    Vector7d q = carry_posture(Side::right);
    for (int i = 0; i < kIkDof; ++i) q[i] += u(rng);
    q = clamp_to_limits(arm.ik(), q);
    Vector6d off;
    for (int j = 0; j < 6; ++j) off[j] = d(rng);
    const Eigen::Isometry3d T_target = displaced(forward_kinematics(arm.ik().chain(), q), off);
    arm.update(q, T_target, kCarryCompliance, cmd, st);
    for (int i = 0; i < kIkDof; ++i) {
      EXPECT_NEAR(st.activation.row(i).sum(), 1.0, 1e-9) << "trial " << trial << " joint " << i;
      EXPECT_GE(st.activation.row(i).minCoeff(), 0.0);
      if (st.activation.row(i).maxCoeff() > 0.5) some_row_uneven = true;
      EXPECT_GE(cmd.torque_limit_nm[i], arm.params().joint_torque_floor_nm);
      EXPECT_LE(cmd.torque_limit_nm[i], 10.0);
    }
  }
  EXPECT_TRUE(some_row_uneven);  // a real distribution, not a uniform one
}

// With the arm in the vertical plane through the shoulder (no shoulder roll / yaw, no
// wrist yaw / roll), the pitch joints move the hand only in x, z and pitch, the others
// only in y, roll and yaw; J and J+ are block diagonal.
Vector7d planar_posture() {
  Vector7d q;
  q << -0.5, 0.0, 0.0, -1.1, 0.0, 0.3, 0.0;
  return q;
}

TEST(ArmCompliance, JointThatDoesNotMoveHandInDirectionGetsNoTorqueFromIt) {
  const Vector7d q = planar_posture();
  Vector6d off;
  off << 0.02, 0.03, -0.01, 0.05, 0.04, 0.1;
  ArmServoCommand cmd_a, cmd_b;
  ArmComplianceStatus st_a, st_b;
  ArmComplianceParams pa, pb;
  pb.stiff_limit_nm[kY] = 3.0;  // only the lateral direction's virtual limit changes
  pb.compliant_floor_nm[kYaw] = 2.0;
  ArmCompliance a(anthropomorphic_arm(Side::left), pa), b(anthropomorphic_arm(Side::left), pb);
  const Eigen::Isometry3d T_target = displaced(forward_kinematics(a.ik().chain(), q), off);
  const ComplianceMask mask{true, false, false, false, false, true};  // x, yaw compliant
  a.update(q, T_target, mask, cmd_a, st_a);
  b.update(q, T_target, mask, cmd_b, st_b);

  // Precondition of the test: the elbow really does not move the hand laterally.
  EXPECT_LT(std::abs(a.ik().jacobian()(kY, kElbow)), 1e-12);
  for (int joint : {kShoulderPitch, kElbow, kWristPitch})
    for (int dim : {kY, kRoll, kYaw}) EXPECT_LT(st_a.activation(joint, dim), 1e-9) << joint << " " << dim;
  for (int joint : {kShoulderRoll, kShoulderYaw})
    for (int dim : {kX, kZ, kPitch}) EXPECT_LT(st_a.activation(joint, dim), 1e-9) << joint << " " << dim;
  // The in-plane joints keep their limits; the out-of-plane ones see the change.
  for (int joint : {kShoulderPitch, kElbow, kWristPitch})
    EXPECT_NEAR(cmd_a.torque_limit_nm[joint], cmd_b.torque_limit_nm[joint], 1e-9);
  EXPECT_GT(std::abs(cmd_a.torque_limit_nm[kShoulderRoll] - cmd_b.torque_limit_nm[kShoulderRoll]), 0.1);
}

TEST(ArmCompliance, CompliantLimitGrowsLinearlyWithDisplacement) {
  ArmCompliance arm(anthropomorphic_arm(Side::left));
  const Vector7d q = carry_posture(Side::left);
  const Eigen::Isometry3d T_hand = forward_kinematics(arm.ik().chain(), q);
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  double last_limit = 0;
  for (double dx : {0.0, 0.02, 0.04, 0.08}) {
    Vector6d off = Vector6d::Zero();
    off[kX] = -dx;  // hand pushed forward by dx past its target
    arm.update(q, displaced(T_hand, off), kCarryCompliance, cmd, st);
    EXPECT_NEAR(st.displacement[kX], dx, 1e-12);
    EXPECT_NEAR(st.virtual_limit_nm[kX],
                arm.params().compliant_floor_nm[kX] + arm.params().compliant_gain[kX] * dx, 1e-9);
    EXPECT_EQ(st.virtual_limit_nm[kZ], arm.params().stiff_limit_nm[kZ]);
    if (dx > 0) {
      EXPECT_GT(st.virtual_limit_nm[kX], last_limit);
    }
    last_limit = st.virtual_limit_nm[kX];
  }
}

TEST(ArmCompliance, StiffArmGetsFullTorqueCompliantArmOnlyTheFloor) {
  ArmCompliance arm(anthropomorphic_arm(Side::left));
  const Vector7d q = carry_posture(Side::left);
  const Eigen::Isometry3d T_hand = forward_kinematics(arm.ik().chain(), q);
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  arm.update(q, T_hand, kStiff, cmd, st);
  for (int i = 0; i < kIkDof; ++i) EXPECT_NEAR(cmd.torque_limit_nm[i], 10.0, 1e-9) << i;  // effort limit
  const ComplianceMask all{true, true, true, true, true, true};
  arm.update(q, T_hand, all, cmd, st);
  for (int i = 0; i < kIkDof; ++i) EXPECT_LE(cmd.torque_limit_nm[i], 1.0) << i;
}

TEST(ArmCompliance, GoalsMoveTheHandTowardTheTarget) {
  ArmCompliance arm(anthropomorphic_arm(Side::left));
  const Vector7d q = carry_posture(Side::left);
  const Eigen::Isometry3d T_hand = forward_kinematics(arm.ik().chain(), q);
  Vector6d off;
  off << 0.006, -0.004, 0.008, 0.0, 0.02, -0.01;  // small enough for no velocity scaling
  const Eigen::Isometry3d T_target = displaced(T_hand, off);
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  arm.update(q, T_target, kStiff, cmd, st);
  const Vector7d goal = Eigen::Map<const Vector7d>(cmd.goal_rad.data());
  const Vector6d e_before = pose_error(T_target, T_hand);
  const Vector6d e_after = pose_error(T_target, forward_kinematics(arm.ik().chain(), goal));
  EXPECT_EQ(st.ik.velocity_scale, 1.0);
  EXPECT_LT(e_after.norm(), 0.1 * e_before.norm());
}

// --- closed loop with the servo model -------------------------------------------------

struct PushResult {
  Vector6d max_abs_displacement = Vector6d::Zero();
  Vector6d final_displacement = Vector6d::Zero();
};

// Holds the hand's target at its start pose, applies force_n (base frame) for push_s.
PushResult push(test::ServoArmModel& sim, ArmCompliance& arm, const Eigen::Isometry3d& T_target,
                const ComplianceMask& mask, const Eigen::Vector3d& force_n, double push_s) {
  constexpr double kDt = 0.001;
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  PushResult r;
  for (int k = 0; k < static_cast<int>(push_s / kDt); ++k) {
    arm.update(sim.q, T_target, mask, cmd, st);
    Vector6d wrench = Vector6d::Zero();
    wrench.head<3>() = force_n;
    sim.step(cmd, wrench, kDt);
    r.max_abs_displacement = r.max_abs_displacement.cwiseMax(st.displacement.cwiseAbs());
  }
  r.final_displacement = -pose_error(T_target, sim.hand());
  return r;
}

TEST(ArmComplianceServo, PushInXMovesHandPushInZIsResisted) {
  const Chain chain = anthropomorphic_arm(Side::left);
  ArmCompliance arm(chain);
  const Eigen::Isometry3d T_grasp = forward_kinematics(chain, carry_posture(Side::left));

  test::ServoArmModel sx{chain, carry_posture(Side::left)};
  const PushResult px = push(sx, arm, T_grasp, kCarryCompliance, {15.0, 0.0, 0.0}, 1.0);
  // A lighter push in z: at 15 N the shoulder pitch, which serves x and z, reaches the
  // share of its torque limit that the compliant x grants and z sags (see the report).
  test::ServoArmModel sz{chain, carry_posture(Side::left)};
  const PushResult pz = push(sz, arm, T_grasp, kCarryCompliance, {0.0, 0.0, 8.0}, 1.0);
  test::ServoArmModel sx_stiff{chain, carry_posture(Side::left)};
  const PushResult px_stiff = push(sx_stiff, arm, T_grasp, kStiff, {15.0, 0.0, 0.0}, 1.0);

  std::printf("push x: dx %.3f m (dz %.3f); push z: dz %.3f m; stiff push x: dx %.3f m\n",
              px.final_displacement[kX], px.final_displacement[kZ], pz.final_displacement[kZ],
              px_stiff.final_displacement[kX]);
  EXPECT_GT(px.final_displacement[kX], 0.03);                  // yields in x
  EXPECT_LT(std::abs(px.final_displacement[kZ]), 0.035);       // while roughly holding height
  EXPECT_LT(std::abs(pz.final_displacement[kZ]), 0.02);        // z resisted within a bound
  EXPECT_LT(std::abs(px_stiff.final_displacement[kX]), 0.02);  // the same push on a stiff arm
}

double pull_back_speed(double setting_m_s, GoalMapping mapping = GoalMapping::pseudo_inverse) {
  const Chain chain = anthropomorphic_arm(Side::left);
  ArmComplianceParams p;
  p.pullback_speed[kX] = setting_m_s;
  p.goal_mapping = mapping;
  p.servo_stiffness_nm_rad = 300;  // the test servo's gain
  ArmCompliance arm(chain, p);
  const Eigen::Isometry3d T_grasp = forward_kinematics(chain, carry_posture(Side::left));
  test::ServoArmModel sim{chain, carry_posture(Side::left)};
  // Push the hand forward, then let go and time its way back over the middle of the
  // return (from 80 % to 30 % of the displacement it was pushed to).
  const PushResult pushed = push(sim, arm, T_grasp, kCarryCompliance, {15.0, 0.0, 0.0}, 1.0);
  const double d0 = pushed.final_displacement[kX];
  EXPECT_GT(d0, 0.005);
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  double t = 0, t_hi = -1, t_lo = -1;
  while (t < 10.0 && t_lo < 0) {
    arm.update(sim.q, T_grasp, kCarryCompliance, cmd, st);
    sim.step(cmd, Vector6d::Zero(), 0.001);
    t += 0.001;
    const double dx = -pose_error(T_grasp, sim.hand())[kX];
    if (t_hi < 0 && dx < 0.8 * d0) t_hi = t;
    if (t_hi >= 0 && dx < 0.3 * d0) t_lo = t;
  }
  return t_lo > t_hi && t_hi >= 0 ? 0.5 * d0 / (t_lo - t_hi) : 0.0;
}

TEST(ArmComplianceServo, PullBackSpeedFollowsTheSetting) {
  const double slow = pull_back_speed(0.03), fast = pull_back_speed(0.06);
  std::printf("pull-back speed: setting 0.03 -> %.4f m/s, setting 0.06 -> %.4f m/s\n", slow, fast);
  EXPECT_NEAR(slow, 0.03, 0.3 * 0.03);
  EXPECT_NEAR(fast, 0.06, 0.3 * 0.06);
  // With the task-stiffness mapping (the carry controller's) the step is a spring force,
  // not a velocity: the speed grows with the setting but does not equal it.
  const double slow_k = pull_back_speed(0.03, GoalMapping::task_stiffness);
  const double fast_k = pull_back_speed(0.06, GoalMapping::task_stiffness);
  std::printf("pull-back speed (task stiffness): setting 0.03 -> %.4f m/s, setting 0.06 -> %.4f m/s\n",
              slow_k, fast_k);
  EXPECT_GT(slow_k, 0.0);
  EXPECT_GT(fast_k, 1.5 * slow_k);
}

TEST(ArmComplianceServo, FullyCompliantStaysWhereItIsLeft) {
  const Chain chain = anthropomorphic_arm(Side::left);
  ArmComplianceParams p;
  p.pullback_speed[kX] = 0;
  ArmCompliance arm(chain, p);
  const Eigen::Isometry3d T_grasp = forward_kinematics(chain, carry_posture(Side::left));
  test::ServoArmModel sim{chain, carry_posture(Side::left)};
  const PushResult pushed = push(sim, arm, T_grasp, kCarryCompliance, {15.0, 0.0, 0.0}, 0.5);
  const PushResult after = push(sim, arm, T_grasp, kCarryCompliance, {0.0, 0.0, 0.0}, 1.0);
  EXPECT_GT(pushed.final_displacement[kX], 0.03);
  EXPECT_NEAR(after.final_displacement[kX], pushed.final_displacement[kX], 0.01);
}

}  // namespace
}  // namespace cocarry

namespace cocarry {
namespace {

TEST(ArmComplianceLoad, EstimatesWrenchAndHoldsOnlyStiffDirections) {
  const Chain chain = test::anthropomorphic_arm(Side::left);
  ArmCompliance arm(chain);
  const Vector7d q = test::carry_posture(Side::left);
  const Eigen::Isometry3d T = forward_kinematics(chain, q);
  Jacobian6 J(6, kIkDof);
  jacobian(chain, q, J);
  Vector6d F = Vector6d::Zero();
  F[0] = 10.0;                                   // the human pulls forward (compliant x)
  F[2] = -20.0;                                  // the table's weight (stiff z)
  const Vector7d effort = -(J.transpose() * F);  // servos balancing the load
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  for (int k = 0; k < 2000; ++k) arm.update(q, T, kCarryCompliance, cmd, st, effort, 0.001);
  EXPECT_LT((st.external_wrench - F).norm(), 1e-3);
  Vector6d F_z = Vector6d::Zero();
  F_z[2] = F[2];
  const Vector7d expected_floor = arm.params().load_hold_margin * (J.transpose() * F_z).cwiseAbs();
  EXPECT_LT((st.load_floor_nm - expected_floor).norm(), 1e-3);
  for (int i = 0; i < kIkDof; ++i)
    EXPECT_GE(cmd.torque_limit_nm[i], std::min(expected_floor[i], chain.joints[i].effort_limit) - 1e-3) << i;
  // Without load data the floor is off.
  ArmCompliance bare(chain);
  bare.update(q, T, kCarryCompliance, cmd, st);
  EXPECT_EQ(st.load_floor_nm.norm(), 0.0);
}

using test::carry_posture;
constexpr int kXa = 0, kZa = 2;

TEST(ArmComplianceTaskStiffness, ConvergesAndIsDecoupled) {
  const Chain chain = test::anthropomorphic_arm(Side::left);
  ArmComplianceParams p;
  p.goal_mapping = GoalMapping::task_stiffness;
  p.servo_stiffness_nm_rad = 300;  // the test servo's gain
  ArmCompliance arm(chain, p);
  const Eigen::Isometry3d T_target = forward_kinematics(chain, carry_posture(Side::left));
  // Free motion from a displaced start reaches the target.
  Vector7d q0 = carry_posture(Side::left);
  q0[0] += 0.1;
  q0[3] -= 0.1;
  test::ServoArmModel free_arm{chain, q0};
  const PushResult r0 = push(free_arm, arm, T_target, kStiff, {0, 0, 0}, 2.0);
  EXPECT_LT(r0.final_displacement.head<3>().norm(), 0.003);
  // A stiff arm pushed in z yields about F / K in z and hardly in x.
  test::ServoArmModel pushed{chain, carry_posture(Side::left)};
  const PushResult rz = push(pushed, arm, T_target, kStiff, {0, 0, 10.0}, 1.0);
  std::printf("task stiffness: 10 N in z -> dz %.4f m (F/K = %.4f), dx %.4f m\n", rz.final_displacement[kZa],
              10.0 / p.task_stiffness[kZa], rz.final_displacement[kXa]);
  EXPECT_NEAR(rz.final_displacement[kZa], 10.0 / p.task_stiffness[kZa], 0.5 * 10.0 / p.task_stiffness[kZa]);
  EXPECT_LT(std::abs(rz.final_displacement[kXa]), 0.3 * std::abs(rz.final_displacement[kZa]));
}

TEST(ArmComplianceTaskStiffness, DampingCompensationOnlyForCompliantMotion) {
  const Chain chain = test::anthropomorphic_arm(Side::left);
  ArmComplianceParams p;
  p.goal_mapping = GoalMapping::task_stiffness;
  p.compliant_damping_compensation = 0.8;
  const Vector7d q = carry_posture(Side::left);
  const Eigen::Isometry3d T = forward_kinematics(chain, q);
  Jacobian6 J(6, kIkDof);
  jacobian(chain, q, J);
  const Eigen::MatrixXd J_pinv = J.completeOrthogonalDecomposition().pseudoInverse();
  auto goal_offset = [&](const Vector6d& hand_twist) {
    ArmCompliance arm(chain, p);
    ArmServoCommand cmd;
    ArmComplianceStatus st;
    const Vector7d qd = J_pinv * hand_twist;
    arm.update(q, T, kCarryCompliance, cmd, st, Vector7d::Zero(), 0.001, qd);
    return Vector7d(Eigen::Map<const Vector7d>(cmd.goal_rad.data()) - q);
  };
  const Vector7d rest = goal_offset(Vector6d::Zero());
  Vector6d vx = Vector6d::Zero(), vz = Vector6d::Zero();
  vx[kXa] = 0.1;  // the hand moving along the compliant x ...
  vz[kZa] = 0.1;  // ... and along the stiff z
  const Vector7d expected =
      p.compliant_damping_compensation * p.servo_damping_nm_s_rad / p.servo_stiffness_nm_rad * (J_pinv * vx);
  EXPECT_LT((goal_offset(vx) - rest - expected).norm(), 1e-6 * expected.norm());
  EXPECT_LT((goal_offset(vz) - rest).norm(), 1e-9);
}

TEST(ArmComplianceTaskStiffness, GoalOffsetsMayUseTheServosFullEffort) {
  // A goal offset is a torque with this mapping: it is capped where the servo's effort
  // limit is (10 N m / 50 N m/rad = 0.2 rad here), not at one lead time's travel (0.1 rad).
  const Chain chain = test::anthropomorphic_arm(Side::left);
  ArmComplianceParams p;
  p.goal_mapping = GoalMapping::task_stiffness;
  p.servo_stiffness_nm_rad = 50;
  ArmCompliance arm(chain, p);
  const Vector7d q = carry_posture(Side::left);
  Vector6d d = Vector6d::Zero();
  d[kZa] = -0.3;  // a heavy load has pushed the hand far down
  ArmServoCommand cmd;
  ArmComplianceStatus st;
  arm.update(q, displaced(forward_kinematics(chain, q), -d), kStiff, cmd, st);
  double largest = 0;
  for (int i = 0; i < kIkDof; ++i) {
    const double offset = std::abs(cmd.goal_rad[i] - q[i]);
    EXPECT_LE(offset, chain.joints[i].effort_limit / p.servo_stiffness_nm_rad + 1e-9) << i;
    largest = std::max(largest, offset);
  }
  EXPECT_GT(largest, 1.5 * chain.joints[0].velocity_limit * p.lead_time_s);
}

}  // namespace
}  // namespace cocarry
