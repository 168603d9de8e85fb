#pragma once
// An arm's seven Dynamixel servos behind core's ArmServos: per cycle one SYNC_WRITE of goal
// position and torque limit (two on 2.0, where the registers lie 12 bytes apart), and one read of present
// position, speed and load (2.0: SYNC_READ; 1.0: BULK_READ where every servo has it (MX), else one READ per
// servo, since the RX and EX know no multi-servo read). A servo reporting a hardware fault
// (overload, overheating, input voltage; 2.0's alert) or silent after the bus's retry makes
// read() return DeviceStatus::error, with last_error() naming the joint. Nothing
// allocates in read() or write().

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "core/devices/devices.hpp"
#include "hw/dynamixel/bus.hpp"
#include "hw/dynamixel/joint_servo.hpp"

namespace cocarry::hw::dxl {

struct DynamixelArmParams {
  std::string name = "arm";                      // names the device in errors ("left_arm")
  std::array<JointServoConfig, kArmDof> joints;  // shoulder to wrist
  // Joint speed cap start() writes (Moving Speed; 2.0 Profile Velocity) [rad/s]; 0: as
  // fast as each servo can.
  double moving_speed_rad_s = 0;
  // start() sets what the cycle relies on where it differs (EEPROM, so written only
  // then): Return Delay Time [us] (the factory's 500 us per answer would cost 3.5 ms a
  // cycle), and on 2.0 current-based position mode, in which Goal Current is the limit.
  bool configure = true;
  int return_delay_us = 0;
};

struct ArmServoCounters {
  std::uint64_t reads = 0, writes = 0;
  std::uint64_t read_errors = 0, write_errors = 0;  // calls that returned DeviceStatus::error
  // Per servo, after the bus's retry: no answer, a garbled one, a hardware fault bit, a
  // command error bit (the value was still used).
  std::array<std::uint32_t, kArmDof> timeouts{}, corrupt{}, hardware_errors{}, command_errors{};
};

class DynamixelArm final : public ArmServos {
 public:
  // The bus must outlive the arm. clock gives state stamps [s] (default: the steady
  // clock). Throws std::invalid_argument naming the joint for a servo whose protocol is
  // not the bus's, whose registers differ in layout from the first servo's, or whose id
  // repeats.
  DynamixelArm(DynamixelBus& bus, DynamixelArmParams params, std::function<double()> clock = {});

  // Pings each servo, checks its model number, configures it, reads its angle limits
  // and the registers the cycle's write spans, and turns its torque on. False with
  // last_error() set when a servo is missing, of another model, or refuses.
  [[nodiscard]] bool start();
  // Turns every servo's torque off (the arm goes limp); false if one did not confirm.
  [[nodiscard]] bool stop();

  DeviceStatus read(ArmJointState& state) override;
  DeviceStatus write(const ArmServoCommand& command) override;

  const char* last_error() const { return error_.data(); }
  const ArmServoCounters& counters() const { return counters_; }
  const JointServo& servo(int joint) const { return servos_[static_cast<std::size_t>(joint)]; }
  enum class ReadMethod : std::uint8_t { sync_read, bulk_read, one_by_one };
  ReadMethod read_method() const { return read_method_; }

 private:
  struct Span {
    std::uint16_t address = 0;
    std::uint16_t size = 0;
  };
  bool start_servo(std::size_t i);
  void fail(std::size_t joint, const char* what, const char* detail = "");
  // Hardware error text of a 2.0 servo whose status had the alert bit (one extra READ).
  void describe_alert(std::size_t joint, char* out, std::size_t size);
  // Sets reg's bytes in a span's copy, if the span holds reg.
  void field(std::span<std::uint8_t> bytes, const Span& span, Reg reg, std::uint32_t value) const;
  std::uint32_t field(std::span<const std::uint8_t> bytes, const Span& span, Reg reg) const;

  DynamixelBus& bus_;
  DynamixelArmParams params_;
  std::function<double()> clock_;
  std::array<JointServo, kArmDof> servos_;
  const ModelSpec& layout_;  // the first servo's model: every servo shares its addresses
  ReadMethod read_method_ = ReadMethod::one_by_one;
  // The cycle's writes: one span, or two where the gap between the registers costs more
  // bytes than a second sync write's header.
  std::array<Span, 2> write_spans_{};
  std::size_t write_span_count_ = 0;
  Span read_span_;
  std::array<std::uint8_t, kArmDof> ids_{};
  std::array<std::int32_t, kArmDof> min_ticks_{}, max_ticks_{};
  static constexpr std::size_t kMaxSpan = 24;
  std::array<std::array<std::uint8_t, kArmDof * kMaxSpan>, 2> write_bytes_{};
  std::array<std::uint8_t, kArmDof * kMaxSpan> read_bytes_{};
  std::array<BulkReadItem, kArmDof> bulk_items_{};
  std::array<TxStatus, kArmDof> statuses_{};
  std::array<char, 192> error_{};
  ArmServoCounters counters_;
  bool started_ = false;
};

}  // namespace cocarry::hw::dxl
