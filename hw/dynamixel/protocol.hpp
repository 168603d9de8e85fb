#pragma once
// Dynamixel wire protocols, from the ROBOTIS e-manual (Protocol 1.0 and 2.0 pages):
//   1.0: FF FF ID LEN INST|ERR PARAMS CHK        LEN = params + 2, CHK = ~(ID + LEN + ... ) & 0xFF
//   2.0: FF FF FD 00 ID LEN_L LEN_H INST PARAMS CRC_L CRC_H
//        LEN = stuffed params + 3; a status packet's INST is 0x55 and its first parameter the
//        error byte; FF FF FD inside INST..PARAMS is sent as FF FF FD FD (byte stuffing);
//        CRC-16 over everything before it (polynomial 0x8005, initial 0, no reflection).
// Packets are built into and decoded from fixed-size buffers: nothing here allocates, so
// the control loop may use it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace cocarry::hw::dxl {

enum class Protocol : std::uint8_t { v1 = 1, v2 = 2 };

inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kMaxId = 0xFC;  // 253 ids (0..252); 2.0 reserves 0xFD

// Instructions (both protocols unless noted).
namespace inst {
inline constexpr std::uint8_t kPing = 0x01;
inline constexpr std::uint8_t kRead = 0x02;
inline constexpr std::uint8_t kWrite = 0x03;
inline constexpr std::uint8_t kRegWrite = 0x04;
inline constexpr std::uint8_t kAction = 0x05;
inline constexpr std::uint8_t kReboot = 0x08;    // 2.0 only
inline constexpr std::uint8_t kStatus = 0x55;    // 2.0: the instruction byte of a status packet
inline constexpr std::uint8_t kSyncRead = 0x82;  // 2.0 only
inline constexpr std::uint8_t kSyncWrite = 0x83;
inline constexpr std::uint8_t kBulkRead = 0x92;  // 1.0: MX series only
}  // namespace inst

// Protocol 1.0 status error bits.
namespace err1 {
inline constexpr std::uint8_t kInputVoltage = 0x01;
inline constexpr std::uint8_t kAngleLimit = 0x02;
inline constexpr std::uint8_t kOverheating = 0x04;
inline constexpr std::uint8_t kRange = 0x08;
inline constexpr std::uint8_t kChecksum = 0x10;
inline constexpr std::uint8_t kOverload = 0x20;
inline constexpr std::uint8_t kInstruction = 0x40;
}  // namespace err1

// Protocol 2.0 status error byte: bit 7 is the hardware alert (details in the Hardware
// Error Status register), bits 0..6 an error number.
namespace err2 {
inline constexpr std::uint8_t kAlert = 0x80;
inline constexpr std::uint8_t kResultFail = 1;
inline constexpr std::uint8_t kInstruction = 2;
inline constexpr std::uint8_t kCrc = 3;
inline constexpr std::uint8_t kDataRange = 4;
inline constexpr std::uint8_t kDataLength = 5;
inline constexpr std::uint8_t kDataLimit = 6;
inline constexpr std::uint8_t kAccess = 7;
}  // namespace err2

// Protocol 2.0 Hardware Error Status register bits (X series).
namespace hwerr {
inline constexpr std::uint8_t kInputVoltage = 0x01;
inline constexpr std::uint8_t kOverheating = 0x04;
inline constexpr std::uint8_t kMotorEncoder = 0x08;
inline constexpr std::uint8_t kElectricalShock = 0x10;
inline constexpr std::uint8_t kOverload = 0x20;
}  // namespace hwerr

// What a status error byte means for the one who sent the instruction.
enum class ErrorClass : std::uint8_t {
  none,
  transmission,  // the servo received a corrupt instruction (checksum / CRC): send it again
  command,       // the instruction was refused (range, angle limit, instruction, access ...)
  hardware,      // the servo is unwell (overload, overheating, voltage; 2.0: alert)
};
ErrorClass classify_error(Protocol protocol, std::uint8_t error);
// "overload, overheating" (1.0 bits), "data range error" / "hardware alert" (2.0); "" for 0.
std::string describe_error(Protocol protocol, std::uint8_t error);
// "overload, motor encoder" for a 2.0 Hardware Error Status value.
std::string describe_hardware_error(std::uint8_t status);

// CRC-16 of Protocol 2.0 (polynomial 0x8005, no reflection), continuing from crc.
std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0);
// ~(sum of bytes) & 0xFF, the 1.0 checksum over ID .. last parameter.
std::uint8_t checksum1(std::span<const std::uint8_t> bytes);

// Largest packet either side builds or accepts [bytes]; a 2.0 packet may be longer in
// principle, but no instruction this driver sends or answer it expects comes near it.
inline constexpr std::size_t kMaxPacketBytes = 1024;
// Largest parameter block (after unstuffing).
inline constexpr std::size_t kMaxParams = kMaxPacketBytes - 16;

// A packet on the wire.
struct Packet {
  std::array<std::uint8_t, kMaxPacketBytes> bytes{};
  std::size_t size = 0;
  std::span<const std::uint8_t> view() const { return {bytes.data(), size}; }
};

// Builds an instruction packet (1.0 and 2.0; 2.0 with stuffing). False, and out.size = 0,
// if the id is out of range (above 0xFC and not broadcast) or it would not fit.
[[nodiscard]] bool encode_instruction(Protocol protocol, std::uint8_t id, std::uint8_t instruction,
                                      std::span<const std::uint8_t> params, Packet& out);
// Builds a status packet, as a servo (or its emulator) answers.
[[nodiscard]] bool encode_status(Protocol protocol, std::uint8_t id, std::uint8_t error,
                                 std::span<const std::uint8_t> params, Packet& out);

// 2.0 byte stuffing of a packet body (instruction and parameters): FF FF FD -> FF FF FD FD.
// Returns the stuffed size, or 0 if it would not fit in out.
std::size_t stuff(std::span<const std::uint8_t> body, std::span<std::uint8_t> out);
// The reverse; returns the unstuffed size (out may alias body: it never grows).
std::size_t unstuff(std::span<const std::uint8_t> body, std::span<std::uint8_t> out);

// A decoded packet: for an instruction packet `code` is the instruction; for a status
// packet the error byte (1.0 has no other way to tell them apart; in 2.0 the decoder
// moves the error byte of a 0x55 packet there and marks it as a status).
struct DecodedPacket {
  std::uint8_t id = 0;
  bool status = false;  // 2.0: instruction 0x55; 1.0: as the decoder was told to expect
  std::uint8_t code = 0;
  std::array<std::uint8_t, kMaxParams> params{};
  std::size_t param_count = 0;
  std::span<const std::uint8_t> param_view() const { return {params.data(), param_count}; }
};

struct DecoderStats {
  std::uint64_t packets = 0;
  std::uint64_t bad_checksum = 0;   // a header and a length, but the checksum / CRC failed
  std::uint64_t bad_length = 0;     // a header with an impossible length
  std::uint64_t skipped_bytes = 0;  // bytes before a header, or of packets thrown away
};

// Finds packets in a byte stream, resynchronising on the next header after noise, a
// truncated packet (the next header inside it), a bad length or a bad checksum. push()
// takes bytes, next() yields the packets found so far one at a time. Never allocates.
class PacketDecoder {
 public:
  enum class Expect : std::uint8_t { instructions, status };
  PacketDecoder(Protocol protocol, Expect expect) : protocol_(protocol), expect_(expect) {}

  // Appends bytes; when the buffer is full, the oldest unparsed bytes are dropped (and
  // counted as skipped). Returns how many of `bytes` were taken (all of them).
  std::size_t push(std::span<const std::uint8_t> bytes);
  // The next complete, valid packet, if any.
  [[nodiscard]] bool next(DecodedPacket& out);
  // Drops everything buffered (a new transaction starts on a quiet line).
  void reset();
  std::size_t buffered() const { return end_ - begin_; }
  const DecoderStats& stats() const { return stats_; }
  Protocol protocol() const { return protocol_; }

 private:
  bool try_v1(DecodedPacket& out);
  bool try_v2(DecodedPacket& out);
  void skip(std::size_t n);
  void compact();

  Protocol protocol_;
  Expect expect_;
  std::array<std::uint8_t, 2 * kMaxPacketBytes> buffer_{};
  std::size_t begin_ = 0, end_ = 0;
  DecoderStats stats_;
};

// Little-endian register values.
inline void put_u16(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xFF);
  p[1] = static_cast<std::uint8_t>((v >> 8) & 0xFF);
}
inline std::uint32_t get_u16(const std::uint8_t* p) { return p[0] | (static_cast<std::uint32_t>(p[1]) << 8); }
inline void put_le(std::uint8_t* p, std::uint32_t v, int size) {
  for (int i = 0; i < size; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}
inline std::uint32_t get_le(const std::uint8_t* p, int size) {
  std::uint32_t v = 0;
  for (int i = 0; i < size; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

}  // namespace cocarry::hw::dxl
