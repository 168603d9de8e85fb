#include "core/kinematics/chain.hpp"

#include <cassert>

namespace cocarry {
namespace {

Eigen::Isometry3d joint_motion(const ChainJoint& joint, double q) {
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  if (joint.type == JointType::revolute)
    M.linear() = Eigen::AngleAxisd(q, joint.axis).toRotationMatrix();
  else
    M.translation() = joint.axis * q;
  return M;
}

}  // namespace

Eigen::Isometry3d forward_kinematics(const Chain& chain, const Eigen::Ref<const Eigen::VectorXd>& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < chain.dof(); ++i) {
    const ChainJoint& joint = chain.joints[i];
    T = T * joint.T_parent_joint * joint_motion(joint, q[i]);
  }
  return T * chain.T_last_tip;
}

Eigen::Isometry3d jacobian(const Chain& chain, const Eigen::Ref<const Eigen::VectorXd>& q, Jacobian6& J) {
  // Fixed-size scratch: chains here have at most a handful of joints, so keep the
  // joint frames on the stack instead of allocating.
  constexpr int kMaxJoints = 16;
  Eigen::Vector3d origins[kMaxJoints];
  Eigen::Vector3d axes[kMaxJoints];
  const int n = chain.dof();
  assert(n <= kMaxJoints);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < n && i < kMaxJoints; ++i) {
    const ChainJoint& joint = chain.joints[i];
    T = T * joint.T_parent_joint;
    origins[i] = T.translation();
    axes[i] = T.linear() * joint.axis;
    T = T * joint_motion(joint, q[i]);
  }
  T = T * chain.T_last_tip;
  const Eigen::Vector3d p_tip = T.translation();
  for (int i = 0; i < n && i < kMaxJoints; ++i) {
    if (chain.joints[i].type == JointType::revolute) {
      J.col(i).head<3>() = axes[i].cross(p_tip - origins[i]);
      J.col(i).tail<3>() = axes[i];
    } else {
      J.col(i).head<3>() = axes[i];
      J.col(i).tail<3>().setZero();
    }
  }
  return T;
}

}  // namespace cocarry
