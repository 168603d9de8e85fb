// Dynamixel packets against the ROBOTIS e-manual's own examples (Protocol 1.0 and 2.0
// pages, DynamixelSDK), CRC and stuffing round trips, every status error bit, and a
// decoder fed malformed input.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "hw/dynamixel/protocol.hpp"
#include "tests/hw/dxl_bytes.hpp"

namespace cocarry::hw::dxl {
namespace {

using testing::hex;
using testing::instruction;

std::vector<std::uint8_t> bytes(const Packet& p) { return {p.bytes.begin(), p.bytes.begin() + p.size}; }

std::vector<std::uint8_t> status(Protocol protocol, std::uint8_t id, std::uint8_t error,
                                 const std::vector<std::uint8_t>& params) {
  Packet p;
  EXPECT_TRUE(encode_status(protocol, id, error, params, p));
  return bytes(p);
}

// All packets a decoder finds in `stream`.
std::vector<DecodedPacket> decode_all(Protocol protocol, PacketDecoder::Expect expect,
                                      const std::vector<std::uint8_t>& stream, DecoderStats* stats = nullptr,
                                      std::size_t chunk = 7) {
  PacketDecoder decoder(protocol, expect);
  std::vector<DecodedPacket> out;
  DecodedPacket p;
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    const std::size_t n = std::min(chunk, stream.size() - at);
    decoder.push({stream.data() + at, n});
    while (decoder.next(p)) out.push_back(p);
  }
  if (stats) *stats = decoder.stats();
  return out;
}

std::vector<std::uint8_t> params_of(const DecodedPacket& p) {
  return {p.params.begin(), p.params.begin() + p.param_count};
}

// ---- the manuals' examples ----

TEST(DxlProtocol2, PingOfId1IsTheManualsPacket) {
  EXPECT_EQ(instruction(Protocol::v2, 1, inst::kPing, {}), hex("FF FF FD 00 01 03 00 01 19 4E"));
}

TEST(DxlProtocol2, PingStatusCarriesModelAndFirmware) {
  // XM430-W210, model 1030, firmware 38.
  EXPECT_EQ(status(Protocol::v2, 1, 0, {0x06, 0x04, 0x26}), hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"));
}

TEST(DxlProtocol2, ReadWriteSyncReadSyncWriteAreTheManualsPackets) {
  EXPECT_EQ(instruction(Protocol::v2, 1, inst::kRead, {0x84, 0x00, 0x04, 0x00}),
            hex("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"));
  EXPECT_EQ(status(Protocol::v2, 1, 0, {0xA6, 0, 0, 0}), hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"));
  EXPECT_EQ(instruction(Protocol::v2, 1, inst::kWrite, {0x74, 0x00, 0x00, 0x02, 0x00, 0x00}),
            hex("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"));
  EXPECT_EQ(status(Protocol::v2, 1, 0, {}), hex("FF FF FD 00 01 04 00 55 00 A1 0C"));
  EXPECT_EQ(instruction(Protocol::v2, kBroadcastId, inst::kSyncRead, {0x84, 0x00, 0x04, 0x00, 0x01, 0x02}),
            hex("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"));
  EXPECT_EQ(instruction(Protocol::v2, kBroadcastId, inst::kSyncWrite,
                        {0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0, 0, 0, 0x02, 0xAA, 0, 0, 0}),
            hex("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"));
}

TEST(DxlProtocol1, ReadOfOneByteAt0x2BIsTheManualsPacket) {
  EXPECT_EQ(instruction(Protocol::v1, 1, inst::kRead, {0x2B, 0x01}), hex("FF FF 01 04 02 2B 01 CC"));
  // The answer: 32 degrees Celsius, no error.
  EXPECT_EQ(status(Protocol::v1, 1, 0, {0x20}), hex("FF FF 01 03 00 20 DB"));
}

TEST(DxlProtocol1, PingWriteSyncWriteBulkReadAreTheManualsPackets) {
  EXPECT_EQ(instruction(Protocol::v1, 1, inst::kPing, {}), hex("FF FF 01 02 01 FB"));
  EXPECT_EQ(status(Protocol::v1, 1, 0, {}), hex("FF FF 01 02 00 FC"));
  EXPECT_EQ(instruction(Protocol::v1, kBroadcastId, inst::kWrite, {0x03, 0x01}),
            hex("FF FF FE 04 03 03 01 F6"));
  // Goal position and moving speed of ids 0..3.
  EXPECT_EQ(instruction(Protocol::v1, kBroadcastId, inst::kSyncWrite,
                        hex("1E 04 00 10 00 50 01 01 20 02 60 03 02 30 00 70 01 03 20 02 80 03")),
            hex("FF FF FE 18 83 1E 04 00 10 00 50 01 01 20 02 60 03 02 30 00 70 01 03 20 02 80 03 12"));
  EXPECT_EQ(instruction(Protocol::v1, kBroadcastId, inst::kBulkRead, hex("00 02 01 1E 02 02 24")),
            hex("FF FF FE 09 92 00 02 01 1E 02 02 24 1D"));
}

TEST(DxlProtocol, DecodesTheManualsStatusPackets) {
  auto v2 = decode_all(Protocol::v2, PacketDecoder::Expect::status,
                       hex("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"));
  ASSERT_EQ(v2.size(), 1u);
  EXPECT_EQ(v2[0].id, 1);
  EXPECT_TRUE(v2[0].status);
  EXPECT_EQ(v2[0].code, 0);
  EXPECT_EQ(params_of(v2[0]), hex("A6 00 00 00"));
  auto v1 = decode_all(Protocol::v1, PacketDecoder::Expect::status, hex("FF FF 01 03 00 20 DB"));
  ASSERT_EQ(v1.size(), 1u);
  EXPECT_EQ(v1[0].id, 1);
  EXPECT_EQ(params_of(v1[0]), hex("20"));
}

TEST(DxlProtocol, RefusesIdsOutOfRange) {
  Packet p;
  EXPECT_FALSE(encode_instruction(Protocol::v2, 0xFD, inst::kPing, {}, p));
  EXPECT_EQ(p.size, 0u);
  EXPECT_FALSE(encode_instruction(Protocol::v1, 0xFF, inst::kPing, {}, p));
  EXPECT_FALSE(encode_status(Protocol::v2, kBroadcastId, 0, {}, p));
  const std::vector<std::uint8_t> too_many(300, 1);
  EXPECT_FALSE(encode_instruction(Protocol::v1, 1, inst::kWrite, too_many, p)) << "1.0 LEN is one byte";
}

// ---- CRC and stuffing ----

TEST(DxlProtocol2, CrcContinuesAcrossChunksAndCatchesEveryBitFlip) {
  const auto packet = hex("FF FF FD 00 01 07 00 02 84 00 04 00");
  const std::uint16_t whole = crc16(packet);
  EXPECT_EQ(whole, 0x151D);
  EXPECT_EQ(crc16(std::span(packet).subspan(5), crc16(std::span(packet).first(5))), whole);
  for (std::size_t i = 0; i < packet.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      auto flipped = packet;
      flipped[i] ^= static_cast<std::uint8_t>(1 << bit);
      EXPECT_NE(crc16(flipped), whole) << "byte " << i << " bit " << bit;
    }
}

TEST(DxlProtocol2, StuffsFfFfFdInParametersAndCountsItInTheLength) {
  // WRITE of FF FF FD at address 0x0074 (a goal position of 0xFDFFFF).
  const auto packet = instruction(Protocol::v2, 1, inst::kWrite, hex("74 00 FF FF FD 00"));
  ASSERT_EQ(packet.size(), 17u);
  EXPECT_EQ(std::vector<std::uint8_t>(packet.begin() + 7, packet.begin() + 15),
            hex("03 74 00 FF FF FD FD 00"));
  EXPECT_EQ(get_u16(packet.data() + 5), 10u) << "LEN counts the stuffed byte";
  const auto decoded = decode_all(Protocol::v2, PacketDecoder::Expect::instructions, packet);
  ASSERT_EQ(decoded.size(), 1u);
  EXPECT_EQ(decoded[0].code, inst::kWrite);
  EXPECT_EQ(params_of(decoded[0]), hex("74 00 FF FF FD 00"));
}

TEST(DxlProtocol2, StuffingRoundTripsRandomBodiesRichInFfAndFd) {
  std::mt19937 rng(21);
  std::uniform_int_distribution<int> pick(0, 3), len(1, 200);
  const std::uint8_t alphabet[] = {0xFF, 0xFD, 0x00, 0x55};
  std::array<std::uint8_t, 512> stuffed{}, back{};
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> body(static_cast<std::size_t>(len(rng)));
    for (auto& b : body) b = alphabet[pick(rng)];
    const std::size_t n = stuff(body, stuffed);
    ASSERT_GE(n, body.size());
    // No unstuffed FF FF FD is left followed by anything but the stuffed FD.
    for (std::size_t i = 2; i + 1 < n; ++i)
      if (stuffed[i - 2] == 0xFF && stuffed[i - 1] == 0xFF && stuffed[i] == 0xFD) {
        ASSERT_EQ(stuffed[i + 1], 0xFD) << "trial " << trial << " at " << i;
        ++i;
      }
    const std::size_t m = unstuff({stuffed.data(), n}, back);
    ASSERT_EQ(std::vector<std::uint8_t>(back.begin(), back.begin() + m), body) << "trial " << trial;
  }
}

TEST(DxlProtocol, PacketsRoundTripThroughTheDecoderInBothProtocols) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 60);
  for (Protocol protocol : {Protocol::v1, Protocol::v2}) {
    std::vector<std::uint8_t> stream;
    std::vector<std::vector<std::uint8_t>> sent;
    for (int i = 0; i < 300; ++i) {
      std::vector<std::uint8_t> params(static_cast<std::size_t>(len(rng)));
      for (auto& b : params) b = (byte(rng) < 128) ? 0xFF : static_cast<std::uint8_t>(byte(rng));
      const auto p = status(protocol, static_cast<std::uint8_t>(i % 200), 0, params);
      stream.insert(stream.end(), p.begin(), p.end());
      sent.push_back(params);
    }
    DecoderStats stats;
    const auto got = decode_all(protocol, PacketDecoder::Expect::status, stream, &stats, 13);
    ASSERT_EQ(got.size(), sent.size()) << "protocol " << int(protocol);
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].id, i % 200);
      EXPECT_EQ(params_of(got[i]), sent[i]);
    }
    EXPECT_EQ(stats.bad_checksum + stats.bad_length + stats.skipped_bytes, 0u);
  }
}

// ---- status error bits ----

TEST(DxlProtocol1, EveryErrorBitIsNamedAndClassified) {
  struct Bit {
    std::uint8_t bit;
    const char* name;
    ErrorClass cls;
  };
  const Bit bits[] = {
      {err1::kInputVoltage, "input voltage", ErrorClass::hardware},
      {err1::kAngleLimit, "angle limit", ErrorClass::command},
      {err1::kOverheating, "overheating", ErrorClass::hardware},
      {err1::kRange, "range", ErrorClass::command},
      {err1::kChecksum, "checksum", ErrorClass::transmission},
      {err1::kOverload, "overload", ErrorClass::hardware},
      {err1::kInstruction, "instruction", ErrorClass::command},
  };
  for (const Bit& b : bits) {
    EXPECT_EQ(describe_error(Protocol::v1, b.bit), b.name);
    EXPECT_EQ(classify_error(Protocol::v1, b.bit), b.cls) << b.name;
    // The error byte reaches the one who asked, in the decoded status packet.
    const auto got =
        decode_all(Protocol::v1, PacketDecoder::Expect::status, status(Protocol::v1, 3, b.bit, {1, 2}));
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].code, b.bit);
  }
  EXPECT_EQ(describe_error(Protocol::v1, 0), "");
  EXPECT_EQ(classify_error(Protocol::v1, 0), ErrorClass::none);
  // A hardware fault outranks a command error reported with it.
  EXPECT_EQ(classify_error(Protocol::v1, err1::kOverload | err1::kRange), ErrorClass::hardware);
  EXPECT_EQ(describe_error(Protocol::v1, err1::kOverload | err1::kOverheating), "overheating, overload");
}

TEST(DxlProtocol2, EveryErrorNumberAndTheAlertBitAreNamedAndClassified) {
  struct Num {
    std::uint8_t number;
    const char* name;
    ErrorClass cls;
  };
  const Num numbers[] = {
      {err2::kResultFail, "result fail", ErrorClass::command},
      {err2::kInstruction, "instruction error", ErrorClass::command},
      {err2::kCrc, "CRC error", ErrorClass::transmission},
      {err2::kDataRange, "data range error", ErrorClass::command},
      {err2::kDataLength, "data length error", ErrorClass::command},
      {err2::kDataLimit, "data limit error", ErrorClass::command},
      {err2::kAccess, "access error", ErrorClass::command},
  };
  for (const Num& n : numbers) {
    EXPECT_EQ(describe_error(Protocol::v2, n.number), n.name);
    EXPECT_EQ(classify_error(Protocol::v2, n.number), n.cls) << n.name;
    const auto got =
        decode_all(Protocol::v2, PacketDecoder::Expect::status, status(Protocol::v2, 3, n.number, {}));
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].code, n.number);
  }
  EXPECT_EQ(describe_error(Protocol::v2, err2::kAlert), "hardware alert");
  EXPECT_EQ(classify_error(Protocol::v2, err2::kAlert), ErrorClass::hardware);
  EXPECT_EQ(classify_error(Protocol::v2, err2::kAlert | err2::kCrc), ErrorClass::hardware);
  EXPECT_EQ(describe_error(Protocol::v2, 0x7F), "unknown error number");
  EXPECT_EQ(describe_hardware_error(hwerr::kInputVoltage), "input voltage");
  EXPECT_EQ(describe_hardware_error(hwerr::kOverheating), "overheating");
  EXPECT_EQ(describe_hardware_error(hwerr::kMotorEncoder), "motor encoder");
  EXPECT_EQ(describe_hardware_error(hwerr::kElectricalShock), "electrical shock");
  EXPECT_EQ(describe_hardware_error(hwerr::kOverload), "overload");
  EXPECT_EQ(describe_hardware_error(hwerr::kOverload | hwerr::kOverheating), "overheating, overload");
}

// ---- malformed input ----

class Malformed : public ::testing::TestWithParam<Protocol> {};

TEST_P(Malformed, TruncatedPacketIsSkippedAndTheNextOneFound) {
  const Protocol protocol = GetParam();
  const auto good = status(protocol, 5, 0, {1, 2, 3, 4});
  std::vector<std::uint8_t> stream(good.begin(), good.begin() + static_cast<long>(good.size() - 3));
  stream.insert(stream.end(), good.begin(), good.end());
  DecoderStats stats;
  const auto got = decode_all(protocol, PacketDecoder::Expect::status, stream, &stats);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(params_of(got[0]), hex("01 02 03 04"));
  EXPECT_GT(stats.skipped_bytes, 0u);
}

TEST_P(Malformed, WrongLengthIsCountedAndSkipped) {
  const Protocol protocol = GetParam();
  auto bad = status(protocol, 5, 0, {1, 2, 3, 4});
  const std::size_t len_at = protocol == Protocol::v1 ? 3 : 5;
  bad[len_at] = 1;  // shorter than any status packet
  const auto good = status(protocol, 6, 0, {9});
  std::vector<std::uint8_t> stream = bad;
  stream.insert(stream.end(), good.begin(), good.end());
  DecoderStats stats;
  const auto got = decode_all(protocol, PacketDecoder::Expect::status, stream, &stats);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 6);
  EXPECT_GE(stats.bad_length, 1u);
  // Longer than the bytes that follow: the decoder waits, then fails the checksum once
  // they come, and still finds the packet behind.
  auto longer = status(protocol, 5, 0, {1, 2});
  longer[len_at] = static_cast<std::uint8_t>(longer[len_at] + 6);
  stream = longer;
  for (int i = 0; i < 3; ++i) stream.insert(stream.end(), good.begin(), good.end());
  const auto got2 = decode_all(protocol, PacketDecoder::Expect::status, stream, &stats);
  ASSERT_GE(got2.size(), 2u);
  EXPECT_EQ(got2.back().id, 6);
}

TEST_P(Malformed, BadChecksumIsCountedAndNotDelivered) {
  const Protocol protocol = GetParam();
  auto bad = status(protocol, 5, 0, {1, 2, 3});
  bad.back() ^= 0x01;
  DecoderStats stats;
  EXPECT_TRUE(decode_all(protocol, PacketDecoder::Expect::status, bad, &stats).empty());
  EXPECT_EQ(stats.bad_checksum, 1u);
  // A flipped parameter byte, too.
  bad = status(protocol, 5, 0, {1, 2, 3});
  bad[bad.size() - 3] ^= 0x40;
  EXPECT_TRUE(decode_all(protocol, PacketDecoder::Expect::status, bad, &stats).empty());
  EXPECT_EQ(stats.bad_checksum, 1u);
}

TEST_P(Malformed, OneMegabyteOfNoiseWithPacketsInsideNeitherCrashesNorLosesThem) {
  const Protocol protocol = GetParam();
  std::mt19937 rng(1234);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::uint8_t> stream;
  stream.reserve(1 << 20);
  int planted = 0;
  while (stream.size() < (1u << 20)) {
    const int noise = 200 + byte(rng) * 8;
    // Noise rich in header bytes, the decoder's worst case.
    for (int i = 0; i < noise; ++i)
      stream.push_back(byte(rng) < 100 ? 0xFF : static_cast<std::uint8_t>(byte(rng)));
    // A quiet gap, as between transactions on a bus: noise just before a packet may
    // otherwise swallow its header into a false one.
    for (int i = 0; i < 8; ++i) stream.push_back(0x00);
    const auto p = status(protocol, 42, 0, {0xC0, 0xCA, 0x00, 0x01});
    stream.insert(stream.end(), p.begin(), p.end());
    ++planted;
  }
  DecoderStats stats;
  // Pushed as the bus reads (256 bytes at a time, packets taken in between).
  const auto got = decode_all(protocol, PacketDecoder::Expect::status, stream, &stats, 256);
  int found = 0;
  for (const auto& p : got)
    if (p.id == 42 && params_of(p) == hex("C0 CA 00 01")) ++found;
  // Noise can hide a packet only by posing as a long packet that swallows it: rare.
  EXPECT_GE(found, planted * 9 / 10) << "planted " << planted;
  EXPECT_LE(found, planted + 2);
  EXPECT_GT(stats.skipped_bytes, 500'000u);
}

TEST_P(Malformed, PureNoiseInOneHugePushIsBoundedAndHarmless) {
  const Protocol protocol = GetParam();
  std::mt19937 rng(99);
  std::vector<std::uint8_t> noise(1 << 20);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  PacketDecoder decoder(protocol, PacketDecoder::Expect::status);
  EXPECT_EQ(decoder.push(noise), noise.size());
  DecodedPacket p;
  int n = 0;
  while (decoder.next(p) && n < 100000) ++n;
  EXPECT_LE(decoder.buffered(), 2 * kMaxPacketBytes);
  // After noise and a reset, the next good packet is found.
  decoder.reset();
  const auto good = status(protocol, 1, 0, {7});
  decoder.push(good);
  ASSERT_TRUE(decoder.next(p));
  EXPECT_EQ(p.id, 1);
}

INSTANTIATE_TEST_SUITE_P(BothProtocols, Malformed, ::testing::Values(Protocol::v1, Protocol::v2),
                         [](const auto& info) { return info.param == Protocol::v1 ? "v1" : "v2"; });

TEST(DxlProtocol2, AnEchoedInstructionIsNotTakenForAStatus) {
  // Half-duplex adapters without direction control hear their own instruction.
  auto stream = instruction(Protocol::v2, 1, inst::kRead, {0x84, 0x00, 0x04, 0x00});
  const auto answer = status(Protocol::v2, 1, 0, {1, 0, 0, 0});
  stream.insert(stream.end(), answer.begin(), answer.end());
  const auto got = decode_all(Protocol::v2, PacketDecoder::Expect::status, stream);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].status);
  EXPECT_EQ(params_of(got[0]), hex("01 00 00 00"));
}

}  // namespace
}  // namespace cocarry::hw::dxl
