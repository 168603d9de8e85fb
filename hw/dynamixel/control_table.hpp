#pragma once
// Control tables of the Dynamixel models cocarry drives, as data (hw/dynamixel/models.cpp):
// each model's registers (address, size, access, power-on value) and the units that turn
// register values into SI. A driver or emulator names registers (Reg); the model says
// where they are. Figures are the ROBOTIS e-manual's (cited per model in models.cpp).

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "hw/dynamixel/protocol.hpp"

namespace cocarry::hw::dxl {

// Registers by meaning. Where the generations differ the name says what the register
// does for this driver: torque_limit is 1.0's Torque Limit (34) and, in current-based
// position mode, 2.0's Goal Current (102); present_load is 1.0's Present Load (40) and
// 2.0's Present Current (126); moving_speed is 1.0's Moving Speed (32) and 2.0's
// Profile Velocity (112).
enum class Reg : std::uint8_t {
  model_number,
  firmware_version,
  id,
  baud_rate,
  return_delay_time,
  cw_angle_limit,   // 1.0; 2.0: Min Position Limit
  ccw_angle_limit,  // 1.0; 2.0: Max Position Limit
  drive_mode,
  operating_mode,  // 2.0
  max_torque,      // 1.0 Max Torque (EEPROM); 2.0 Current Limit
  status_return_level,
  alarm_shutdown,
  torque_enable,
  led,
  hardware_error_status,  // 2.0
  goal_position,
  moving_speed,
  torque_limit,
  present_position,
  present_speed,
  present_load,
  present_voltage,
  present_temperature,
  moving,
  count
};
const char* to_string(Reg reg);

enum class Access : std::uint8_t { read, read_write };

struct RegisterSpec {
  Reg reg = Reg::count;
  std::uint16_t address = 0;
  std::uint8_t size = 0;  // bytes: 1, 2 or 4
  Access access = Access::read;
  bool eeprom = false;    // kept over power cycles; 2.0 refuses writes while torque is on
  std::int64_t init = 0;  // power-on value (EEPROM: factory default)
};

// How a signed quantity is encoded.
enum class SignEncoding : std::uint8_t {
  direction_bit10,  // 1.0: magnitude in bits 0..9, bit 10 set = clockwise (negative)
  twos_complement,  // 2.0: the register's size in two's complement
};

struct ModelSpec {
  std::string_view name;  // "RX-28"
  std::uint16_t model_number = 0;
  Protocol protocol = Protocol::v1;
  std::span<const RegisterSpec> registers;
  std::uint16_t table_size = 0;  // bytes of the control table the emulator keeps

  // Position: ticks over the joint-mode range, counter-clockwise positive; the centre
  // tick is the horn's neutral position.
  std::int32_t position_min_ticks = 0, position_max_ticks = 0;
  std::int32_t position_center_ticks = 0;
  double rad_per_tick = 0;
  bool multi_turn = false;  // 2.0 extended position mode: +-256 turns beyond the range

  double rad_s_per_speed_unit = 0;  // present speed / moving speed unit
  double no_load_speed_rad_s = 0;   // at stall_voltage_v (the emulator's servo model)
  SignEncoding speed_encoding = SignEncoding::direction_bit10;
  std::int32_t speed_max_units = 0;  // magnitude

  // Torque: stall torque at the voltage given; the torque limit and present load
  // registers count fractions of it (1.0: 1023 = 100 %; 2.0: current units over the
  // stall current, the torque taken as proportional to the current).
  double stall_torque_nm = 0;
  double stall_voltage_v = 0;
  double torque_fraction_per_unit = 0;
  std::int32_t torque_limit_max_units = 0;
  SignEncoding load_encoding = SignEncoding::direction_bit10;

  bool has_sync_read = false;  // 2.0 SYNC_READ
  bool has_bulk_read = false;  // 1.0 BULK_READ: the MX series only

  // The register, or nullptr if this model has none.
  const RegisterSpec* find(Reg reg) const;
  // The register; throws std::invalid_argument naming the model and register if missing.
  const RegisterSpec& at(Reg reg) const;
};

std::span<const ModelSpec> known_models();
// By name ("RX-64", case-sensitive) or model number; nullptr if unknown.
const ModelSpec* find_model(std::string_view name);
const ModelSpec* find_model(std::uint16_t model_number);

// Signed register values.
std::int32_t decode_signed(std::uint32_t raw, SignEncoding encoding, int size);
std::uint32_t encode_signed(std::int32_t value, SignEncoding encoding, int size);

}  // namespace cocarry::hw::dxl
