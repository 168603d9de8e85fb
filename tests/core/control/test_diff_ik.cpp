#include <gtest/gtest.h>

#include <random>

#include "core/kinematics/diff_ik.hpp"
#include "tests/core/control/test_arm.hpp"

namespace cocarry {
namespace {

using test::anthropomorphic_arm;
using test::carry_posture;

bool within_velocity_limits(const DiffIk& ik, const Vector7d& qdot) {
  for (int i = 0; i < kIkDof; ++i)
    if (!(std::abs(qdot[i]) <= ik.chain().joints[i].velocity_limit * (1 + 1e-9))) return false;
  return true;
}

// Closed-loop IK: integrate qdot for xdot = gain * pose error, clamping to the limits.
struct IkRun {
  Vector7d q;
  double final_position_error_m = 0;
  double final_rotation_error_rad = 0;
  bool finite = true;
  bool velocities_bounded = true;
  int max_locked = 0;
};

IkRun run_ik(DiffIk& ik, Vector7d q, const Eigen::Isometry3d& T_target, int steps, double dt = 0.01,
             double gain = 5.0) {
  IkRun run;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Isometry3d T = ik.linearize(q);
    const DiffIkResult r = ik.solve(gain * pose_error(T_target, T));
    run.finite = run.finite && r.qdot.allFinite();
    run.velocities_bounded = run.velocities_bounded && within_velocity_limits(ik, r.qdot);
    run.max_locked = std::max(run.max_locked, r.locked_joints);
    q = clamp_to_limits(ik, q + r.qdot * dt);
  }
  const Vector6d e = pose_error(T_target, forward_kinematics(ik.chain(), q));
  run.q = q;
  run.final_position_error_m = e.head<3>().norm();
  run.final_rotation_error_rad = e.tail<3>().norm();
  return run;
}

TEST(PoseError, MatchesSmallTwist) {
  Eigen::Isometry3d T =
      Eigen::Translation3d(0.3, -0.2, 0.5) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  Vector6d xi;
  xi << 0.01, -0.02, 0.005, 0.02, -0.01, 0.03;
  Eigen::Isometry3d T_target = T;
  T_target.translation() += xi.head<3>();
  T_target.linear() =
      Eigen::AngleAxisd(xi.tail<3>().norm(), xi.tail<3>().normalized()).toRotationMatrix() * T.linear();
  EXPECT_LT((pose_error(T_target, T) - xi).norm(), 1e-12);
  EXPECT_LT(pose_error(T, T).norm(), 1e-12);
}

TEST(DiffIk, RejectsWrongJointCount) {
  Chain chain = anthropomorphic_arm(Side::left);
  chain.joints.pop_back();
  EXPECT_THROW(DiffIk{chain}, std::invalid_argument);
  Chain bad = anthropomorphic_arm(Side::left);
  bad.joints[3].velocity_limit = 0;
  EXPECT_THROW(DiffIk{bad}, std::invalid_argument);
}

TEST(DiffIk, FollowsTwistAtRegularPose) {
  DiffIk ik(anthropomorphic_arm(Side::left));
  ik.linearize(carry_posture(Side::left));
  Vector6d xdot;
  xdot << 0.05, -0.03, 0.02, 0.1, -0.05, 0.08;
  const DiffIkResult r = ik.solve(xdot);
  EXPECT_EQ(r.damping, 0.0);
  EXPECT_EQ(r.velocity_scale, 1.0);
  // The null-space part does not disturb the hand, so J qdot reproduces the twist.
  EXPECT_LT((ik.jacobian() * r.qdot - xdot).norm(), 1e-9);
}

TEST(DiffIk, ConvergesToReachableTargets) {
  for (Side side : {Side::left, Side::right}) {
    DiffIk ik(anthropomorphic_arm(side));
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    const Vector7d q0 = carry_posture(side);
    for (int trial = 0; trial < 20; ++trial) {
      Vector7d q_goal = q0;
      for (int i = 0; i < kIkDof; ++i) q_goal[i] += u(rng);
      q_goal = clamp_to_limits(ik, q_goal);
      const Eigen::Isometry3d T_target = forward_kinematics(ik.chain(), q_goal);
      const IkRun run = run_ik(ik, q0, T_target, 600);
      EXPECT_TRUE(run.finite);
      EXPECT_TRUE(run.velocities_bounded);
      EXPECT_LT(run.final_position_error_m, 1e-4) << "trial " << trial;
      EXPECT_LT(run.final_rotation_error_rad, 1e-3) << "trial " << trial;
    }
  }
}

TEST(DiffIk, StretchedArmIsDampedAndBounded) {
  DiffIk ik(anthropomorphic_arm(Side::left));
  const Vector7d q_straight = Vector7d::Zero();  // arm hanging straight: singular
  const Eigen::Isometry3d T0 = ik.linearize(q_straight);
  // Ask for the hand to go further down than the arm can reach, then pull it along the
  // singular direction.
  Vector6d xdot = Vector6d::Zero();
  xdot[2] = -0.5;
  DiffIkResult r = ik.solve(xdot);
  EXPECT_TRUE(r.qdot.allFinite());
  EXPECT_GT(r.damping, 0.0);
  EXPECT_LT(r.sigma_min, 1e-6);
  EXPECT_TRUE(within_velocity_limits(ik, r.qdot));

  // Closed loop toward a target 0.2 m out of reach below the shoulder, starting bent.
  Eigen::Isometry3d T_far = T0;
  T_far.translation().z() -= 0.2;
  Vector7d q = carry_posture(Side::left);
  const IkRun run = run_ik(ik, q, T_far, 1500);
  EXPECT_TRUE(run.finite);
  EXPECT_TRUE(run.velocities_bounded);
  // It ends as close as the reach allows (0.63 m from the shoulder): the residual is the
  // unreachable 0.2 m plus little.
  EXPECT_LT(run.final_position_error_m, 0.2 + 0.02);
  // And it does not thrash: at the stretched end the joint velocities fade out.
  ik.linearize(run.q);
  const DiffIkResult end = ik.solve(5.0 * pose_error(T_far, ik.tip_pose()));
  EXPECT_LT(end.qdot.norm(), 2.0);
}

TEST(DiffIk, JointLimitsHoldWithoutNaN) {
  DiffIk ik(anthropomorphic_arm(Side::left));
  // A target behind the back, above the shoulder: the shoulder pitch runs into its
  // upper limit (1.0 rad).
  Eigen::Isometry3d T_target = Eigen::Translation3d(-0.5, 0.25, 0.1) * Eigen::Isometry3d::Identity();
  const Vector7d q0 = carry_posture(Side::left);
  const double e0 = pose_error(T_target, forward_kinematics(ik.chain(), q0)).head<3>().norm();
  const IkRun run = run_ik(ik, q0, T_target, 1500);
  EXPECT_TRUE(run.finite);
  EXPECT_TRUE(run.velocities_bounded);
  EXPECT_GT(run.max_locked, 0);
  for (int i = 0; i < kIkDof; ++i) {
    EXPECT_GE(run.q[i], ik.lower()[i]);
    EXPECT_LE(run.q[i], ik.upper()[i]);
  }
  EXPECT_LT(run.final_position_error_m, e0);
}

TEST(DiffIk, NullSpaceMotionLeavesHandStill) {
  DiffIk ik(anthropomorphic_arm(Side::left));
  // A reachable pose with joints far from their mid-range, so g pulls them.
  Vector7d q;
  q << -1.8, 0.0, 1.0, -1.9, -1.5, -1.0, 1.0;
  const Eigen::Isometry3d T0 = forward_kinematics(ik.chain(), q);
  const Vector7d mid = 0.5 * (ik.lower() + ik.upper());
  const double dist0 = (q - mid).cwiseQuotient(ik.upper() - ik.lower()).norm();
  const Vector7d q_start = q;
  // Hold the hand (xdot from the pose error only corrects integration drift).
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Isometry3d T = ik.linearize(q);
    const DiffIkResult r = ik.solve(2.0 * pose_error(T0, T));
    if (k == 0) {
      EXPECT_GT(r.qdot_null.norm(), 1e-2);
      EXPECT_LT((ik.jacobian() * r.qdot_null).norm(), 1e-9);
    }
    q += r.qdot * 0.01;
  }
  const Vector6d e = pose_error(T0, forward_kinematics(ik.chain(), q));
  EXPECT_LT(e.head<3>().norm(), 1e-4);
  EXPECT_LT(e.tail<3>().norm(), 1e-3);
  EXPECT_GT((q - q_start).norm(), 0.1);                                       // the joints did move
  EXPECT_LT((q - mid).cwiseQuotient(ik.upper() - ik.lower()).norm(), dist0);  // toward mid-range
}

TEST(DiffIk, VelocityLimitKeepsDirection) {
  DiffIk ik(anthropomorphic_arm(Side::left));
  DiffIkParams no_null;
  no_null.alpha = 0;
  DiffIk ik0(anthropomorphic_arm(Side::left), no_null);
  ik0.linearize(carry_posture(Side::left));
  Vector6d slow;
  slow << 0.01, 0.02, -0.01, 0.0, 0.05, 0.0;
  const DiffIkResult r_slow = ik0.solve(slow);
  const DiffIkResult r_fast = ik0.solve(100.0 * slow);
  EXPECT_LT(r_fast.velocity_scale, 1.0);
  EXPECT_TRUE(within_velocity_limits(ik0, r_fast.qdot));
  double max_ratio = 0;
  for (int i = 0; i < kIkDof; ++i) max_ratio = std::max(max_ratio, std::abs(r_fast.qdot[i]) / 2.0);
  EXPECT_NEAR(max_ratio, 1.0, 1e-9);
  EXPECT_NEAR(r_fast.qdot.normalized().dot(r_slow.qdot.normalized()), 1.0, 1e-9);
}

}  // namespace
}  // namespace cocarry
