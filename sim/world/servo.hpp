#pragma once
// Dynamixel-like position servos. Each joint: inertia * qdd = tau_servo - damping * qd
// - friction(qd) + tau_external, with tau_servo = clamp(Kp (q_goal - q) - Kd qd,
// -tau_limit, +tau_limit): a stiff spring that saturates at its (runtime-settable) torque
// limit, so a larger external torque back-drives the joint. The arm's own weight is
// assumed compensated (not simulated); loads at the hands arrive as tau_external = J^T F.
// Semi-implicit Euler; stable for the defaults at dt <= 2 ms.

#include <algorithm>
#include <array>
#include <cmath>

#include "core/devices/devices.hpp"

namespace cocarry::sim {

struct ServoParams {
  double kp_nm_rad = 200.0;     // position gain: full torque within a few degrees, like a Dynamixel
  double kd_nm_s_rad = 4.0;     // velocity gain
  double inertia_kg_m2 = 0.05;  // link + reflected rotor inertia about the axis
  double damping_nm_s_rad = 0.2;
  double coulomb_friction_nm = 0.05;
  double friction_velocity_rad_s = 0.01;  // friction saturates above this speed (regularised)
};

struct ServoJoint {
  double q = 0, qd = 0;
  double goal = 0;
  double torque_limit = 0;  // N m, >= 0
  double lower = -M_PI, upper = M_PI;
  double servo_torque = 0;  // last applied servo torque (what "present load" reports)

  // Advances one step under an external torque (N m).
  void step(const ServoParams& p, double tau_external, double dt_s) {
    const double tau_cmd = p.kp_nm_rad * (goal - q) - p.kd_nm_s_rad * qd;
    servo_torque = std::clamp(tau_cmd, -torque_limit, torque_limit);
    const double friction = p.coulomb_friction_nm * std::clamp(qd / p.friction_velocity_rad_s, -1.0, 1.0);
    const double qdd = (servo_torque - p.damping_nm_s_rad * qd - friction + tau_external) / p.inertia_kg_m2;
    qd += qdd * dt_s;
    q += qd * dt_s;
    // Mechanical end stops: inelastic.
    if (q < lower) {
      q = lower;
      qd = std::max(qd, 0.0);
    } else if (q > upper) {
      q = upper;
      qd = std::min(qd, 0.0);
    }
  }
};

// Seven servos of one arm (shoulder to wrist).
struct ServoArm {
  std::array<ServoParams, kArmDof> params{};
  std::array<ServoJoint, kArmDof> joints{};

  void step(const ArmVector& tau_external, double dt_s) {
    for (int i = 0; i < kArmDof; ++i) joints[i].step(params[i], tau_external[i], dt_s);
  }
};

// A positioned joint (trunk lift, torso yaw, head pan/tilt): a stiff position loop with a
// velocity limit; loads do not move it.
struct PositionJointSim {
  double position = 0, velocity = 0, goal = 0;
  double lower = 0, upper = 1;
  double max_velocity = 0.1;  // m/s or rad/s
  double gain_1_s = 10.0;     // proportional gain of the position loop

  void step(double dt_s) {
    const double g = std::clamp(goal, lower, upper);
    velocity = std::clamp(gain_1_s * (g - position), -max_velocity, max_velocity);
    position += velocity * dt_s;
  }
};

}  // namespace cocarry::sim
