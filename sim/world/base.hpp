#pragma once
// The omnidirectional base: four steerable differential drive pairs at the corners
// (Cosero). The body follows the commanded twist within speed and acceleration limits
// (the base is heavy and its motors stiff, so forces from the arms do not move it); the
// drive pairs' steering angles and wheel speeds follow from the analytic inverse
// kinematics; wheel odometry integrates the (noisy) wheel encoders back into a twist, so
// it drifts like a real one.

#include <array>
#include <random>

#include "core/devices/devices.hpp"
#include "core/kinematics/robot_model.hpp"

namespace cocarry::sim {

struct BaseParams {
  double command_timeout_s = 0.5;     // stop when no command arrived for this long
  double wheel_speed_noise = 0.01;    // relative std of each wheel encoder reading, per step
  double wheel_radius_error = 0.003;  // relative std of each wheel's true radius (fixed per seed)
  double steering_noise_rad = 0.002;  // std of each steering encoder reading
  double odometry_rate_hz = 100.0;    // encoders are read and odometry integrated at this rate
};

// Steering angles (in base_link, from +x) and wheel speeds of the four pairs.
struct DriveState {
  std::array<double, 4> steering_rad{};
  std::array<double, 8> wheel_speed_rad_s{};  // pair i: [2i] left, [2i+1] right
};

// Inverse kinematics of the drive pairs: the steady-state steering angle of pair i and
// its wheel speeds realising `twist`. `previous` keeps angles continuous: a pair turns by
// at most 90 degrees and reverses its wheels instead, and keeps its angle at zero speed.
// A pair's rotation (body yaw rate + steering rate) comes from the wheels' speed difference.
DriveState drive_inverse_kinematics(const BaseGeometry& geometry, const BaseTwist& twist,
                                    const DriveState& previous, double steering_rate_rad_s[4] = nullptr);

// Forward kinematics: the least-squares body twist that explains the pairs' wheel speeds
// and steering angles (what wheel odometry computes).
BaseTwist drive_forward_kinematics(const BaseGeometry& geometry, const DriveState& drives);

class OmniBase {
 public:
  OmniBase(const BaseGeometry& geometry, const BaseParams& params, std::uint64_t seed);

  void reset(double x_m, double y_m, double yaw_rad);
  void command(const BaseTwist& twist, double now_s);
  void step(double dt_s, double now_s);

  // True pose in the world and true body twist (base frame).
  double x_m() const { return x_; }
  double y_m() const { return y_; }
  double yaw_rad() const { return yaw_; }
  const BaseTwist& twist() const { return twist_; }
  const DriveState& drives() const { return drives_; }
  const Odometry& odometry() const { return odometry_; }
  const BaseGeometry& geometry() const { return geometry_; }

 private:
  BaseGeometry geometry_;
  BaseParams params_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::array<double, 8> radius_scale_{};  // true wheel radius / nominal radius
  double x_ = 0, y_ = 0, yaw_ = 0;
  BaseTwist twist_;
  BaseTwist command_;
  double command_time_s_ = -1e9;
  DriveState drives_;
  Odometry odometry_;
  double odometry_dt_s_ = 0;  // time since the last encoder reading
};

}  // namespace cocarry::sim
