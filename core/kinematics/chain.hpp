#pragma once
// Serial kinematic chains (Pinocchio style): an immutable Chain plus free functions that
// write into caller-owned results, so the control loop never allocates.

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace cocarry {

enum class JointType { revolute, prismatic };

struct ChainJoint {
  std::string name;
  JointType type = JointType::revolute;
  // Pose of this joint's frame in the previous joint's frame (the chain base for the
  // first joint) at q = 0; the joint moves about / along `axis` of its own frame.
  Eigen::Isometry3d T_parent_joint = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit vector
  double lower = -3.14, upper = 3.14;               // rad or m
  double velocity_limit = 1.0;                      // rad/s or m/s
  double effort_limit = 10.0;                       // N m or N
};

struct Chain {
  std::string base_frame;  // e.g. "base_link"
  std::string tip_frame;   // e.g. "left_hand"
  std::vector<ChainJoint> joints;
  Eigen::Isometry3d T_last_tip = Eigen::Isometry3d::Identity();  // last joint -> tip
  int dof() const { return static_cast<int>(joints.size()); }
};

using Jacobian6 = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// T_base_tip for joint positions q (size dof()).
Eigen::Isometry3d forward_kinematics(const Chain& chain, const Eigen::Ref<const Eigen::VectorXd>& q);

// Precondition: dof() <= 16.
// Geometric Jacobian in the chain's base frame, rows (vx, vy, vz, wx, wy, wz) of the tip
// origin; J must be 6 x dof() (resize it once outside the loop). Returns T_base_tip.
Eigen::Isometry3d jacobian(const Chain& chain, const Eigen::Ref<const Eigen::VectorXd>& q, Jacobian6& J);

}  // namespace cocarry
