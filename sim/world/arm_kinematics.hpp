#pragma once
// Forward kinematics and position Jacobian of a 7-joint arm for the physics loop, which
// needs them every step for both hands. Same result as core's forward_kinematics() /
// jacobian() (tested against them) but with 3x3 rotations and a shortcut for joints whose
// axis is a coordinate axis (all of Cosero's), about twice as fast.

#include <Eigen/Geometry>
#include <array>

#include "core/devices/devices.hpp"
#include "core/kinematics/chain.hpp"

namespace cocarry::sim {

using PositionJacobian = Eigen::Matrix<double, 3, kArmDof>;

class ArmKinematics {
 public:
  ArmKinematics() = default;
  // Precondition: chain.dof() == kArmDof and all joints revolute (throws otherwise).
  explicit ArmKinematics(const Chain& chain);

  // Tip pose in the chain's base frame and the position Jacobian (rows x, y, z).
  void compute(const ArmVector& q, Eigen::Matrix3d& R_base_tip, Eigen::Vector3d& p_base_tip,
               PositionJacobian& Jp) const;

 private:
  std::array<Eigen::Matrix3d, kArmDof> R_parent_{};
  std::array<Eigen::Vector3d, kArmDof> t_parent_{};
  std::array<Eigen::Vector3d, kArmDof> axis_{};
  std::array<int, kArmDof> axis_index_{};  // 0, 1, 2 for +-x, +-y, +-z; -1 for a general axis
  std::array<double, kArmDof> axis_sign_{};
  std::array<bool, kArmDof> rotates_{};  // T_parent_joint has a rotation (most are pure offsets)
  std::array<bool, kArmDof> translates_{};
  Eigen::Matrix3d R_last_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_last_ = Eigen::Vector3d::Zero();
};

}  // namespace cocarry::sim
