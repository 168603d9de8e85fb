// The control tables, as the ROBOTIS e-manual gives them (emanual.robotis.com/docs/en/dxl/...):
// rx/rx-28, rx/rx-64, ex/ex-106+, mx/mx-64 (Protocol 1.0) and x/xm540-w270 (Protocol 2.0). Only the
// registers a driver or the emulator touches are listed; the emulator keeps the whole
// table's bytes.
#include <array>
#include <cmath>

#include "hw/dynamixel/control_table.hpp"

namespace cocarry::hw::dxl {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kRpm = 2.0 * M_PI / 60.0;
constexpr auto R = Access::read;
constexpr auto RW = Access::read_write;

// RX-28, RX-64 and EX-106+ share Protocol 1.0's table layout; of the registers listed their
// defaults differ only in the model number and the CCW angle limit (1023 or 4095), and the
// EX-106+ adds Drive Mode (10, master/slave pairs), which is reserved on the RX.
constexpr std::array<RegisterSpec, 21> v1_table(std::uint16_t model, std::int64_t ccw_limit) {
  return {{
      {Reg::model_number, 0, 2, R, true, model},
      {Reg::firmware_version, 2, 1, R, true, 0},
      {Reg::id, 3, 1, RW, true, 1},
      {Reg::baud_rate, 4, 1, RW, true, 34},           // 57600 bps; 1 = 1 Mbps
      {Reg::return_delay_time, 5, 1, RW, true, 250},  // 2 us units
      {Reg::cw_angle_limit, 6, 2, RW, true, 0},
      {Reg::ccw_angle_limit, 8, 2, RW, true, ccw_limit},
      {Reg::max_torque, 14, 2, RW, true, 1023},
      {Reg::status_return_level, 16, 1, RW, true, 2},
      {Reg::alarm_shutdown, 18, 1, RW, true, 36},  // overheating | overload
      {Reg::torque_enable, 24, 1, RW, false, 0},
      {Reg::led, 25, 1, RW, false, 0},
      {Reg::goal_position, 30, 2, RW, false, 0},
      {Reg::moving_speed, 32, 2, RW, false, 0},     // 0: as fast as the servo can
      {Reg::torque_limit, 34, 2, RW, false, 1023},  // power-on: Max Torque
      {Reg::present_position, 36, 2, R, false, 0},
      {Reg::present_speed, 38, 2, R, false, 0},
      {Reg::present_load, 40, 2, R, false, 0},
      {Reg::present_voltage, 42, 1, R, false, 148},  // 0.1 V
      {Reg::present_temperature, 43, 1, R, false, 35},
      {Reg::moving, 46, 1, R, false, 0},
  }};
}

constexpr std::array<RegisterSpec, 22> ex_table() {
  std::array<RegisterSpec, 22> out{};
  const auto common = v1_table(107, 4095);
  for (std::size_t i = 0; i < common.size(); ++i) out[i] = common[i];
  out[21] = {Reg::drive_mode, 10, 1, RW, true, 0};
  return out;
}

constexpr auto kRx28Registers = v1_table(28, 1023);
constexpr auto kRx64Registers = v1_table(64, 1023);
constexpr auto kEx106Registers = ex_table();
// The MX-64 in Protocol 1.0 keeps the RX layout for every register listed (its PID gains
// replace the compliance bytes 26..29, which are not listed) and adds BULK_READ.
constexpr auto kMx64Registers = v1_table(310, 4095);

// XM540-W270, Protocol 2.0.
constexpr std::array<RegisterSpec, 22> kXm540Registers{{
    {Reg::model_number, 0, 2, R, true, 1120},
    {Reg::firmware_version, 6, 1, R, true, 0},
    {Reg::id, 7, 1, RW, true, 1},
    {Reg::baud_rate, 8, 1, RW, true, 1},  // 57600 bps; 3 = 1 Mbps
    {Reg::return_delay_time, 9, 1, RW, true, 250},
    {Reg::drive_mode, 10, 1, RW, true, 0},
    {Reg::operating_mode, 11, 1, RW, true, 3},  // 3 position, 4 extended position, 5 current-based position
    {Reg::max_torque, 38, 2, RW, true, 2047},   // Current Limit, 2.69 mA units
    {Reg::ccw_angle_limit, 48, 4, RW, true, 4095},  // Max Position Limit
    {Reg::cw_angle_limit, 52, 4, RW, true, 0},      // Min Position Limit
    {Reg::alarm_shutdown, 63, 1, RW, true, 52},     // overload | electrical shock | overheating
    {Reg::torque_enable, 64, 1, RW, false, 0},
    {Reg::led, 65, 1, RW, false, 0},
    {Reg::status_return_level, 68, 1, RW, false, 2},
    {Reg::hardware_error_status, 70, 1, R, false, 0},
    {Reg::torque_limit, 102, 2, RW, false, 2047},  // Goal Current
    {Reg::moving_speed, 112, 4, RW, false, 0},     // Profile Velocity, 0 = unlimited
    {Reg::goal_position, 116, 4, RW, false, 0},
    {Reg::moving, 122, 1, R, false, 0},
    {Reg::present_load, 126, 2, R, false, 0},  // Present Current
    {Reg::present_speed, 128, 4, R, false, 0},
    {Reg::present_position, 132, 4, R, false, 0},
}};
// Present Input Voltage (144) and Present Temperature (146) are outside the listed set
// on purpose: the driver does not read them each cycle.

constexpr double kV1SpeedUnit = 0.111 * kRpm;  // "about 0.111 rpm"
constexpr double kXSpeedUnit = 0.229 * kRpm;

const std::array<ModelSpec, 5> kModels{{
    {.name = "RX-28",
     .model_number = 28,
     .protocol = Protocol::v1,
     .registers = kRx28Registers,
     .table_size = 50,
     .position_min_ticks = 0,
     .position_max_ticks = 1023,
     .position_center_ticks = 512,
     .rad_per_tick = 300.0 * kDeg / 1023.0,  // 0..1023 over 300 degrees
     .rad_s_per_speed_unit = kV1SpeedUnit,
     .no_load_speed_rad_s = 85 * kRpm,
     .speed_encoding = SignEncoding::direction_bit10,
     .speed_max_units = 1023,
     .stall_torque_nm = 3.7,  // at 18.5 V, 1.9 A
     .stall_voltage_v = 18.5,
     .torque_fraction_per_unit = 1.0 / 1023.0,
     .torque_limit_max_units = 1023,
     .load_encoding = SignEncoding::direction_bit10},
    {.name = "RX-64",
     .model_number = 64,
     .protocol = Protocol::v1,
     .registers = kRx64Registers,
     .table_size = 50,
     .position_min_ticks = 0,
     .position_max_ticks = 1023,
     .position_center_ticks = 512,
     .rad_per_tick = 300.0 * kDeg / 1023.0,
     .rad_s_per_speed_unit = kV1SpeedUnit,
     .no_load_speed_rad_s = 64 * kRpm,
     .speed_encoding = SignEncoding::direction_bit10,
     .speed_max_units = 1023,
     .stall_torque_nm = 5.3,  // at 18.5 V, 2.6 A
     .stall_voltage_v = 18.5,
     .torque_fraction_per_unit = 1.0 / 1023.0,
     .torque_limit_max_units = 1023,
     .load_encoding = SignEncoding::direction_bit10},
    // The e-manual's Goal Position text for the EX-106+ repeats the RX figures (0..1023,
    // 0.29 degrees); its specification (0.06 degrees, 0..251 degrees) and CCW angle limit
    // default (4095) say 4096 ticks over 250.92 degrees.
    {.name = "EX-106+",
     .model_number = 107,
     .protocol = Protocol::v1,
     .registers = kEx106Registers,
     .table_size = 58,
     .position_min_ticks = 0,
     .position_max_ticks = 4095,
     .position_center_ticks = 2048,
     .rad_per_tick = 250.92 * kDeg / 4095.0,
     .rad_s_per_speed_unit = kV1SpeedUnit,
     .no_load_speed_rad_s = 91 * kRpm,
     .speed_encoding = SignEncoding::direction_bit10,
     .speed_max_units = 1023,
     .stall_torque_nm = 10.9,  // at 18.5 V, 7 A
     .stall_voltage_v = 18.5,
     .torque_fraction_per_unit = 1.0 / 1023.0,
     .torque_limit_max_units = 1023,
     .load_encoding = SignEncoding::direction_bit10},
    {.name = "MX-64",
     .model_number = 310,
     .protocol = Protocol::v1,
     .registers = kMx64Registers,
     .table_size = 74,
     .position_min_ticks = 0,
     .position_max_ticks = 4095,
     .position_center_ticks = 2048,
     .rad_per_tick = 2.0 * M_PI / 4096.0,  // 0.088 degrees
     .rad_s_per_speed_unit = 0.114 * kRpm,
     .no_load_speed_rad_s = 63 * kRpm,
     .speed_encoding = SignEncoding::direction_bit10,
     .speed_max_units = 1023,
     .stall_torque_nm = 6.0,  // at 12 V, 4.1 A
     .stall_voltage_v = 12.0,
     .torque_fraction_per_unit = 1.0 / 1023.0,
     .torque_limit_max_units = 1023,
     .load_encoding = SignEncoding::direction_bit10,
     .has_bulk_read = true},
    {.name = "XM540-W270",
     .model_number = 1120,
     .protocol = Protocol::v2,
     .registers = kXm540Registers,
     .table_size = 148,
     .position_min_ticks = 0,
     .position_max_ticks = 4095,
     .position_center_ticks = 2048,
     .rad_per_tick = 2.0 * M_PI / 4096.0,
     .multi_turn = true,
     .rad_s_per_speed_unit = kXSpeedUnit,
     .no_load_speed_rad_s = 30 * kRpm,
     .speed_encoding = SignEncoding::twos_complement,
     .speed_max_units = 1023,
     .stall_torque_nm = 10.6,  // at 12 V, 4.4 A (2.409 N m / A)
     .stall_voltage_v = 12.0,
     .torque_fraction_per_unit = 0.00269 / 4.4,  // 2.69 mA per unit over the stall current
     .torque_limit_max_units = 2047,
     .load_encoding = SignEncoding::twos_complement,
     .has_sync_read = true},
}};

}  // namespace

std::span<const ModelSpec> known_models() { return kModels; }

}  // namespace cocarry::hw::dxl
