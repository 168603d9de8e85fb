#pragma once
// A programmatic 7-DoF anthropomorphic arm with human proportions (upper arm 0.3 m,
// forearm 0.25 m, hand 0.08 m) for the control tests, until hw/robot's URDF is used.
// Joints: shoulder pitch (y), roll (x), yaw (z), elbow pitch (y), wrist yaw (z), pitch
// (y), roll (x). At q = 0 the arm hangs straight down from the shoulder (a singular
// pose); a negative pitch raises the arm forward.

#include <cmath>

#include "core/kinematics/diff_ik.hpp"
#include "core/kinematics/robot_model.hpp"

namespace cocarry::test {

inline Chain anthropomorphic_arm(Side side) {
  const double s = side == Side::left ? 1.0 : -1.0;
  Chain chain;
  chain.base_frame = "torso_link";
  chain.tip_frame = side == Side::left ? "left_hand" : "right_hand";
  auto add = [&](const char* name, Eigen::Vector3d offset, Eigen::Vector3d axis, double lo, double hi) {
    ChainJoint j;
    j.name = name;
    j.T_parent_joint = Eigen::Translation3d(offset) * Eigen::Isometry3d::Identity();
    j.axis = axis;
    j.lower = lo;
    j.upper = hi;
    j.velocity_limit = 2.0;
    j.effort_limit = 10.0;
    chain.joints.push_back(j);
  };
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  add("shoulder_pitch", {0.0, s * 0.2, 0.0}, Eigen::Vector3d::UnitY(), -2.6, 1.0);
  // Roll away from the body is positive for the left arm; mirror the range for the right.
  add("shoulder_roll", zero, Eigen::Vector3d::UnitX(), s > 0 ? -0.4 : -1.6, s > 0 ? 1.6 : 0.4);
  add("shoulder_yaw", zero, Eigen::Vector3d::UnitZ(), -1.6, 1.6);
  add("elbow_pitch", {0.0, 0.0, -0.3}, Eigen::Vector3d::UnitY(), -2.4, 0.1);
  add("wrist_yaw", zero, Eigen::Vector3d::UnitZ(), -1.6, 1.6);
  add("wrist_pitch", {0.0, 0.0, -0.25}, Eigen::Vector3d::UnitY(), -1.3, 1.3);
  add("wrist_roll", zero, Eigen::Vector3d::UnitX(), -1.3, 1.3);
  chain.T_last_tip = Eigen::Translation3d(0.0, 0.0, -0.08) * Eigen::Isometry3d::Identity();
  return chain;
}

// A grasp-like posture: upper arm forward and down, elbow bent, hand level in front.
inline Vector7d carry_posture(Side side) {
  const double s = side == Side::left ? 1.0 : -1.0;
  Vector7d q;
  q << -0.5, s * 0.15, s * -0.2, -1.1, s * 0.1, 0.0, s * 0.1;
  return q;
}

inline RobotModel test_robot() {
  RobotModel model;
  model.left_arm = anthropomorphic_arm(Side::left);
  model.right_arm = anthropomorphic_arm(Side::right);
  model.T_base_trunk0 = Eigen::Translation3d(0.1, 0.0, 0.6) * Eigen::Isometry3d::Identity();
  return model;
}

}  // namespace cocarry::test
