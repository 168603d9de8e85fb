#pragma once
// Differential inverse kinematics with redundancy resolution for a 7-DoF arm, eq. (1) of
// the paper: qdot = J+ xdot + alpha (I - J+ J) grad g(q), with damped least squares near
// singularities, joint-limit avoidance as the secondary objective g and joint velocity
// limits. All matrices are fixed-size members, so linearize() and solve() never allocate.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/kinematics/chain.hpp"

namespace cocarry {

inline constexpr int kIkDof = 7;

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Vector7d = Eigen::Matrix<double, kIkDof, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix7d = Eigen::Matrix<double, kIkDof, kIkDof>;
using Matrix67d = Eigen::Matrix<double, 6, kIkDof>;
using Matrix76d = Eigen::Matrix<double, kIkDof, 6>;

// Task-space error that takes T_current to T_target (both in the same frame):
// (p_target - p_current [m], rotation vector of R_target * R_current^T [rad]), i.e. the
// twist (v, w) that, applied for one second, moves the current pose onto the target.
Vector6d pose_error(const Eigen::Isometry3d& T_target, const Eigen::Isometry3d& T_current);

struct DiffIkParams {
  // Step size of the null-space motion [rad^2/s per unit gradient]; KDL's
  // ChainIkSolverVel_pinv_nso default.
  double alpha = 0.25;
  // Damping starts when the smallest singular value of J falls below this [m/rad];
  // lambda^2 = (1 - (sigma_min / threshold)^2) * damping_max^2 (Nakamura & Hanafusa).
  double singular_threshold = 0.04;
  double damping_max = 0.04;  // lambda at a singular configuration [m/rad]
  // Joint-limit avoidance g(q) = -1/2 sum w ((q - q_mid) / half_range)^2, w = this.
  double joint_limit_weight = 1.0;
  // Joints closer than this to a limit [rad] and moving outward are locked for the
  // step (their Jacobian column removed), so the rest of the arm still tracks the task.
  double limit_margin_rad = 1e-3;
};

struct DiffIkResult {
  Vector7d qdot = Vector7d::Zero();       // joint velocities after limits [rad/s]
  Vector7d qdot_null = Vector7d::Zero();  // alpha (I - J+ J) grad g, before scaling [rad/s]
  double sigma_min = 0;                   // smallest singular value of J [m/rad]
  double damping = 0;                     // lambda used [m/rad]
  double velocity_scale = 1;              // factor applied to keep joint velocity limits (<= 1)
  int locked_joints = 0;                  // joints held at a limit this step
};

// One arm's IK: an immutable copy of the chain plus its preallocated workspace.
class DiffIk {
 public:
  // Throws std::invalid_argument if the chain does not have kIkDof joints or has a
  // non-positive joint range or velocity limit.
  explicit DiffIk(Chain chain, DiffIkParams params = {});

  // Computes J, its damped pseudo-inverse, the null-space projector and grad g at q
  // (rad, size kIkDof); returns T_base_tip. Must precede solve().
  const Eigen::Isometry3d& linearize(const Vector7d& q);

  // Joint velocities for the task-space twist xdot = (v [m/s], w [rad/s]) in the chain's
  // base frame, using the linearization point. Velocity limits scale the whole qdot so
  // its direction is kept.
  DiffIkResult solve(const Vector6d& xdot);

  const Chain& chain() const { return chain_; }
  const DiffIkParams& params() const { return params_; }
  const Matrix67d& jacobian() const { return J_; }
  const Matrix76d& pseudo_inverse() const { return J_pinv_; }
  const Matrix7d& null_projector() const { return N_; }
  const Vector7d& joint_limit_gradient() const { return grad_g_; }
  const Eigen::Isometry3d& tip_pose() const { return T_base_tip_; }
  const Vector7d& lower() const { return lower_; }
  const Vector7d& upper() const { return upper_; }

 private:
  void pseudo_inverse_of(const Matrix67d& J, Matrix76d& J_pinv, double& sigma_min, double& damping) const;

  Chain chain_;
  DiffIkParams params_;
  Vector7d lower_, upper_, mid_, half_range_, velocity_limit_;

  // Workspace (valid after linearize()).
  Jacobian6 J_dyn_;  // what chain.hpp's jacobian() fills; sized once here
  Vector7d q_ = Vector7d::Zero();
  Matrix67d J_ = Matrix67d::Zero();
  Matrix76d J_pinv_ = Matrix76d::Zero();
  Matrix7d N_ = Matrix7d::Identity();
  Vector7d grad_g_ = Vector7d::Zero();
  Eigen::Isometry3d T_base_tip_ = Eigen::Isometry3d::Identity();
  double sigma_min_ = 0, damping_ = 0;
  Matrix67d J_locked_ = Matrix67d::Zero();
  Matrix76d J_pinv_locked_ = Matrix76d::Zero();
};

// Clamps each joint to [lower, upper] of ik's chain.
Vector7d clamp_to_limits(const DiffIk& ik, const Vector7d& q);

}  // namespace cocarry
