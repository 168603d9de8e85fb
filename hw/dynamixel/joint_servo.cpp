#include "hw/dynamixel/joint_servo.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cocarry::hw::dxl {
namespace {

std::int32_t round_to_int(double v, double lo, double hi) {
  return static_cast<std::int32_t>(std::lround(std::clamp(v, lo, hi)));
}

}  // namespace

JointServo::JointServo(JointServoConfig config) : config_(std::move(config)) {
  const std::string where = "servo of joint '" + config_.joint + "'";
  if (!config_.model) throw std::invalid_argument(where + ": unknown model");
  if (config_.id > kMaxId) throw std::invalid_argument(where + ": id must be 0..252");
  if (config_.sign != 1.0 && config_.sign != -1.0)
    throw std::invalid_argument(where + ": sign must be 1 or -1");
  if (!(config_.ratio > 0) || !std::isfinite(config_.ratio))
    throw std::invalid_argument(where + ": ratio must be finite and > 0");
  if (!std::isfinite(config_.offset)) throw std::invalid_argument(where + ": offset must be finite");
  if (config_.servos < 1 || config_.servos > 2)
    throw std::invalid_argument(where + ": servos must be 1 or 2");
  const ModelSpec& m = *config_.model;
  joint_per_tick_ = m.rad_per_tick / std::abs(config_.ratio);
  max_effort_ = m.stall_torque_nm * std::abs(config_.ratio) * config_.servos;
  const std::int32_t turn = static_cast<std::int32_t>(std::lround(2 * M_PI / m.rad_per_tick));
  min_ticks_ = m.multi_turn ? m.position_center_ticks - 256 * turn : m.position_min_ticks;
  max_ticks_ = m.multi_turn ? m.position_center_ticks + 256 * turn : m.position_max_ticks;
}

double JointServo::min_position() const {
  return std::min(joint_position(min_ticks_), joint_position(max_ticks_));
}
double JointServo::max_position() const {
  return std::max(joint_position(min_ticks_), joint_position(max_ticks_));
}

std::int32_t JointServo::position_ticks(double q) const {
  const double ticks = model().position_center_ticks + config_.sign * (q - config_.offset) / joint_per_tick_;
  return round_to_int(ticks, min_ticks_, max_ticks_);
}

double JointServo::joint_position(std::int32_t ticks) const {
  return config_.offset + config_.sign * (ticks - model().position_center_ticks) * joint_per_tick_;
}

double JointServo::joint_velocity(std::int32_t units) const {
  return config_.sign * units * model().rad_s_per_speed_unit / std::abs(config_.ratio);
}

std::int32_t JointServo::speed_units(double v) const {
  const double max = model().speed_max_units;
  return round_to_int(config_.sign * v * std::abs(config_.ratio) / model().rad_s_per_speed_unit, -max, max);
}

std::uint32_t JointServo::torque_limit_units(double effort) const {
  const double fraction = std::min(std::abs(effort) / max_effort_, 1.0);
  const double units =
      std::min<double>(fraction / model().torque_fraction_per_unit, model().torque_limit_max_units);
  return static_cast<std::uint32_t>(std::lround(units));
}

double JointServo::torque_limit_effort(std::uint32_t units) const {
  return std::min<double>(units, model().torque_limit_max_units) * model().torque_fraction_per_unit *
         max_effort_;
}

double JointServo::joint_effort(std::int32_t load_units) const {
  return config_.sign * load_units * model().torque_fraction_per_unit * max_effort_;
}

std::int32_t JointServo::load_units(double effort) const {
  const double full = 1.0 / model().torque_fraction_per_unit;
  const double cap = model().load_encoding == SignEncoding::direction_bit10 ? 1023.0 : full;
  return round_to_int(config_.sign * effort / max_effort_ * full, -cap, cap);
}

}  // namespace cocarry::hw::dxl
