#pragma once
// A minimal model of a position-controlled, back-drivable servo arm for the unit tests of
// ArmCompliance (the in-world tests use sim/world's servos): each joint is an independent
// inertia driven by a torque-limited PD position loop, tau = clamp(kp (goal - q) -
// kd qdot, +-limit), plus the external wrench mapped through J^T and viscous friction.
// Gravity and the coupling of the joints' inertias are left out on purpose: the tests
// check the controller's torque distribution, not the arm's dynamics.

#include <algorithm>

#include "core/devices/devices.hpp"
#include "core/kinematics/diff_ik.hpp"

namespace cocarry::test {

struct ServoArmModel {
  Chain chain;
  Vector7d q = Vector7d::Zero();
  Vector7d qd = Vector7d::Zero();
  double kp_nm_rad = 300;  // ~10 N m at 2 degrees, a stiff Dynamixel
  double kd_nms_rad = 15;  // position-loop time constant kd / kp = 0.05 s
  double inertia_kgm2 = 0.05;
  double friction_nms_rad = 0.2;
  Jacobian6 J = Jacobian6::Zero(6, kIkDof);
  Vector7d servo_torque = Vector7d::Zero();  // last applied, what "present load" reports

  // wrench_base = (force [N], torque [N m]) on the hand, in the chain's base frame.
  void step(const ArmServoCommand& cmd, const Vector6d& wrench_base, double dt_s) {
    jacobian(chain, q, J);
    const Vector7d tau_ext = J.transpose() * wrench_base;
    for (int i = 0; i < kIkDof; ++i) {
      const double lim = cmd.torque_limit_nm[i];
      const double tau = std::clamp(kp_nm_rad * (cmd.goal_rad[i] - q[i]) - kd_nms_rad * qd[i], -lim, lim);
      servo_torque[i] = tau;
      const double qdd = (tau + tau_ext[i] - friction_nms_rad * qd[i]) / inertia_kgm2;
      qd[i] += qdd * dt_s;
      q[i] += qd[i] * dt_s;
      const ChainJoint& j = chain.joints[i];
      if (q[i] < j.lower || q[i] > j.upper) {
        q[i] = std::clamp(q[i], j.lower, j.upper);
        qd[i] = 0;
      }
    }
  }

  Eigen::Isometry3d hand() const { return forward_kinematics(chain, q); }
};

}  // namespace cocarry::test
