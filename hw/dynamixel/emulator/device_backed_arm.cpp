#include "hw/dynamixel/emulator/device_backed_arm.hpp"

#include <utility>

namespace cocarry::hw::dxl::emu {
namespace {

template <std::size_t... I>
std::array<JointServo, kArmDof> make_servos(const DynamixelArmParams& p, std::index_sequence<I...>) {
  return {JointServo(p.joints[I])...};
}

}  // namespace

DeviceBackedArm::DeviceBackedArm(BusEmulator& bus, ArmServos& device, const DynamixelArmParams& params)
    : bus_(bus), device_(device), servos_(make_servos(params, std::make_index_sequence<kArmDof>{})) {
  for (std::size_t i = 0; i < kArmDof; ++i) {
    emulated_[i] = &bus.add(servos_[i].model(), servos_[i].id());
    emulated_[i]->set_external(true);
  }
  refresh();
  for (std::size_t i = 0; i < kArmDof; ++i)
    emulated_[i]->set_reg(Reg::goal_position, emulated_[i]->reg(Reg::present_position));
  bus.add_observer(this);
}

bool DeviceBackedArm::mine(std::uint8_t id) const {
  for (const JointServo& s : servos_)
    if (s.id() == id) return true;
  return false;
}

bool DeviceBackedArm::touches(const DecodedPacket& p, bool& reads, bool& writes) const {
  const bool v1 = bus_.protocol() == Protocol::v1;
  const std::span<const std::uint8_t> params = p.param_view();
  reads = writes = false;
  bool named = false;
  switch (p.code) {
    case inst::kRead:
      reads = named = mine(p.id);
      break;
    case inst::kWrite:
      writes = named = mine(p.id) || p.id == kBroadcastId;
      break;
    case inst::kSyncWrite: {  // (id, data) records after the address and size
      const std::size_t head = v1 ? 2 : 4;
      if (params.size() < head) return false;
      const std::size_t size = v1 ? params[1] : get_u16(params.data() + 2);
      for (std::size_t at = head; at + 1 + size <= params.size(); at += 1 + size)
        named = named || mine(params[at]);
      writes = named;
      break;
    }
    case inst::kSyncRead:  // 2.0: ids after the address and size
      for (std::size_t at = 4; at < params.size() && !v1; ++at) named = named || mine(params[at]);
      reads = named;
      break;
    case inst::kBulkRead:  // 1.0: 0x00, then (size, id, address)
      for (std::size_t at = 1; at + 3 <= params.size() && v1; at += 3) named = named || mine(params[at + 1]);
      reads = named;
      break;
    default:
      break;
  }
  return named;
}

void DeviceBackedArm::before(const DecodedPacket& instruction) {
  bool reads = false, writes = false;
  if (touches(instruction, reads, writes) && reads) refresh();
}

void DeviceBackedArm::after(const DecodedPacket& instruction) {
  bool reads = false, writes = false;
  if (touches(instruction, reads, writes) && writes) command();
}

void DeviceBackedArm::refresh() {
  ++device_reads_;
  if (device_.read(state_) != DeviceStatus::ok) {
    ++device_errors_;
    return;
  }
  for (std::size_t i = 0; i < kArmDof; ++i) {
    const JointServo& s = servos_[i];
    const ModelSpec& m = s.model();
    EmulatedServo& e = *emulated_[i];
    e.set_reg(Reg::present_position,
              encode_signed(s.position_ticks(state_.position_rad[i]), SignEncoding::twos_complement,
                            m.at(Reg::present_position).size));
    e.set_reg(Reg::present_speed, encode_signed(s.speed_units(state_.velocity_rad_s[i]), m.speed_encoding,
                                                m.at(Reg::present_speed).size));
    e.set_reg(Reg::present_load, encode_signed(s.load_units(state_.effort_nm[i]), m.load_encoding,
                                               m.at(Reg::present_load).size));
  }
}

void DeviceBackedArm::command() {
  for (std::size_t i = 0; i < kArmDof; ++i) {
    const JointServo& s = servos_[i];
    const EmulatedServo& e = *emulated_[i];
    const int size = s.model().at(Reg::goal_position).size;
    command_.goal_rad[i] =
        s.joint_position(decode_signed(e.reg(Reg::goal_position), SignEncoding::twos_complement, size));
    command_.torque_limit_nm[i] =
        e.reg(Reg::torque_enable) ? s.torque_limit_effort(e.reg(Reg::torque_limit)) : 0.0;
  }
  ++device_writes_;
  if (device_.write(command_) != DeviceStatus::ok) ++device_errors_;
}

}  // namespace cocarry::hw::dxl::emu
