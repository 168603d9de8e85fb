#include "hw/dynamixel/arm_servos.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace cocarry::hw::dxl {
namespace {

template <std::size_t... I>
std::array<JointServo, kArmDof> make_servos(const DynamixelArmParams& p, std::index_sequence<I...>) {
  return {JointServo(p.joints[I])...};
}

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The smallest address range holding all of regs in the model.
template <std::size_t N>
auto span_of(const ModelSpec& m, const std::array<Reg, N>& regs) {
  std::uint16_t lo = 0xFFFF, hi = 0;
  for (Reg r : regs) {
    const RegisterSpec& s = m.at(r);
    lo = std::min(lo, s.address);
    hi = std::max<std::uint16_t>(hi, static_cast<std::uint16_t>(s.address + s.size));
  }
  return std::pair{lo, static_cast<std::uint16_t>(hi - lo)};
}

constexpr std::array<Reg, 2> kWriteRegs = {Reg::goal_position, Reg::torque_limit};
constexpr std::array<Reg, 3> kReadRegs = {Reg::present_position, Reg::present_speed, Reg::present_load};

}  // namespace

DynamixelArm::DynamixelArm(DynamixelBus& bus, DynamixelArmParams params, std::function<double()> clock)
    : bus_(bus),
      params_(std::move(params)),
      clock_(clock ? std::move(clock) : std::function<double()>(steady_seconds)),
      servos_(make_servos(params_, std::make_index_sequence<kArmDof>{})),
      layout_(servos_[0].model()) {
  bool bulk = true;
  for (std::size_t i = 0; i < kArmDof; ++i) {
    const JointServo& s = servos_[i];
    const std::string where = params_.name + ": servo of joint '" + s.joint() + "'";
    if (s.model().protocol != bus.protocol())
      throw std::invalid_argument(where + ": a " + std::string(s.model().name) +
                                  " does not speak the bus's protocol");
    for (Reg r : {Reg::goal_position, Reg::moving_speed, Reg::torque_limit, Reg::present_position,
                  Reg::present_speed, Reg::present_load, Reg::torque_enable}) {
      const RegisterSpec& a = s.model().at(r);
      const RegisterSpec& b = layout_.at(r);
      if (a.address != b.address || a.size != b.size)
        throw std::invalid_argument(where + ": register " + to_string(r) + " is not where the " +
                                    std::string(layout_.name) + "'s is; one sync write cannot serve both");
    }
    for (std::size_t j = 0; j < i; ++j)
      if (servos_[j].id() == s.id())
        throw std::invalid_argument(where + ": id " + std::to_string(s.id()) + " is also joint '" +
                                    servos_[j].joint() + "'s");
    ids_[i] = s.id();
    bulk = bulk && s.model().has_bulk_read;
  }
  read_method_ = bus.protocol() == Protocol::v2 ? ReadMethod::sync_read
                 : bulk                         ? ReadMethod::bulk_read
                                                : ReadMethod::one_by_one;
  // One span over both registers, or one each: a second sync write costs its header and
  // an id per servo; the gap between them costs its bytes per servo.
  const RegisterSpec& goal = layout_.at(Reg::goal_position);
  const RegisterSpec& limit = layout_.at(Reg::torque_limit);
  const RegisterSpec& lo = goal.address < limit.address ? goal : limit;
  const RegisterSpec& hi = goal.address < limit.address ? limit : goal;
  const std::size_t gap = hi.address - (lo.address + lo.size);
  const std::size_t header = bus.protocol() == Protocol::v1 ? 8 : 14;
  if (gap * kArmDof > header + kArmDof) {
    write_spans_ = {Span{lo.address, lo.size}, Span{hi.address, hi.size}};
    write_span_count_ = 2;
  } else {
    write_spans_[0] = {lo.address, static_cast<std::uint16_t>(hi.address + hi.size - lo.address)};
    write_span_count_ = 1;
  }
  const auto [ra, rs] = span_of(layout_, kReadRegs);
  read_span_ = {ra, rs};
  for (std::size_t k = 0; k < write_span_count_; ++k)
    if (write_spans_[k].size > kMaxSpan)
      throw std::invalid_argument(params_.name + ": register span too long");
  if (rs > kMaxSpan) throw std::invalid_argument(params_.name + ": register span too long");
  for (std::size_t i = 0; i < kArmDof; ++i)
    bulk_items_[i] = {ids_[i], static_cast<std::uint8_t>(ra), static_cast<std::uint8_t>(rs)};
  if (!(params_.moving_speed_rad_s >= 0) || params_.return_delay_us < 0 || params_.return_delay_us > 508)
    throw std::invalid_argument(params_.name + ": moving_speed_rad_s must be >= 0, return_delay_us 0..508");
}

void DynamixelArm::fail(std::size_t joint, const char* what, const char* detail) {
  std::snprintf(error_.data(), error_.size(), "%s: servo of joint '%s' (id %u): %s%s%s", params_.name.c_str(),
                servos_[joint].joint().c_str(), unsigned{ids_[joint]}, what, *detail ? ": " : "", detail);
}

void DynamixelArm::field(std::span<std::uint8_t> bytes, const Span& span, Reg reg,
                         std::uint32_t value) const {
  const RegisterSpec& r = layout_.at(reg);
  if (r.address < span.address || r.address + r.size > span.address + span.size) return;
  put_le(bytes.data() + (r.address - span.address), value, r.size);
}

std::uint32_t DynamixelArm::field(std::span<const std::uint8_t> bytes, const Span& span, Reg reg) const {
  const RegisterSpec& r = layout_.at(reg);
  return get_le(bytes.data() + (r.address - span.address), r.size);
}

bool DynamixelArm::start_servo(std::size_t i) {
  const JointServo& s = servos_[i];
  const ModelSpec& m = s.model();
  const std::uint8_t id = ids_[i];
  std::uint16_t model_number = 0;
  TxStatus st = bus_.ping(id, &model_number);
  if (!st.ok()) return fail(i, "does not answer a PING", to_string(st.result)), false;
  std::array<std::uint8_t, 4> buf{};
  if (bus_.protocol() == Protocol::v1) {
    st = bus_.read(id, m.at(Reg::model_number).address, std::span(buf).first(2));
    if (!st.ok()) return fail(i, "model number unreadable", to_string(st.result)), false;
    model_number = static_cast<std::uint16_t>(get_u16(buf.data()));
  }
  if (model_number != m.model_number) {
    const ModelSpec* found = find_model(model_number);
    char detail[96];
    std::snprintf(detail, sizeof detail, "configured %s (%u), found %s (%u)", std::string(m.name).c_str(),
                  unsigned{m.model_number}, found ? std::string(found->name).c_str() : "an unknown model",
                  unsigned{model_number});
    return fail(i, "wrong model", detail), false;
  }
  // Writes one register when it differs from `value`.
  auto ensure = [&](Reg reg, std::uint32_t value) {
    const RegisterSpec& r = m.at(reg);
    std::array<std::uint8_t, 4> cur{};
    TxStatus t = bus_.read(id, r.address, std::span(cur).first(r.size));
    if (t.ok() && get_le(cur.data(), r.size) == value) return true;
    put_le(cur.data(), value, r.size);
    t = bus_.write(id, r.address, std::span(cur).first(r.size));
    if (!t.ok()) fail(i, "refused a setting", to_string(reg));
    return t.ok();
  };
  if (!ensure(Reg::torque_enable, 0)) return false;
  if (params_.configure) {
    if (!ensure(Reg::return_delay_time, static_cast<std::uint32_t>(params_.return_delay_us / 2)))
      return false;
    if (m.protocol == Protocol::v2 && !ensure(Reg::operating_mode, 5))
      return false;  // current-based position
  }
  // The angle limits: a 1.0 servo refuses a goal beyond them (and a sync write has no
  // answer to say so), so goals are clamped to them.
  const RegisterSpec& cw = m.at(Reg::cw_angle_limit);
  const RegisterSpec& ccw = m.at(Reg::ccw_angle_limit);
  if (!bus_.read(id, cw.address, std::span(buf).first(cw.size)).ok())
    return fail(i, "angle limit unreadable"), false;
  min_ticks_[i] = decode_signed(get_le(buf.data(), cw.size), SignEncoding::twos_complement, cw.size);
  if (!bus_.read(id, ccw.address, std::span(buf).first(ccw.size)).ok())
    return fail(i, "angle limit unreadable"), false;
  max_ticks_[i] = decode_signed(get_le(buf.data(), ccw.size), SignEncoding::twos_complement, ccw.size);
  if (max_ticks_[i] <= min_ticks_[i]) return fail(i, "angle limits leave no range (wheel mode?)"), false;
  if (!ensure(Reg::moving_speed,
              static_cast<std::uint32_t>(std::abs(s.speed_units(params_.moving_speed_rad_s)))))
    return false;
  // The registers between those the cycle writes keep the servo's values.
  for (std::size_t k = 0; k < write_span_count_; ++k) {
    const Span& span = write_spans_[k];
    const std::span<std::uint8_t> mine(write_bytes_[k].data() + i * span.size, span.size);
    if (!bus_.read(id, span.address, mine).ok()) return fail(i, "goal registers unreadable"), false;
  }
  if (!bus_.write(id, m.at(Reg::torque_enable).address, std::array<std::uint8_t, 1>{1}).ok())
    return fail(i, "torque on refused"), false;
  return true;
}

bool DynamixelArm::start() {
  started_ = false;
  error_[0] = '\0';
  for (std::size_t i = 0; i < kArmDof; ++i)
    if (!start_servo(i)) return false;
  started_ = true;
  return true;
}

bool DynamixelArm::stop() {
  bool ok = true;
  for (std::size_t i = 0; i < kArmDof; ++i) {
    const TxStatus st =
        bus_.write(ids_[i], layout_.at(Reg::torque_enable).address, std::array<std::uint8_t, 1>{0});
    if (!st.ok()) {
      fail(i, "torque off unconfirmed", to_string(st.result));
      ok = false;
    }
  }
  started_ = false;
  return ok;
}

void DynamixelArm::describe_alert(std::size_t joint, char* out, std::size_t size) {
  std::snprintf(out, size, "hardware alert");
  const RegisterSpec* hw = servos_[joint].model().find(Reg::hardware_error_status);
  std::array<std::uint8_t, 1> status{};
  if (!hw) return;
  const TxStatus st = bus_.read(ids_[joint], hw->address, status);  // carries the alert bit too
  if ((st.result != TxResult::ok && st.result != TxResult::servo_error) || status[0] == 0) return;
  std::snprintf(out, size, "%s", describe_hardware_error(status[0]).c_str());  // error path only
}

DeviceStatus DynamixelArm::read(ArmJointState& state) {
  ++counters_.reads;
  if (!started_) {
    std::snprintf(error_.data(), error_.size(), "%s: read before start()", params_.name.c_str());
    ++counters_.read_errors;
    return DeviceStatus::error;
  }
  const std::size_t n = read_span_.size;
  const std::span<std::uint8_t> bytes(read_bytes_.data(), kArmDof * n);
  switch (read_method_) {
    case ReadMethod::sync_read:
      (void)bus_.sync_read(read_span_.address, read_span_.size, ids_, bytes, statuses_);
      break;
    case ReadMethod::bulk_read:
      (void)bus_.bulk_read(bulk_items_, bytes, statuses_);
      break;
    case ReadMethod::one_by_one:
      for (std::size_t i = 0; i < kArmDof; ++i)
        statuses_[i] = bus_.read(ids_[i], read_span_.address, bytes.subspan(i * n, n));
      break;
  }
  state.stamp_s = clock_();
  DeviceStatus result = DeviceStatus::ok;
  for (std::size_t i = 0; i < kArmDof; ++i) {
    const TxStatus& st = statuses_[i];
    const JointServo& s = servos_[i];
    const bool data = st.result == TxResult::ok || st.result == TxResult::servo_error;
    if (data) {
      const std::span<const std::uint8_t> mine = bytes.subspan(i * n, n);
      const ModelSpec& m = s.model();
      const int psize = m.at(Reg::present_position).size, vsize = m.at(Reg::present_speed).size;
      const int lsize = m.at(Reg::present_load).size;
      state.position_rad[i] = s.joint_position(decode_signed(field(mine, read_span_, Reg::present_position),
                                                             SignEncoding::twos_complement, psize));
      state.velocity_rad_s[i] = s.joint_velocity(
          decode_signed(field(mine, read_span_, Reg::present_speed), m.speed_encoding, vsize));
      state.effort_nm[i] =
          s.joint_effort(decode_signed(field(mine, read_span_, Reg::present_load), m.load_encoding, lsize));
    }
    if (st.result == TxResult::ok) continue;
    if (st.result == TxResult::servo_error) {
      if (classify_error(bus_.protocol(), st.error) != ErrorClass::hardware) {
        ++counters_.command_errors[i];
        continue;
      }
      ++counters_.hardware_errors[i];
      if (result == DeviceStatus::error) continue;  // the first fault names the error
      char detail[96];
      if (bus_.protocol() == Protocol::v2)
        describe_alert(i, detail, sizeof detail);
      else
        std::snprintf(detail, sizeof detail, "%s",
                      describe_error(Protocol::v1, st.error).c_str());  // error path
      fail(i, "hardware error", detail);
      result = DeviceStatus::error;
      continue;
    }
    if (st.result == TxResult::timeout) ++counters_.timeouts[i];
    if (st.result == TxResult::corrupt) ++counters_.corrupt[i];
    if (result != DeviceStatus::error) fail(i, to_string(st.result), "after a retry");
    result = DeviceStatus::error;
  }
  if (result == DeviceStatus::error) ++counters_.read_errors;
  return result;
}

DeviceStatus DynamixelArm::write(const ArmServoCommand& command) {
  ++counters_.writes;
  if (!started_) {
    std::snprintf(error_.data(), error_.size(), "%s: write before start()", params_.name.c_str());
    ++counters_.write_errors;
    return DeviceStatus::error;
  }
  for (std::size_t i = 0; i < kArmDof; ++i)
    if (!std::isfinite(command.goal_rad[i]) || !std::isfinite(command.torque_limit_nm[i])) {
      fail(i, "command is not finite", "nothing written");
      ++counters_.write_errors;
      return DeviceStatus::error;
    }
  for (std::size_t k = 0; k < write_span_count_; ++k) {
    const Span& span = write_spans_[k];
    for (std::size_t i = 0; i < kArmDof; ++i) {
      const JointServo& s = servos_[i];
      const std::span<std::uint8_t> mine(write_bytes_[k].data() + i * span.size, span.size);
      const std::int32_t ticks =
          std::clamp(s.position_ticks(command.goal_rad[i]), min_ticks_[i], max_ticks_[i]);
      const int gsize = s.model().at(Reg::goal_position).size;
      field(mine, span, Reg::goal_position, encode_signed(ticks, SignEncoding::twos_complement, gsize));
      field(mine, span, Reg::torque_limit, s.torque_limit_units(command.torque_limit_nm[i]));
    }
    const TxStatus st = bus_.sync_write(span.address, span.size, ids_,
                                        {write_bytes_[k].data(), std::size_t{kArmDof} * span.size});
    if (!st.ok()) {
      std::snprintf(error_.data(), error_.size(), "%s: sync write failed: %s", params_.name.c_str(),
                    to_string(st.result));
      ++counters_.write_errors;
      return DeviceStatus::error;
    }
  }
  return DeviceStatus::ok;
}

}  // namespace cocarry::hw::dxl
