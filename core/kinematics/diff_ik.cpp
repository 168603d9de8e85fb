#include "core/kinematics/diff_ik.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cocarry {

Vector6d pose_error(const Eigen::Isometry3d& T_target, const Eigen::Isometry3d& T_current) {
  Vector6d e;
  e.head<3>() = T_target.translation() - T_current.translation();
  const Eigen::AngleAxisd dR(T_target.linear() * T_current.linear().transpose());
  e.tail<3>() = dR.axis() * dR.angle();
  return e;
}

DiffIk::DiffIk(Chain chain, DiffIkParams params) : chain_(std::move(chain)), params_(params) {
  if (chain_.dof() != kIkDof)
    throw std::invalid_argument("DiffIk: chain '" + chain_.tip_frame + "' has " +
                                std::to_string(chain_.dof()) + " joints, expected " + std::to_string(kIkDof));
  if (!(params_.alpha >= 0) || !(params_.singular_threshold > 0) || !(params_.damping_max >= 0))
    throw std::invalid_argument("DiffIk: invalid params (alpha " + std::to_string(params_.alpha) +
                                ", threshold " + std::to_string(params_.singular_threshold) + ", damping " +
                                std::to_string(params_.damping_max) + ")");
  for (int i = 0; i < kIkDof; ++i) {
    const ChainJoint& j = chain_.joints[i];
    if (!(j.upper > j.lower) || !(j.velocity_limit > 0))
      throw std::invalid_argument("DiffIk: joint '" + j.name + "' has range [" + std::to_string(j.lower) +
                                  ", " + std::to_string(j.upper) + "] and velocity limit " +
                                  std::to_string(j.velocity_limit));
    lower_[i] = j.lower;
    upper_[i] = j.upper;
    mid_[i] = 0.5 * (j.lower + j.upper);
    half_range_[i] = 0.5 * (j.upper - j.lower);
    velocity_limit_[i] = j.velocity_limit;
  }
  J_dyn_.resize(6, kIkDof);
}

void DiffIk::pseudo_inverse_of(const Matrix67d& J, Matrix76d& J_pinv, double& sigma_min,
                               double& damping) const {
  // J+ = J^T (J J^T + lambda^2 I)^-1 through the eigen-decomposition of J J^T, which also
  // gives the smallest singular value that sets the damping.
  const Matrix6d JJt = J * J.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix6d> es(JJt);
  const Vector6d ev = es.eigenvalues().cwiseMax(0.0);
  sigma_min = std::sqrt(ev[0]);
  const double thr = params_.singular_threshold;
  double lambda2 = 0;
  if (sigma_min < thr) {
    const double r = sigma_min / thr;
    lambda2 = (1.0 - r * r) * params_.damping_max * params_.damping_max;
  }
  damping = std::sqrt(lambda2);
  Vector6d inv;
  for (int i = 0; i < 6; ++i) {
    const double d = ev[i] + lambda2;
    inv[i] = d > 1e-12 ? 1.0 / d : 0.0;
  }
  const Matrix6d& U = es.eigenvectors();
  J_pinv.noalias() = J.transpose() * (U * inv.asDiagonal() * U.transpose());
}

const Eigen::Isometry3d& DiffIk::linearize(const Vector7d& q) {
  q_ = q;
  T_base_tip_ = cocarry::jacobian(chain_, q, J_dyn_);
  J_ = J_dyn_;
  pseudo_inverse_of(J_, J_pinv_, sigma_min_, damping_);
  N_.setIdentity();
  N_.noalias() -= J_pinv_ * J_;
  // g rises toward the middle of each range, so its gradient points away from the limits.
  grad_g_ = -params_.joint_limit_weight * (q - mid_).cwiseQuotient(half_range_.cwiseProduct(half_range_));
  return T_base_tip_;
}

DiffIkResult DiffIk::solve(const Vector6d& xdot) {
  DiffIkResult r;
  r.sigma_min = sigma_min_;
  r.damping = damping_;
  r.qdot_null.noalias() = params_.alpha * (N_ * grad_g_);
  r.qdot.noalias() = J_pinv_ * xdot;
  r.qdot += r.qdot_null;

  // Joint clamping: a joint at a limit that would move further out is locked and the
  // task re-solved with the others.
  bool lock[kIkDof] = {};
  for (int i = 0; i < kIkDof; ++i) {
    const double m = params_.limit_margin_rad;
    lock[i] = (q_[i] <= lower_[i] + m && r.qdot[i] < 0) || (q_[i] >= upper_[i] - m && r.qdot[i] > 0);
    r.locked_joints += lock[i] ? 1 : 0;
  }
  if (r.locked_joints > 0) {
    J_locked_ = J_;
    Vector7d grad = grad_g_;
    for (int i = 0; i < kIkDof; ++i)
      if (lock[i]) {
        J_locked_.col(i).setZero();
        grad[i] = 0;
      }
    double sigma = 0, damping = 0;
    pseudo_inverse_of(J_locked_, J_pinv_locked_, sigma, damping);
    r.damping = damping;
    Matrix7d N = Matrix7d::Identity();
    N.noalias() -= J_pinv_locked_ * J_locked_;
    r.qdot.noalias() = J_pinv_locked_ * xdot;
    r.qdot.noalias() += params_.alpha * (N * grad);
  }

  double scale = 1.0;
  for (int i = 0; i < kIkDof; ++i) scale = std::max(scale, std::abs(r.qdot[i]) / velocity_limit_[i]);
  if (!std::isfinite(scale)) {
    r.qdot.setZero();
    r.velocity_scale = 0;
    return r;
  }
  r.qdot /= scale;
  r.velocity_scale = 1.0 / scale;
  return r;
}

Vector7d clamp_to_limits(const DiffIk& ik, const Vector7d& q) {
  return q.cwiseMax(ik.lower()).cwiseMin(ik.upper());
}

}  // namespace cocarry
