#include "hw/dynamixel/protocol.hpp"

#include <algorithm>
#include <cstring>

namespace cocarry::hw::dxl {
namespace {

constexpr std::array<std::uint16_t, 256> make_crc_table() {
  std::array<std::uint16_t, 256> table{};
  for (int i = 0; i < 256; ++i) {
    std::uint16_t crc = static_cast<std::uint16_t>(i << 8);
    for (int bit = 0; bit < 8; ++bit)
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x8005 : crc << 1);
    table[i] = crc;
  }
  return table;
}
constexpr std::array<std::uint16_t, 256> kCrcTable = make_crc_table();

constexpr std::size_t kHeader2 = 7;  // FF FF FD 00 ID LEN_L LEN_H
constexpr std::size_t kHeader1 = 4;  // FF FF ID LEN

bool valid_id(Protocol protocol, std::uint8_t id) {
  return id == kBroadcastId || id <= (protocol == Protocol::v1 ? 0xFD : kMaxId);
}

void append(std::string& out, const char* what) {
  if (!out.empty()) out += ", ";
  out += what;
}

// A 2.0 packet: header, stuffed body (the instruction byte and the parameters), CRC.
bool encode_v2(std::uint8_t id, std::span<const std::uint8_t> body, Packet& out) {
  const std::size_t room = out.bytes.size() - kHeader2 - 2;
  const std::size_t stuffed = stuff(body, {out.bytes.data() + kHeader2, room});
  if (stuffed == 0) return false;
  const std::size_t length = stuffed + 2;
  std::uint8_t* p = out.bytes.data();
  p[0] = 0xFF, p[1] = 0xFF, p[2] = 0xFD, p[3] = 0x00, p[4] = id;
  put_u16(p + 5, static_cast<std::uint32_t>(length));
  const std::size_t crc_at = kHeader2 + stuffed;
  put_u16(p + crc_at, crc16({p, crc_at}));
  out.size = crc_at + 2;
  return true;
}

bool encode_v1(std::uint8_t id, std::uint8_t code, std::span<const std::uint8_t> params, Packet& out) {
  if (params.size() + 2 > 0xFF || params.size() + 6 > out.bytes.size()) return false;
  std::uint8_t* p = out.bytes.data();
  p[0] = 0xFF, p[1] = 0xFF, p[2] = id;
  p[3] = static_cast<std::uint8_t>(params.size() + 2);
  p[4] = code;
  if (!params.empty()) std::memcpy(p + 5, params.data(), params.size());
  p[5 + params.size()] = checksum1({p + 2, params.size() + 3});
  out.size = params.size() + 6;
  return true;
}

}  // namespace

std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t b : bytes)
    crc = static_cast<std::uint16_t>((crc << 8) ^ kCrcTable[((crc >> 8) ^ b) & 0xFF]);
  return crc;
}

std::uint8_t checksum1(std::span<const std::uint8_t> bytes) {
  unsigned sum = 0;
  for (std::uint8_t b : bytes) sum += b;
  return static_cast<std::uint8_t>(~sum & 0xFF);
}

ErrorClass classify_error(Protocol protocol, std::uint8_t error) {
  if (error == 0) return ErrorClass::none;
  if (protocol == Protocol::v1) {
    if (error & (err1::kOverload | err1::kOverheating | err1::kInputVoltage)) return ErrorClass::hardware;
    if (error & (err1::kRange | err1::kAngleLimit | err1::kInstruction)) return ErrorClass::command;
    return (error & err1::kChecksum) ? ErrorClass::transmission : ErrorClass::command;
  }
  if (error & err2::kAlert) return ErrorClass::hardware;
  return (error & 0x7F) == err2::kCrc ? ErrorClass::transmission : ErrorClass::command;
}

std::string describe_error(Protocol protocol, std::uint8_t error) {
  std::string out;
  if (protocol == Protocol::v1) {
    if (error & err1::kInputVoltage) append(out, "input voltage");
    if (error & err1::kAngleLimit) append(out, "angle limit");
    if (error & err1::kOverheating) append(out, "overheating");
    if (error & err1::kRange) append(out, "range");
    if (error & err1::kChecksum) append(out, "checksum");
    if (error & err1::kOverload) append(out, "overload");
    if (error & err1::kInstruction) append(out, "instruction");
    if (error & 0x80) append(out, "bit 7");
    return out;
  }
  if (error & err2::kAlert) append(out, "hardware alert");
  switch (error & 0x7F) {
    case 0:
      break;
    case err2::kResultFail:
      append(out, "result fail");
      break;
    case err2::kInstruction:
      append(out, "instruction error");
      break;
    case err2::kCrc:
      append(out, "CRC error");
      break;
    case err2::kDataRange:
      append(out, "data range error");
      break;
    case err2::kDataLength:
      append(out, "data length error");
      break;
    case err2::kDataLimit:
      append(out, "data limit error");
      break;
    case err2::kAccess:
      append(out, "access error");
      break;
    default:
      append(out, "unknown error number");
      break;
  }
  return out;
}

std::string describe_hardware_error(std::uint8_t status) {
  std::string out;
  if (status & hwerr::kInputVoltage) append(out, "input voltage");
  if (status & hwerr::kOverheating) append(out, "overheating");
  if (status & hwerr::kMotorEncoder) append(out, "motor encoder");
  if (status & hwerr::kElectricalShock) append(out, "electrical shock");
  if (status & hwerr::kOverload) append(out, "overload");
  return out;
}

std::size_t stuff(std::span<const std::uint8_t> body, std::span<std::uint8_t> out) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < body.size(); ++i) {
    if (n >= out.size()) return 0;
    out[n++] = body[i];
    if (i >= 2 && body[i] == 0xFD && body[i - 1] == 0xFF && body[i - 2] == 0xFF) {
      if (n >= out.size()) return 0;
      out[n++] = 0xFD;
    }
  }
  return body.empty() ? 0 : n;
}

std::size_t unstuff(std::span<const std::uint8_t> body, std::span<std::uint8_t> out) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < body.size() && n < out.size(); ++i) {
    const std::uint8_t b = body[i];
    out[n++] = b;
    if (i >= 2 && b == 0xFD && body[i - 1] == 0xFF && body[i - 2] == 0xFF && i + 1 < body.size() &&
        body[i + 1] == 0xFD)
      ++i;  // the stuffed FD
  }
  return n;
}

bool encode_instruction(Protocol protocol, std::uint8_t id, std::uint8_t instruction,
                        std::span<const std::uint8_t> params, Packet& out) {
  out.size = 0;
  if (!valid_id(protocol, id)) return false;
  if (protocol == Protocol::v1) return encode_v1(id, instruction, params, out);
  if (params.size() + 1 > kMaxParams) return false;
  std::array<std::uint8_t, kMaxParams + 1> body;
  body[0] = instruction;
  if (!params.empty()) std::memcpy(body.data() + 1, params.data(), params.size());
  return encode_v2(id, {body.data(), params.size() + 1}, out);
}

bool encode_status(Protocol protocol, std::uint8_t id, std::uint8_t error,
                   std::span<const std::uint8_t> params, Packet& out) {
  out.size = 0;
  if (id > kMaxId) return false;
  if (protocol == Protocol::v1) return encode_v1(id, error, params, out);
  if (params.size() + 2 > kMaxParams) return false;
  std::array<std::uint8_t, kMaxParams + 2> body;
  body[0] = inst::kStatus;
  body[1] = error;
  if (!params.empty()) std::memcpy(body.data() + 2, params.data(), params.size());
  return encode_v2(id, {body.data(), params.size() + 2}, out);
}

// ---- decoder ----

std::size_t PacketDecoder::push(std::span<const std::uint8_t> bytes) {
  std::size_t taken = 0;
  while (taken < bytes.size()) {
    if (end_ == buffer_.size()) compact();
    if (end_ == buffer_.size()) {  // full of unparsed bytes: drop the oldest
      const std::size_t drop = std::min<std::size_t>(bytes.size() - taken, buffer_.size() / 2);
      skip(drop);
      compact();
    }
    const std::size_t n = std::min(bytes.size() - taken, buffer_.size() - end_);
    std::memcpy(buffer_.data() + end_, bytes.data() + taken, n);
    end_ += n;
    taken += n;
  }
  return taken;
}

void PacketDecoder::reset() { begin_ = end_ = 0; }

void PacketDecoder::skip(std::size_t n) {
  n = std::min(n, end_ - begin_);
  begin_ += n;
  stats_.skipped_bytes += n;
  if (begin_ == end_) begin_ = end_ = 0;
}

void PacketDecoder::compact() {
  if (begin_ == 0) return;
  std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
  end_ -= begin_;
  begin_ = 0;
}

bool PacketDecoder::next(DecodedPacket& out) { return protocol_ == Protocol::v1 ? try_v1(out) : try_v2(out); }

bool PacketDecoder::try_v1(DecodedPacket& out) {
  while (end_ - begin_ >= kHeader1) {
    const std::uint8_t* p = buffer_.data() + begin_;
    if (p[0] != 0xFF || p[1] != 0xFF || p[2] == 0xFF) {
      skip(1);
      continue;
    }
    const std::size_t length = p[3];
    if (length < 2) {
      ++stats_.bad_length;
      skip(1);
      continue;
    }
    const std::size_t total = kHeader1 + length;
    if (end_ - begin_ < total) return false;  // wait for the rest
    if (checksum1({p + 2, length + 1}) != p[total - 1]) {
      ++stats_.bad_checksum;
      skip(1);
      continue;
    }
    out.id = p[2];
    out.code = p[4];
    out.status = expect_ == Expect::status;
    out.param_count = length - 2;
    std::memcpy(out.params.data(), p + 5, out.param_count);
    ++stats_.packets;
    begin_ += total;
    if (begin_ == end_) begin_ = end_ = 0;
    return true;
  }
  return false;
}

bool PacketDecoder::try_v2(DecodedPacket& out) {
  while (end_ - begin_ >= 4) {
    const std::uint8_t* p = buffer_.data() + begin_;
    if (p[0] != 0xFF || p[1] != 0xFF || p[2] != 0xFD || p[3] != 0x00) {
      skip(1);
      continue;
    }
    if (end_ - begin_ < kHeader2) return false;
    const std::size_t length = get_u16(p + 5);
    const std::size_t min_length = expect_ == Expect::status ? 4 : 3;
    if (length < min_length || kHeader2 + length > kMaxPacketBytes || p[4] == 0xFF) {
      ++stats_.bad_length;
      skip(1);
      continue;
    }
    const std::size_t total = kHeader2 + length;
    if (end_ - begin_ < total) return false;
    if (crc16({p, total - 2}) != get_u16(p + total - 2)) {
      ++stats_.bad_checksum;
      skip(1);
      continue;
    }
    // Unstuff the body (instruction and parameters) into the output's parameter buffer.
    std::array<std::uint8_t, kMaxPacketBytes> body;
    const std::size_t n = unstuff({p + kHeader2, length - 2}, body);
    const bool is_status = n >= 2 && body[0] == inst::kStatus;
    const bool wanted = (expect_ == Expect::status) == is_status;
    begin_ += total;
    if (begin_ == end_) begin_ = end_ = 0;
    if (!wanted || n == 0) {  // an echo of our own instruction, or a status we do not serve
      stats_.skipped_bytes += total;
      continue;
    }
    out.id = p[4];
    out.status = is_status;
    const std::size_t skip_bytes = is_status ? 2 : 1;
    out.code = is_status ? body[1] : body[0];
    out.param_count = n - skip_bytes;
    std::memcpy(out.params.data(), body.data() + skip_bytes, out.param_count);
    ++stats_.packets;
    return true;
  }
  return false;
}

}  // namespace cocarry::hw::dxl
