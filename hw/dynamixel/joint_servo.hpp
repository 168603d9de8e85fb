#pragma once
// One servo behind one joint: which servo (model, id) and how its horn moves the joint
// (direction, zero, transmission). Both sides of the wire use it: the driver to turn
// register values into joint units, an emulator backed by a simulated joint to turn them
// back. Joint units are radians for a revolute joint and metres for a prismatic one.

#include <cstdint>
#include <string>

#include "hw/dynamixel/control_table.hpp"

namespace cocarry::hw::dxl {

struct JointServoConfig {
  std::string joint;  // the joint's name, which names the servo in errors ("left_elbow")
  const ModelSpec* model = nullptr;
  std::uint8_t id = 1;
  double sign = 1.0;    // +1: the joint moves positive as the horn turns counter-clockwise
  double offset = 0.0;  // the joint's position at the centre tick [rad or m]
  // Servo radians per joint unit: 1 for a horn driving the joint directly, the reduction
  // of a gear (> 1), or 2 pi / lead for a spindle [rad/m].
  double ratio = 1.0;
  int servos = 1;  // 2: an EX-106+ master/slave pair on one id (twice the torque)
};

class JointServo {
 public:
  // Throws std::invalid_argument naming the joint for an unknown model, an id out of
  // range, a zero ratio or a sign other than +-1.
  explicit JointServo(JointServoConfig config);

  const JointServoConfig& config() const { return config_; }
  const ModelSpec& model() const { return *config_.model; }
  std::uint8_t id() const { return config_.id; }
  const std::string& joint() const { return config_.joint; }

  // The joint's range the servo's position range covers (ticks clamped at its ends;
  // multi-turn models: +-256 turns).
  double min_position() const;
  double max_position() const;
  // Joint torque (or force) at a torque limit of 100 %: stall torque x ratio x servos.
  double max_effort() const { return max_effort_; }

  std::int32_t position_ticks(double joint_position) const;  // clamped to the range
  double joint_position(std::int32_t ticks) const;
  double joint_velocity(std::int32_t speed_units) const;  // signed units
  std::int32_t speed_units(double joint_velocity) const;  // signed, saturated
  std::uint32_t torque_limit_units(double effort) const;  // |effort| capped at max_effort()
  double torque_limit_effort(std::uint32_t units) const;
  double joint_effort(std::int32_t load_units) const;  // signed present load
  std::int32_t load_units(double joint_effort) const;  // signed, saturated at 100 %

 private:
  JointServoConfig config_;
  double joint_per_tick_ = 0;
  double max_effort_ = 0;
  std::int32_t min_ticks_ = 0, max_ticks_ = 0;
};

}  // namespace cocarry::hw::dxl
