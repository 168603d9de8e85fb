#include "hw/dynamixel/bus.hpp"

#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

namespace cocarry::hw::dxl {

const char* to_string(TxResult result) {
  switch (result) {
    case TxResult::ok:
      return "ok";
    case TxResult::servo_error:
      return "servo error";
    case TxResult::timeout:
      return "no status packet";
    case TxResult::corrupt:
      return "corrupt status packet";
    case TxResult::io_error:
      return "I/O error";
    case TxResult::bad_request:
      return "bad request";
  }
  return "?";
}

DynamixelBus::DynamixelBus(ByteLink& link, const BusParams& params)
    : link_(link),
      params_(params),
      timeout_(std::chrono::nanoseconds(static_cast<std::int64_t>(params.timeout_s * 1e9))),
      decoder_(params.protocol, PacketDecoder::Expect::status) {
  if (!(params.timeout_s > 0 && params.timeout_s <= 1.0))
    throw std::invalid_argument("bus.timeout_s: must be in (0, 1], got " + std::to_string(params.timeout_s));
  if (params.retries < 0 || params.retries > 5)
    throw std::invalid_argument("bus.retries: must be 0..5, got " + std::to_string(params.retries));
  if (params.baud < 9600 || params.baud > 4'500'000)
    throw std::invalid_argument("bus.baud: must be 9600..4500000, got " + std::to_string(params.baud));
  if (params.status_return_level < 0 || params.status_return_level > 2)
    throw std::invalid_argument("bus.status_return_level: must be 0, 1 or 2");
}

void DynamixelBus::start_transaction() {
  // Bytes can only be left over from a transaction that did not end cleanly (a late or
  // garbled answer): flushing after a clean one would cost a system call for nothing.
  if (line_dirty_ || decoder_.buffered() > 0) link_.drop_input();
  line_dirty_ = false;
  decoder_.reset();
}

bool DynamixelBus::send(const Packet& packet) {
  ++stats_.instructions;
  stats_.bytes_written += packet.size;
  if (link_.write(packet.view())) return true;
  ++stats_.io_errors;
  return false;
}

std::size_t DynamixelBus::status_packet_bytes(std::size_t params) const {
  return params_.protocol == Protocol::v1 ? 6 + params : 11 + params;
}

void DynamixelBus::collect(std::span<Slot> slots) {
  std::size_t pending = 0, expected_bytes = 0;
  for (Slot& s : slots) {
    s.pending = true;
    s.status = {TxResult::timeout, 0};
    ++pending;
    expected_bytes += status_packet_bytes(s.out.size());
  }
  const DecoderStats before = decoder_.stats();
  const std::uint64_t stray_before = stats_.stray;
  const auto wire = std::chrono::nanoseconds(static_cast<std::int64_t>(10e9 * expected_bytes / params_.baud));
  const SteadyTime deadline = std::chrono::steady_clock::now() + timeout_ + wire;
  std::size_t arrived = 0;
  while (pending > 0) {
    while (pending > 0 && decoder_.next(received_)) {
      Slot* slot = nullptr;
      for (Slot& s : slots)
        if (s.pending && s.id == received_.id) slot = &s;
      if (!slot) {
        ++stats_.stray;
        continue;
      }
      slot->pending = false;
      --pending;
      if (received_.param_count != slot->out.size()) {
        slot->status = {TxResult::corrupt, 0};
        continue;
      }
      ++stats_.status_packets;
      if (!slot->out.empty()) std::memcpy(slot->out.data(), received_.params.data(), slot->out.size());
      slot->status = {TxResult::ok, received_.code};
      if (received_.code != 0) {
        ++stats_.servo_errors;
        slot->status.result = TxResult::servo_error;
      }
    }
    // Everything the answers take has arrived and no more packets are in it: the rest
    // were corrupt (a repeat is quicker than waiting out the timeout).
    if (pending == 0 || arrived >= expected_bytes) break;
    // Part of the answers is in: the rest cannot come before its wire time, so a long rest
    // is slept through rather than woken for every few bytes.
    if (arrived > 0) {
      const double rest_s = 10.0 * static_cast<double>(expected_bytes - arrived) / params_.baud;
      if (rest_s >= params_.sleep_for_rest_s)
        std::this_thread::sleep_until(
            std::min(deadline, std::chrono::steady_clock::now() +
                                   std::chrono::nanoseconds(static_cast<std::int64_t>(rest_s * 1e9))));
    }
    const long n = link_.read_some(read_buffer_, deadline);
    if (n < 0) {
      ++stats_.io_errors;
      for (Slot& s : slots)
        if (s.pending) s.status = {TxResult::io_error, 0}, s.pending = false;
      line_dirty_ = true;
      return;
    }
    if (n == 0) break;
    ++stats_.link_reads;
    arrived += static_cast<std::size_t>(n);
    stats_.bytes_read += static_cast<std::uint64_t>(n);
    decoder_.push({read_buffer_.data(), static_cast<std::size_t>(n)});
  }
  const DecoderStats& after = decoder_.stats();
  const bool garbled = after.bad_checksum != before.bad_checksum || after.bad_length != before.bad_length ||
                       after.skipped_bytes != before.skipped_bytes || decoder_.buffered() > 0;
  for (Slot& s : slots) {
    if (!s.pending) continue;
    s.status = {garbled ? TxResult::corrupt : TxResult::timeout, 0};
    s.pending = false;
  }
  for (Slot& s : slots) {
    if (s.status.result == TxResult::timeout) ++stats_.timeouts;
    if (s.status.result == TxResult::corrupt) ++stats_.corrupt;
    if (s.status.result != TxResult::ok && s.status.result != TxResult::servo_error) line_dirty_ = true;
  }
  if (garbled || stats_.stray != stray_before) line_dirty_ = true;
}

namespace {
// A failure a repetition may cure: nothing came, something garbled came, or the servo
// says it received a garbled instruction.
bool worth_repeating(Protocol protocol, const TxStatus& s) {
  return s.result == TxResult::timeout || s.result == TxResult::corrupt ||
         (s.result == TxResult::servo_error && classify_error(protocol, s.error) == ErrorClass::transmission);
}
}  // namespace

TxStatus DynamixelBus::transact(std::uint8_t id, std::uint8_t instruction,
                                std::span<const std::uint8_t> params, std::span<std::uint8_t> out,
                                bool answer, int retries) {
  if (!encode_instruction(params_.protocol, id, instruction, params, packet_))
    return {TxResult::bad_request, 0};
  TxStatus status;
  for (int attempt = 0; attempt <= retries; ++attempt) {
    if (attempt > 0) ++stats_.retries;
    start_transaction();
    if (!send(packet_)) return {TxResult::io_error, 0};
    if (!answer) return {TxResult::ok, 0};
    Slot slot{id, out, {}, true};
    collect({&slot, 1});
    status = slot.status;
    if (!worth_repeating(params_.protocol, status)) return status;
  }
  return status;
}

int DynamixelBus::retry_failed(std::span<Slot> slots, std::span<const std::uint16_t> addresses,
                               std::span<TxStatus> statuses) {
  int answered = 0;
  for (std::size_t i = 0; i < slots.size(); ++i) {
    statuses[i] = slots[i].status;
    if (params_.retries > 0 && worth_repeating(params_.protocol, statuses[i])) {
      ++stats_.retries;
      statuses[i] = read(slots[i].id, addresses[i], slots[i].out, params_.retries - 1);
    }
    if (statuses[i].result == TxResult::ok || statuses[i].result == TxResult::servo_error) ++answered;
  }
  return answered;
}

TxStatus DynamixelBus::ping(std::uint8_t id, std::uint16_t* model_number) {
  std::array<std::uint8_t, 3> info{};
  const std::span<std::uint8_t> out =
      params_.protocol == Protocol::v2 ? std::span<std::uint8_t>(info) : std::span<std::uint8_t>();
  const TxStatus s = transact(id, inst::kPing, {}, out, true, params_.retries);
  if (s.ok() && model_number && params_.protocol == Protocol::v2)
    *model_number = static_cast<std::uint16_t>(get_u16(info.data()));
  return s;
}

TxStatus DynamixelBus::read(std::uint8_t id, std::uint16_t address, std::span<std::uint8_t> out) {
  return read(id, address, out, params_.retries);
}

TxStatus DynamixelBus::read(std::uint8_t id, std::uint16_t address, std::span<std::uint8_t> out,
                            int retries) {
  std::array<std::uint8_t, 4> p{};
  std::size_t n = 0;
  if (params_.protocol == Protocol::v1) {
    if (address > 0xFF || out.size() > 0xFF - 2) return {TxResult::bad_request, 0};
    p[0] = static_cast<std::uint8_t>(address);
    p[1] = static_cast<std::uint8_t>(out.size());
    n = 2;
  } else {
    put_u16(p.data(), address);
    put_u16(p.data() + 2, static_cast<std::uint32_t>(out.size()));
    n = 4;
  }
  return transact(id, inst::kRead, {p.data(), n}, out, true, retries);
}

TxStatus DynamixelBus::write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data) {
  const std::size_t head = params_.protocol == Protocol::v1 ? 1 : 2;
  if (data.size() + head > params_buffer_.size() || (params_.protocol == Protocol::v1 && address > 0xFF))
    return {TxResult::bad_request, 0};
  if (head == 1)
    params_buffer_[0] = static_cast<std::uint8_t>(address);
  else
    put_u16(params_buffer_.data(), address);
  std::memcpy(params_buffer_.data() + head, data.data(), data.size());
  const bool answer = id != kBroadcastId && params_.status_return_level >= 2;
  return transact(id, inst::kWrite, {params_buffer_.data(), head + data.size()}, {}, answer, params_.retries);
}

TxStatus DynamixelBus::sync_write(std::uint16_t address, std::uint16_t size,
                                  std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data) {
  const std::size_t head = params_.protocol == Protocol::v1 ? 2 : 4;
  const std::size_t need = head + ids.size() * (1 + size);
  if (data.size() != ids.size() * size || need > params_buffer_.size() ||
      (params_.protocol == Protocol::v1 && (address > 0xFF || size > 0xFF)))
    return {TxResult::bad_request, 0};
  std::uint8_t* p = params_buffer_.data();
  if (head == 2) {
    p[0] = static_cast<std::uint8_t>(address);
    p[1] = static_cast<std::uint8_t>(size);
  } else {
    put_u16(p, address);
    put_u16(p + 2, size);
  }
  std::size_t at = head;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    p[at++] = ids[i];
    std::memcpy(p + at, data.data() + i * size, size);
    at += size;
  }
  return transact(kBroadcastId, inst::kSyncWrite, {p, at}, {}, false, 0);
}

namespace {
int fail_all(std::span<TxStatus> statuses, TxResult result) {
  for (TxStatus& s : statuses) s = {result, 0};
  return 0;
}
}  // namespace

int DynamixelBus::read_many(std::uint8_t instruction, std::span<const std::uint8_t> params,
                            std::span<TxStatus> statuses) {
  if (!encode_instruction(params_.protocol, kBroadcastId, instruction, params, packet_))
    return fail_all(statuses, TxResult::bad_request);
  start_transaction();
  if (!send(packet_)) return fail_all(statuses, TxResult::io_error);
  const std::span<Slot> slots(slots_.data(), statuses.size());
  collect(slots);
  return retry_failed(slots, {slot_addresses_.data(), statuses.size()}, statuses);
}

int DynamixelBus::sync_read(std::uint16_t address, std::uint16_t size, std::span<const std::uint8_t> ids,
                            std::span<std::uint8_t> out, std::span<TxStatus> statuses) {
  if (params_.protocol != Protocol::v2 || ids.empty() || ids.size() > kMaxReadSlots ||
      out.size() != ids.size() * size || statuses.size() != ids.size())
    return fail_all(statuses, TxResult::bad_request);
  std::uint8_t* p = params_buffer_.data();
  put_u16(p, address);
  put_u16(p + 2, size);
  std::memcpy(p + 4, ids.data(), ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    slots_[i] = {ids[i], out.subspan(i * size, size), {}, true};
    slot_addresses_[i] = address;
  }
  return read_many(inst::kSyncRead, {p, 4 + ids.size()}, statuses);
}

int DynamixelBus::bulk_read(std::span<const BulkReadItem> items, std::span<std::uint8_t> out,
                            std::span<TxStatus> statuses) {
  std::size_t total = 0;
  for (const BulkReadItem& item : items) total += item.size;
  if (params_.protocol != Protocol::v1 || items.empty() || items.size() > kMaxReadSlots ||
      out.size() != total || statuses.size() != items.size())
    return fail_all(statuses, TxResult::bad_request);
  std::uint8_t* p = params_buffer_.data();
  p[0] = 0x00;
  std::size_t at = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    p[1 + 3 * i] = items[i].size;
    p[2 + 3 * i] = items[i].id;
    p[3 + 3 * i] = items[i].address;
    slots_[i] = {items[i].id, out.subspan(at, items[i].size), {}, true};
    slot_addresses_[i] = items[i].address;
    at += items[i].size;
  }
  return read_many(inst::kBulkRead, {p, 1 + 3 * items.size()}, statuses);
}

}  // namespace cocarry::hw::dxl
