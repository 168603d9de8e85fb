#include "sim/world/arm_kinematics.hpp"

#include <cmath>
#include <stdexcept>

namespace cocarry::sim {

ArmKinematics::ArmKinematics(const Chain& chain) {
  if (chain.dof() != kArmDof)
    throw std::invalid_argument("ArmKinematics: chain '" + chain.tip_frame + "' has " +
                                std::to_string(chain.dof()) + " joints, expected " + std::to_string(kArmDof));
  for (int i = 0; i < kArmDof; ++i) {
    const ChainJoint& j = chain.joints[i];
    if (j.type != JointType::revolute)
      throw std::invalid_argument("ArmKinematics: joint '" + j.name + "' is not revolute");
    R_parent_[i] = j.T_parent_joint.linear();
    t_parent_[i] = j.T_parent_joint.translation();
    axis_[i] = j.axis.normalized();
    rotates_[i] = !R_parent_[i].isIdentity(0.0);
    translates_[i] = !t_parent_[i].isZero(0.0);
    axis_index_[i] = -1;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(std::abs(axis_[i][k]) - 1.0) < 1e-12) {
        axis_index_[i] = k;
        axis_sign_[i] = axis_[i][k] > 0 ? 1.0 : -1.0;
      }
    }
  }
  R_last_ = chain.T_last_tip.linear();
  t_last_ = chain.T_last_tip.translation();
}

void ArmKinematics::compute(const ArmVector& q, Eigen::Matrix3d& R_tip, Eigen::Vector3d& p_tip,
                            PositionJacobian& Jp) const {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d origins[kArmDof], axes[kArmDof];
  for (int i = 0; i < kArmDof; ++i) {
    if (translates_[i]) p += R * t_parent_[i];
    if (rotates_[i]) R = R * R_parent_[i];
    origins[i] = p;
    const int k = axis_index_[i];
    if (k < 0) {
      axes[i] = R * axis_[i];
      R = R * Eigen::AngleAxisd(q[i], axis_[i]).toRotationMatrix();
      continue;
    }
    axes[i] = axis_sign_[i] * R.col(k);
    // Right-multiply by the elementary rotation about axis k: only two columns change.
    const double a = axis_sign_[i] * q[i];
    const double c = std::cos(a), s = std::sin(a);
    const int u = (k + 1) % 3, v = (k + 2) % 3;
    const Eigen::Vector3d cu = R.col(u), cv = R.col(v);
    R.col(u) = c * cu + s * cv;
    R.col(v) = -s * cu + c * cv;
  }
  p_tip = p + R * t_last_;
  R_tip = R * R_last_;
  for (int i = 0; i < kArmDof; ++i) Jp.col(i) = axes[i].cross(p_tip - origins[i]);
}

}  // namespace cocarry::sim
