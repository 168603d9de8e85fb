#include "hw/dynamixel/control_table.hpp"

#include <stdexcept>
#include <string>

namespace cocarry::hw::dxl {

const char* to_string(Reg reg) {
  switch (reg) {
    case Reg::model_number:
      return "model_number";
    case Reg::firmware_version:
      return "firmware_version";
    case Reg::id:
      return "id";
    case Reg::baud_rate:
      return "baud_rate";
    case Reg::return_delay_time:
      return "return_delay_time";
    case Reg::cw_angle_limit:
      return "cw_angle_limit";
    case Reg::ccw_angle_limit:
      return "ccw_angle_limit";
    case Reg::drive_mode:
      return "drive_mode";
    case Reg::operating_mode:
      return "operating_mode";
    case Reg::max_torque:
      return "max_torque";
    case Reg::status_return_level:
      return "status_return_level";
    case Reg::alarm_shutdown:
      return "alarm_shutdown";
    case Reg::torque_enable:
      return "torque_enable";
    case Reg::led:
      return "led";
    case Reg::hardware_error_status:
      return "hardware_error_status";
    case Reg::goal_position:
      return "goal_position";
    case Reg::moving_speed:
      return "moving_speed";
    case Reg::torque_limit:
      return "torque_limit";
    case Reg::present_position:
      return "present_position";
    case Reg::present_speed:
      return "present_speed";
    case Reg::present_load:
      return "present_load";
    case Reg::present_voltage:
      return "present_voltage";
    case Reg::present_temperature:
      return "present_temperature";
    case Reg::moving:
      return "moving";
    case Reg::count:
      break;
  }
  return "?";
}

const RegisterSpec* ModelSpec::find(Reg reg) const {
  for (const RegisterSpec& r : registers)
    if (r.reg == reg) return &r;
  return nullptr;
}

const RegisterSpec& ModelSpec::at(Reg reg) const {
  if (const RegisterSpec* r = find(reg)) return *r;
  throw std::invalid_argument(std::string(name) + " has no register " + to_string(reg));
}

const ModelSpec* find_model(std::string_view name) {
  for (const ModelSpec& m : known_models())
    if (m.name == name) return &m;
  return nullptr;
}

const ModelSpec* find_model(std::uint16_t model_number) {
  for (const ModelSpec& m : known_models())
    if (m.model_number == model_number) return &m;
  return nullptr;
}

std::int32_t decode_signed(std::uint32_t raw, SignEncoding encoding, int size) {
  if (encoding == SignEncoding::direction_bit10) {
    const std::int32_t magnitude = static_cast<std::int32_t>(raw & 0x3FF);
    return (raw & 0x400) ? -magnitude : magnitude;
  }
  if (size >= 4) return static_cast<std::int32_t>(raw);
  const std::uint32_t sign = 1u << (8 * size - 1);
  const std::uint32_t mask = (1u << (8 * size)) - 1;
  raw &= mask;
  return (raw & sign) ? static_cast<std::int32_t>(raw) - static_cast<std::int32_t>(mask + 1)
                      : static_cast<std::int32_t>(raw);
}

std::uint32_t encode_signed(std::int32_t value, SignEncoding encoding, int size) {
  if (encoding == SignEncoding::direction_bit10) {
    const std::uint32_t magnitude = static_cast<std::uint32_t>(value < 0 ? -value : value);
    return (magnitude > 0x3FF ? 0x3FF : magnitude) | (value < 0 ? 0x400u : 0u);
  }
  if (size >= 4) return static_cast<std::uint32_t>(value);
  return static_cast<std::uint32_t>(value) & ((1u << (8 * size)) - 1);
}

}  // namespace cocarry::hw::dxl
