#pragma once
// An arm's servos on an emulated bus whose mechanics are a core ArmServos device (the
// simulated arm) instead of the emulator's servo model, so that the robot loop can run
// through the driver and the wire protocol against the simulated world: an instruction
// that writes their goal position, torque limit or torque enable becomes one write of the
// device (joint units through each servo's JointServo), and one that reads them first
// reads the device and sets their present registers (quantised to the servos' units).
// At construction each servo's goal is set to where the device is, as a servo powers up
// holding its position.

#include <array>
#include <cstdint>

#include "core/devices/devices.hpp"
#include "hw/dynamixel/arm_servos.hpp"
#include "hw/dynamixel/emulator/bus_emulator.hpp"

namespace cocarry::hw::dxl::emu {

class DeviceBackedArm final : public InstructionObserver {
 public:
  // Adds the arm's servos to the bus and observes it; both must outlive this. Throws
  // std::invalid_argument as BusEmulator::add and JointServo do.
  DeviceBackedArm(BusEmulator& bus, ArmServos& device, const DynamixelArmParams& params);

  void before(const DecodedPacket& instruction) override;
  void after(const DecodedPacket& instruction) override;

  std::uint64_t device_reads() const { return device_reads_; }
  std::uint64_t device_writes() const { return device_writes_; }
  std::uint64_t device_errors() const { return device_errors_; }

 private:
  bool mine(std::uint8_t id) const;
  // Whether the instruction names one of this arm's servos, and whether it reads or writes.
  bool touches(const DecodedPacket& p, bool& reads, bool& writes) const;
  void refresh();  // device -> present registers
  void command();  // goal and torque registers -> device

  BusEmulator& bus_;
  ArmServos& device_;
  std::array<JointServo, kArmDof> servos_;
  std::array<EmulatedServo*, kArmDof> emulated_{};
  ArmJointState state_;
  ArmServoCommand command_;
  std::uint64_t device_reads_ = 0, device_writes_ = 0, device_errors_ = 0;
};

}  // namespace cocarry::hw::dxl::emu
