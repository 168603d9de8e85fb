#include "core/control/arm_compliance.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cocarry {
namespace {

void require_non_negative(const Vector6d& v, const char* name) {
  for (int i = 0; i < kTaskDims; ++i)
    if (!(v[i] >= 0))
      throw std::invalid_argument(std::string("ArmComplianceParams.") + name + "[" + std::to_string(i) +
                                  "] = " + std::to_string(v[i]) + " must be >= 0");
}

}  // namespace

ArmCompliance::ArmCompliance(Chain chain, ArmComplianceParams params)
    : params_(params), ik_(std::move(chain), params.ik) {
  require_non_negative(params_.compliant_floor_nm, "compliant_floor_nm");
  require_non_negative(params_.compliant_gain, "compliant_gain");
  require_non_negative(params_.stiff_limit_nm, "stiff_limit_nm");
  require_non_negative(params_.responsibility_displacement, "responsibility_displacement");
  require_non_negative(params_.stiff_responsibility_displacement, "stiff_responsibility_displacement");
  require_non_negative(params_.pullback_speed, "pullback_speed");
  require_non_negative(params_.task_stiffness, "task_stiffness");
  require_non_negative(params_.compliant_stiffness, "compliant_stiffness");
  if (!(params_.servo_stiffness_nm_rad > 0))
    throw std::invalid_argument("ArmComplianceParams.servo_stiffness_nm_rad = " +
                                std::to_string(params_.servo_stiffness_nm_rad) + " must be > 0");
  if (!(params_.lead_time_s > 0))
    throw std::invalid_argument("ArmComplianceParams.lead_time_s = " + std::to_string(params_.lead_time_s) +
                                " must be > 0");
  if (!(params_.load_hold_margin >= 0) || !(params_.load_filter_s >= 0))
    throw std::invalid_argument(
        "ArmComplianceParams: load_hold_margin = " + std::to_string(params_.load_hold_margin) +
        ", load_filter_s = " + std::to_string(params_.load_filter_s) + " must be >= 0");
  if (!(params_.servo_damping_nm_s_rad >= 0) || !(params_.compliant_damping_compensation >= 0) ||
      !(params_.compliant_damping_compensation <= 1))
    throw std::invalid_argument(
        "ArmComplianceParams: servo_damping_nm_s_rad = " + std::to_string(params_.servo_damping_nm_s_rad) +
        " must be >= 0, " + "compliant_damping_compensation = " +
        std::to_string(params_.compliant_damping_compensation) + " must be in 0..1");
  if (!(params_.null_space_limit_nm >= 0) || !(params_.joint_torque_floor_nm >= 0))
    throw std::invalid_argument(
        "ArmComplianceParams: null_space_limit_nm = " + std::to_string(params_.null_space_limit_nm) +
        ", joint_torque_floor_nm = " + std::to_string(params_.joint_torque_floor_nm) + " must be >= 0");
  for (int i = 0; i < kIkDof; ++i) effort_limit_[i] = ik_.chain().joints[i].effort_limit;
}

void ArmCompliance::update(const Vector7d& q, const Eigen::Isometry3d& T_base_target,
                           const ComplianceMask& compliant, ArmServoCommand& command,
                           ArmComplianceStatus& status, const Vector7d& effort_nm, double dt_s,
                           const Vector7d& qd_rad_s) {
  const Eigen::Isometry3d& T_base_hand = ik_.linearize(q);
  status.T_base_hand = T_base_hand;
  // Target minus current: what the arm would have to move to get back.
  const Vector6d to_target = pose_error(T_base_target, T_base_hand);
  status.displacement = -to_target;

  // Intermediate target: in compliant directions only a bounded step toward the real
  // target, which sets the pull-back speed.
  Vector6d step = Vector6d::Zero();
  Vector6d stiff_error = Vector6d::Zero();
  for (int j = 0; j < kTaskDims; ++j) {
    if (compliant[j]) {
      const double max_step = params_.pullback_speed[j] * params_.lead_time_s;
      step[j] = std::clamp(to_target[j], -max_step, max_step);
    } else {
      stiff_error[j] = to_target[j];
    }
  }
  Vector7d dq;
  if (params_.goal_mapping == GoalMapping::pseudo_inverse) {
    // Everything through the differential IK of eq. (1), with its null-space motion.
    status.ik = ik_.solve((step + stiff_error) / params_.lead_time_s);
    dq = status.ik.qdot * params_.lead_time_s;
  } else {
    // Task-space springs: joint torque J^T K e, realised by the servos' own stiffness as
    // the goal offset J^T K e / kp; stiff directions with task_stiffness, compliant ones
    // with compliant_stiffness on the bounded pull-back step. Unlike J+ e this produces
    // no force in the compliant directions from a stiff one's error. The IK adds only its
    // null-space motion.
    status.ik = ik_.solve(Vector6d::Zero());
    dq = status.ik.qdot * params_.lead_time_s;
    const Vector6d force =
        params_.task_stiffness.cwiseProduct(stiff_error) + params_.compliant_stiffness.cwiseProduct(step);
    dq.noalias() += ik_.jacobian().transpose() * force / params_.servo_stiffness_nm_rad;
    if (params_.compliant_damping_compensation > 0) {
      // The servo's torque -kd qd, less the share of it that opposes the hand's motion in
      // the compliant directions: kp offset += c kd J+ S J qd.
      Vector6d v = ik_.jacobian() * qd_rad_s;
      for (int j = 0; j < kTaskDims; ++j)
        if (!compliant[j]) v[j] = 0;
      dq.noalias() += (params_.compliant_damping_compensation * params_.servo_damping_nm_s_rad /
                       params_.servo_stiffness_nm_rad) *
                      (ik_.pseudo_inverse() * v);
    }
  }
  // Goal offsets beyond what the joints may move in one lead time are scaled down (the
  // whole dq, so its direction is kept). With task_stiffness an offset is a torque: one
  // that the servo's effort limit allows must stay, or a held load (the table's weight on
  // the shoulder pitch) would be capped below the servo's strength and sag.
  const bool torque_offsets = params_.goal_mapping == GoalMapping::task_stiffness;
  double scale = 1.0;
  for (int i = 0; i < kIkDof; ++i) {
    double cap = ik_.chain().joints[i].velocity_limit * params_.lead_time_s;
    if (torque_offsets) cap = std::max(cap, effort_limit_[i] / params_.servo_stiffness_nm_rad);
    scale = std::max(scale, std::abs(dq[i]) / cap);
  }
  dq /= scale;
  const Vector7d goal = clamp_to_limits(ik_, q + dq);

  // Responsibilities (eq. 2, 3) and their row-normalised activation.
  const Matrix76d& J_pinv = ik_.pseudo_inverse();
  Matrix7d& A = status.activation;
  for (int j = 0; j < kTaskDims; ++j) {
    const double floor =
        compliant[j] ? params_.responsibility_displacement[j] : params_.stiff_responsibility_displacement[j];
    const double d = std::max(std::abs(to_target[j]), floor);
    A.col(j) = J_pinv.col(j).cwiseAbs() * d;
  }
  A.col(kTaskDims) = status.ik.qdot_null.cwiseAbs();
  for (int i = 0; i < kIkDof; ++i) {
    const double sum = A.row(i).sum();
    if (sum > 1e-12)
      A.row(i) /= sum;
    else
      A.row(i).setZero();
  }

  // Virtual task-space limits: compliant directions grow linearly with the displacement
  // (a virtual spring that the external force stretches), stiff ones hold at their limit.
  Vector7d& tau_x = status.virtual_limit_nm;
  for (int j = 0; j < kTaskDims; ++j)
    tau_x[j] =
        compliant[j]
            ? std::min(params_.compliant_floor_nm[j] + params_.compliant_gain[j] * std::abs(to_target[j]),
                       params_.stiff_limit_nm[j])
            : params_.stiff_limit_nm[j];
  tau_x[kTaskDims] = params_.null_space_limit_nm;
  const Vector7d tau_q = A * tau_x;

  // Load holding (see ArmComplianceParams::load_hold_margin): the servo torque balances
  // the external one, tau_servo = -J^T F, so F = -(J^T)+ tau_servo = -J+^T tau_servo.
  const Vector6d wrench = -(J_pinv.transpose() * effort_nm);
  const double a = std::clamp(dt_s / (params_.load_filter_s + dt_s), 0.0, 1.0);
  wrench_estimate_ += a * (wrench - wrench_estimate_);
  status.external_wrench = wrench_estimate_;
  Vector6d stiff_wrench = wrench_estimate_;
  for (int j = 0; j < kTaskDims; ++j)
    if (compliant[j]) stiff_wrench[j] = 0;
  status.load_floor_nm = params_.load_hold_margin * (ik_.jacobian().transpose() * stiff_wrench).cwiseAbs();

  for (int i = 0; i < kIkDof; ++i) {
    command.goal_rad[i] = goal[i];
    const double floor = std::max(params_.joint_torque_floor_nm, status.load_floor_nm[i]);
    command.torque_limit_nm[i] = std::min(std::max(tau_q[i], floor), effort_limit_[i]);
  }
}

}  // namespace cocarry
