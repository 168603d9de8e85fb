#include "hw/dynamixel/emulator/bus_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cocarry::hw::dxl::emu {

EmulatedServo::EmulatedServo(const ModelSpec& model, std::uint8_t id, ServoModelParams params)
    : model_(model), id_(id), params_(params), table_(model.table_size, 0) {
  for (const RegisterSpec& r : model.registers) put(r, static_cast<std::uint32_t>(r.init));
  set_reg(Reg::id, id);
  set_reg(Reg::goal_position, static_cast<std::uint32_t>(model.position_center_ticks));
  refresh_present();
}

std::uint32_t EmulatedServo::get(const RegisterSpec& r) const {
  return get_le(table_.data() + r.address, r.size);
}
void EmulatedServo::put(const RegisterSpec& r, std::uint32_t value) {
  put_le(table_.data() + r.address, value, r.size);
}

std::uint32_t EmulatedServo::reg(Reg reg) const { return get(model_.at(reg)); }
void EmulatedServo::set_reg(Reg reg, std::uint32_t value) { put(model_.at(reg), value); }

std::uint32_t EmulatedServo::return_delay_us() const { return 2 * reg(Reg::return_delay_time); }

std::uint8_t EmulatedServo::status_error() const {
  if (faults_.error_bits == 0) return 0;
  return model_.protocol == Protocol::v1 ? faults_.error_bits : err2::kAlert;
}

void EmulatedServo::advance(double dt_s) {
  if (external_) return;
  const ModelSpec& m = model_;
  const bool v2 = m.protocol == Protocol::v2;
  // Alarm shutdown: 1.0 sets the torque limit to 0, 2.0 turns the torque off.
  if (faults_.error_bits & reg(Reg::alarm_shutdown)) {
    if (v2)
      set_reg(Reg::torque_enable, 0);
    else
      set_reg(Reg::torque_limit, 0);
  }
  double limit_units = 0;
  if (reg(Reg::torque_enable)) {
    if (!v2)
      limit_units = reg(Reg::torque_limit);
    else if (reg(Reg::operating_mode) == 5)  // current-based position: Goal Current limits
      limit_units = std::min(reg(Reg::torque_limit), reg(Reg::max_torque));
    else
      limit_units = reg(Reg::max_torque);
  }
  const double limit_nm = std::min(limit_units * m.torque_fraction_per_unit, 1.0) * m.stall_torque_nm;
  const std::int32_t goal_ticks =
      decode_signed(reg(Reg::goal_position), SignEncoding::twos_complement, m.at(Reg::goal_position).size);
  const double goal_rad = (goal_ticks - m.position_center_ticks) * m.rad_per_tick;
  const std::uint32_t speed_reg = reg(Reg::moving_speed) & (v2 ? 0xFFFFFFFFu : 0x3FFu);
  const double speed_cap = speed_reg > 0 ? std::min(m.no_load_speed_rad_s, speed_reg * m.rad_s_per_speed_unit)
                                         : m.no_load_speed_rad_s;
  const double lo = (m.position_min_ticks - m.position_center_ticks) * m.rad_per_tick;
  const double hi = (m.position_max_ticks - m.position_center_ticks) * m.rad_per_tick;
  for (double t = 0; t < dt_s; t += params_.step_s) {
    const double h = std::min(params_.step_s, dt_s - t);
    const double error = goal_rad - angle_rad_;
    motor_torque_nm_ = std::clamp(params_.stiffness_per_rad * error * m.stall_torque_nm, -limit_nm, limit_nm);
    double v = m.no_load_speed_rad_s * (motor_torque_nm_ + external_torque_nm_) / m.stall_torque_nm;
    v = std::clamp(v, -m.no_load_speed_rad_s, m.no_load_speed_rad_s);
    if (v * motor_torque_nm_ > 0) v = std::clamp(v, -speed_cap, speed_cap);  // driven, not back-driven
    angle_rad_ += v * h;
    velocity_rad_s_ = v;
    if (!m.multi_turn && (angle_rad_ < lo || angle_rad_ > hi)) {  // the horn's end stop
      angle_rad_ = std::clamp(angle_rad_, lo, hi);
      velocity_rad_s_ = 0;
    }
  }
}

void EmulatedServo::refresh_present() {
  const ModelSpec& m = model_;
  if (const RegisterSpec* hw = m.find(Reg::hardware_error_status)) put(*hw, faults_.error_bits);
  if (external_) return;
  const RegisterSpec& pos = m.at(Reg::present_position);
  const auto ticks =
      static_cast<std::int32_t>(std::lround(m.position_center_ticks + angle_rad_ / m.rad_per_tick));
  put(pos, encode_signed(m.multi_turn ? ticks : std::clamp(ticks, m.position_min_ticks, m.position_max_ticks),
                         SignEncoding::twos_complement, pos.size));
  const RegisterSpec& speed = m.at(Reg::present_speed);
  put(speed, encode_signed(static_cast<std::int32_t>(std::lround(velocity_rad_s_ / m.rad_s_per_speed_unit)),
                           m.speed_encoding, speed.size));
  const RegisterSpec& load = m.at(Reg::present_load);
  const double fraction = motor_torque_nm_ / m.stall_torque_nm;
  put(load, encode_signed(static_cast<std::int32_t>(std::lround(fraction / m.torque_fraction_per_unit)),
                          m.load_encoding, load.size));
  put(m.at(Reg::moving), std::abs(velocity_rad_s_) > 0.01 ? 1 : 0);
}

std::uint8_t EmulatedServo::read(std::uint16_t address, std::span<std::uint8_t> out) {
  if (out.empty() || address + out.size() > table_.size())
    return model_.protocol == Protocol::v1 ? err1::kRange : err2::kAccess;
  refresh_present();
  std::copy_n(table_.begin() + address, out.size(), out.begin());
  return 0;
}

std::uint8_t EmulatedServo::write(std::uint16_t address, std::span<const std::uint8_t> data) {
  const bool v1 = model_.protocol == Protocol::v1;
  const std::uint8_t refused = v1 ? err1::kRange : err2::kAccess;
  if (data.empty() || address + data.size() > table_.size()) return refused;
  const bool torque_on = reg(Reg::torque_enable) != 0;
  for (const RegisterSpec& r : model_.registers) {
    const bool touched = r.address < address + data.size() && address < r.address + r.size;
    if (!touched) continue;
    if (r.access == Access::read) return refused;
    if (!v1 && r.eeprom && torque_on) return err2::kAccess;  // 2.0: EEPROM is locked while torque is on
  }
  std::vector<std::uint8_t> next(table_);
  std::copy(data.begin(), data.end(), next.begin() + address);
  if (v1) {  // a goal outside the angle limits is refused with the angle limit bit
    const RegisterSpec& goal = model_.at(Reg::goal_position);
    const std::uint32_t g = get_le(next.data() + goal.address, goal.size);
    const std::uint32_t cw = get_le(next.data() + model_.at(Reg::cw_angle_limit).address, 2);
    const std::uint32_t ccw = get_le(next.data() + model_.at(Reg::ccw_angle_limit).address, 2);
    const bool goal_touched = goal.address < address + data.size() && address < goal.address + goal.size;
    if (goal_touched && (g < cw || g > ccw)) return err1::kAngleLimit;
  }
  table_ = std::move(next);
  return 0;
}

// ---- the bus ----

BusEmulator::BusEmulator(Protocol protocol, ServoModelParams model_params)
    : protocol_(protocol),
      model_params_(model_params),
      decoder_(protocol, PacketDecoder::Expect::instructions) {}

EmulatedServo& BusEmulator::add(const ModelSpec& model, std::uint8_t id) {
  if (model.protocol != protocol_)
    throw std::invalid_argument(std::string(model.name) + " does not speak this bus's protocol");
  if (id > kMaxId) throw std::invalid_argument("servo id " + std::to_string(id) + " out of range");
  if (servos_.count(id)) throw std::invalid_argument("servo id " + std::to_string(id) + " is taken");
  auto& slot = servos_[id];
  slot = std::make_unique<EmulatedServo>(model, id, model_params_);
  return *slot;
}

EmulatedServo* BusEmulator::servo(std::uint8_t id) {
  const auto it = servos_.find(id);
  return it == servos_.end() ? nullptr : it->second.get();
}

void BusEmulator::advance(double dt_s) {
  for (auto& [id, s] : servos_) s->advance(dt_s);
}

void BusEmulator::receive(std::span<const std::uint8_t> bytes, std::vector<Reply>& replies) {
  decoder_.push(bytes);
  while (decoder_.next(packet_)) {
    ++stats_.instructions;
    for (InstructionObserver* o : observers_) o->before(packet_);
    handle(packet_, replies);
    for (InstructionObserver* o : observers_) o->after(packet_);
  }
  stats_.bad_packets = decoder_.stats().bad_checksum + decoder_.stats().bad_length;
}

bool BusEmulator::answers(const EmulatedServo& servo, std::uint8_t instruction, bool broadcast) const {
  if (servo.faults().silent) return false;
  const bool read_like =
      instruction == inst::kRead || instruction == inst::kSyncRead || instruction == inst::kBulkRead;
  // Only the broadcast reads (and 2.0's broadcast PING) are answered from 0xFE.
  if (broadcast && !(instruction == inst::kSyncRead || instruction == inst::kBulkRead ||
                     (instruction == inst::kPing && protocol_ == Protocol::v2)))
    return false;
  const std::uint32_t level =
      servo.model().find(Reg::status_return_level) ? servo.reg(Reg::status_return_level) : 2;
  if (instruction == inst::kPing) return true;
  if (level == 0) return false;
  return level >= 2 || read_like;
}

void BusEmulator::answer(EmulatedServo& servo, std::uint8_t error, std::span<const std::uint8_t> params,
                         std::vector<Reply>& replies) {
  ServoFaults& f = servo.faults();
  if (f.drop_replies > 0) {
    --f.drop_replies;
    ++stats_.dropped;
    return;
  }
  Packet p;
  if (!encode_status(protocol_, servo.id(), static_cast<std::uint8_t>(error | servo.status_error()), params,
                     p))
    return;
  Reply r{{p.bytes.begin(), p.bytes.begin() + static_cast<long>(p.size)},
          servo.return_delay_us() * 1e-6,
          servo.id()};
  if (f.corrupt_replies > 0) {
    --f.corrupt_replies;
    ++stats_.corrupted;
    r.bytes[r.bytes.size() - 2] ^= 0x24;  // a parameter or CRC byte: the checksum no longer matches
  }
  ++stats_.replies;
  replies.push_back(std::move(r));
}

void BusEmulator::answer_ping(EmulatedServo& servo, std::vector<Reply>& replies) {
  if (protocol_ == Protocol::v1) return answer(servo, 0, {}, replies);
  const std::uint16_t model = servo.model().model_number;  // 2.0: model number and firmware
  const std::uint8_t info[3] = {static_cast<std::uint8_t>(model & 0xFF),
                                static_cast<std::uint8_t>(model >> 8),
                                static_cast<std::uint8_t>(servo.reg(Reg::firmware_version))};
  answer(servo, 0, info, replies);
}

void BusEmulator::sync_write(std::span<const std::uint8_t> p) {
  const bool v1 = protocol_ == Protocol::v1;
  const std::size_t head = v1 ? 2 : 4;
  if (p.size() < head) return;
  const std::uint16_t address = v1 ? p[0] : static_cast<std::uint16_t>(get_u16(p.data()));
  const std::size_t size = v1 ? p[1] : get_u16(p.data() + 2);
  if (size == 0) return;
  for (std::size_t at = head; at + 1 + size <= p.size(); at += 1 + size)
    if (EmulatedServo* s = servo(p[at])) (void)s->write(address, p.subspan(at + 1, size));
}

void BusEmulator::read_each(std::span<const std::uint8_t> p, bool bulk, std::vector<Reply>& replies) {
  std::vector<std::uint8_t> data;
  auto one = [&](std::uint8_t id, std::uint16_t address, std::size_t size, std::uint8_t instruction) {
    EmulatedServo* s = servo(id);
    if (!s || !answers(*s, instruction, true)) return;
    if (bulk && !s->model().has_bulk_read) return;  // an RX or EX does not know BULK_READ
    data.assign(size, 0);
    const std::uint8_t err = s->read(address, data);
    answer(*s, err, err ? std::span<const std::uint8_t>() : std::span<const std::uint8_t>(data), replies);
  };
  if (bulk) {  // 1.0: 0x00, then (length, id, address) per servo
    for (std::size_t at = 1; at + 3 <= p.size(); at += 3) one(p[at + 1], p[at + 2], p[at], inst::kBulkRead);
    return;
  }
  if (p.size() < 4) return;  // 2.0 SYNC_READ: address, length, ids
  const auto address = static_cast<std::uint16_t>(get_u16(p.data()));
  const std::size_t size = get_u16(p.data() + 2);
  for (std::size_t at = 4; at < p.size(); ++at) one(p[at], address, size, inst::kSyncRead);
}

void BusEmulator::handle(const DecodedPacket& packet, std::vector<Reply>& replies) {
  const bool v1 = protocol_ == Protocol::v1;
  const bool broadcast = packet.id == kBroadcastId;
  const std::span<const std::uint8_t> p = packet.param_view();
  const std::uint8_t instruction = packet.code;
  if (instruction == inst::kSyncWrite) return sync_write(p);
  if (instruction == inst::kBulkRead && v1) return read_each(p, true, replies);
  if (instruction == inst::kSyncRead && !v1) return read_each(p, false, replies);
  if (broadcast && instruction == inst::kWrite) {
    for (auto& [id, s] : servos_)
      if (p.size() > (v1 ? 1u : 2u)) (void)s->write(v1 ? p[0] : get_u16(p.data()), p.subspan(v1 ? 1 : 2));
    return;
  }
  if (broadcast && instruction == inst::kPing && !v1) {
    for (auto& [id, s] : servos_) {
      if (answers(*s, instruction, true)) answer_ping(*s, replies);
    }
    return;
  }
  EmulatedServo* s = servo(packet.id);
  if (!s || !answers(*s, instruction, broadcast)) return;
  switch (instruction) {
    case inst::kPing:
      return answer_ping(*s, replies);
    case inst::kRead: {
      if (p.size() != (v1 ? 2u : 4u))
        return answer(*s, v1 ? err1::kInstruction : err2::kDataLength, {}, replies);
      const std::uint16_t address = v1 ? p[0] : static_cast<std::uint16_t>(get_u16(p.data()));
      const std::size_t size = v1 ? p[1] : get_u16(p.data() + 2);
      std::vector<std::uint8_t> data(size);
      const std::uint8_t err = s->read(address, data);
      return answer(*s, err, err ? std::span<const std::uint8_t>() : std::span<const std::uint8_t>(data),
                    replies);
    }
    case inst::kWrite: {
      const std::size_t head = v1 ? 1 : 2;
      if (p.size() <= head) return answer(*s, v1 ? err1::kInstruction : err2::kDataLength, {}, replies);
      const std::uint16_t address = v1 ? p[0] : static_cast<std::uint16_t>(get_u16(p.data()));
      return answer(*s, s->write(address, p.subspan(head)), {}, replies);
    }
    default:  // REG_WRITE, ACTION, REBOOT ...: not emulated
      return answer(*s, v1 ? err1::kInstruction : err2::kInstruction, {}, replies);
  }
}

}  // namespace cocarry::hw::dxl::emu
