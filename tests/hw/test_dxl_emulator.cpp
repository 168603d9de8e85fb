// The bus emulator in-process: it answers like the e-manual's servos (the manuals'
// packets, status return levels, refusals, broadcast rules), its servo model behaves like
// a torque-limited position servo, and its faults do what they say.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hw/dynamixel/emulator/bus_emulator.hpp"
#include "tests/hw/dxl_bytes.hpp"

namespace cocarry::hw::dxl::emu {
namespace {

using testing::hex;
using testing::instruction;

std::vector<Reply> send(BusEmulator& bus, const std::vector<std::uint8_t>& bytes) {
  std::vector<Reply> replies;
  bus.receive(bytes, replies);
  return replies;
}

// The one status packet of a reply, decoded.
DecodedPacket decode(Protocol protocol, const Reply& reply) {
  PacketDecoder d(protocol, PacketDecoder::Expect::status);
  d.push(reply.bytes);
  DecodedPacket p;
  EXPECT_TRUE(d.next(p));
  return p;
}

TEST(DxlEmulator, AnswersTheManualsTemperatureReadAndPing) {
  BusEmulator bus(Protocol::v1);
  bus.add(*find_model("RX-28"), 1).set_reg(Reg::present_temperature, 32);
  auto replies = send(bus, hex("FF FF 01 04 02 2B 01 CC"));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].bytes, hex("FF FF 01 03 00 20 DB"));
  EXPECT_DOUBLE_EQ(replies[0].delay_s, 500e-6) << "factory Return Delay Time 250 x 2 us";
  replies = send(bus, hex("FF FF 01 02 01 FB"));
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(replies[0].bytes, hex("FF FF 01 02 00 FC"));
  EXPECT_TRUE(send(bus, hex("FF FF 02 02 01 FA")).empty()) << "no servo 2";
}

TEST(DxlEmulator, Protocol2PingCarriesTheModelNumber) {
  BusEmulator bus(Protocol::v2);
  bus.add(*find_model("XM540-W270"), 1);
  const auto replies = send(bus, hex("FF FF FD 00 01 03 00 01 19 4E"));
  ASSERT_EQ(replies.size(), 1u);
  const DecodedPacket p = decode(Protocol::v2, replies[0]);
  EXPECT_EQ(get_u16(p.params.data()), 1120u);
}

TEST(DxlEmulator, StatusReturnLevelAndBroadcastDecideWhoAnswers) {
  BusEmulator bus(Protocol::v1);
  EmulatedServo& s = bus.add(*find_model("RX-64"), 3);
  const auto write_led = instruction(Protocol::v1, 3, inst::kWrite, {25, 1});
  EXPECT_EQ(send(bus, write_led).size(), 1u);
  EXPECT_EQ(s.reg(Reg::led), 1u);
  s.set_reg(Reg::status_return_level, 1);
  EXPECT_TRUE(send(bus, write_led).empty()) << "level 1: READ and PING only";
  EXPECT_EQ(send(bus, instruction(Protocol::v1, 3, inst::kRead, {25, 1})).size(), 1u);
  s.set_reg(Reg::status_return_level, 0);
  EXPECT_TRUE(send(bus, instruction(Protocol::v1, 3, inst::kRead, {25, 1})).empty());
  EXPECT_EQ(send(bus, instruction(Protocol::v1, 3, inst::kPing, {})).size(), 1u) << "PING always";
  s.set_reg(Reg::status_return_level, 2);
  EXPECT_TRUE(send(bus, instruction(Protocol::v1, kBroadcastId, inst::kWrite, {25, 0})).empty());
  EXPECT_EQ(s.reg(Reg::led), 0u) << "a broadcast WRITE is obeyed, not answered";
}

TEST(DxlEmulator, RefusesWhatTheServoWouldRefuse) {
  BusEmulator v1(Protocol::v1);
  EmulatedServo& rx = v1.add(*find_model("RX-64"), 1);
  // Present position is read-only; a goal beyond the CCW limit sets the angle limit bit.
  auto r = send(v1, instruction(Protocol::v1, 1, inst::kWrite, {36, 0, 0}));
  EXPECT_EQ(decode(Protocol::v1, r.at(0)).code, err1::kRange);
  rx.set_reg(Reg::ccw_angle_limit, 800);
  r = send(v1, instruction(Protocol::v1, 1, inst::kWrite, {30, 0x84, 0x03}));  // 900
  EXPECT_EQ(decode(Protocol::v1, r.at(0)).code, err1::kAngleLimit);
  EXPECT_EQ(rx.reg(Reg::goal_position), 512u) << "a refused write changes nothing";
  r = send(v1, instruction(Protocol::v1, 1, inst::kRead, {60, 4}));
  EXPECT_EQ(decode(Protocol::v1, r.at(0)).code, err1::kRange) << "beyond the table";
  r = send(v1, instruction(Protocol::v1, 1, inst::kRegWrite, {30, 0, 2}));
  EXPECT_EQ(decode(Protocol::v1, r.at(0)).code, err1::kInstruction) << "not emulated, and says so";

  BusEmulator v2(Protocol::v2);
  EmulatedServo& xm = v2.add(*find_model("XM540-W270"), 1);
  xm.set_reg(Reg::torque_enable, 1);
  r = send(v2, instruction(Protocol::v2, 1, inst::kWrite, {11, 0, 5}));  // operating mode (EEPROM)
  EXPECT_EQ(decode(Protocol::v2, r.at(0)).code, err2::kAccess) << "EEPROM is locked while the torque is on";
  EXPECT_EQ(xm.reg(Reg::operating_mode), 3u);
  EXPECT_THROW(v2.add(*find_model("RX-64"), 2), std::invalid_argument);
  EXPECT_THROW(v2.add(*find_model("XM540-W270"), 1), std::invalid_argument);
}

TEST(DxlEmulator, SyncWriteBulkReadAndSyncReadServeEachListedServo) {
  BusEmulator v1(Protocol::v1);
  v1.add(*find_model("MX-64"), 1);
  v1.add(*find_model("MX-64"), 2);
  v1.add(*find_model("RX-64"), 3);
  // Goal positions 0x010 / 0x220 / 0x030 and moving speeds to ids 1..3.
  EXPECT_TRUE(send(v1, instruction(Protocol::v1, kBroadcastId, inst::kSyncWrite,
                                   hex("1E 04 01 10 00 50 01 02 20 02 60 03 03 30 00 70 01")))
                  .empty());
  EXPECT_EQ(v1.servo(2)->reg(Reg::goal_position), 0x220u);
  EXPECT_EQ(v1.servo(3)->reg(Reg::moving_speed), 0x170u);
  // BULK_READ of goal position from 1 and 2 and 3: the RX-64 does not know it.
  const auto r = send(
      v1, instruction(Protocol::v1, kBroadcastId, inst::kBulkRead, hex("00 02 02 1E 02 01 1E 02 03 1E")));
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, 2) << "in the order asked";
  EXPECT_EQ(get_u16(decode(Protocol::v1, r[0]).params.data()), 0x220u);
  EXPECT_EQ(r[1].id, 1);

  BusEmulator v2(Protocol::v2);
  v2.add(*find_model("XM540-W270"), 1);
  v2.add(*find_model("XM540-W270"), 2);
  v2.servo(2)->set_reg(Reg::goal_position, 0xAA);
  auto bad_crc = instruction(Protocol::v2, kBroadcastId, inst::kSyncRead, hex("74 00 04 00 01 02"));
  bad_crc.back() ^= 0x01;
  EXPECT_TRUE(send(v2, bad_crc).empty()) << "a packet with a bad CRC is not answered";
  const auto s2 =
      send(v2, instruction(Protocol::v2, kBroadcastId, inst::kSyncRead, hex("74 00 04 00 01 02")));
  ASSERT_EQ(s2.size(), 2u);
  EXPECT_EQ(get_le(decode(Protocol::v2, s2[1]).params.data(), 4), 0xAAu);
  EXPECT_GE(v2.stats().bad_packets, 1u);
}

TEST(DxlEmulator, ServoModelReachesTheGoalAndIsBackDrivenAboveItsTorqueLimit) {
  BusEmulator bus(Protocol::v1);
  EmulatedServo& s = bus.add(*find_model("RX-64"), 1);
  s.set_reg(Reg::torque_enable, 1);
  s.set_reg(Reg::goal_position, 512 + 200);  // 200 ticks = 1.02 rad
  bus.advance(0.05);
  EXPECT_GT(s.horn_angle_rad(), 0.05);
  EXPECT_LT(s.horn_angle_rad(), 1.0) << "64 rpm no-load: not there after 50 ms";
  bus.advance(1.0);
  EXPECT_NEAR(s.horn_angle_rad(), 200 * 300.0 / 1023 * M_PI / 180, 0.01);
  // Hold against 2 N m with a limit of 50 % (2.65 N m): it holds, and says it pushes.
  s.set_reg(Reg::torque_limit, 512);
  s.set_external_torque(-2.0);
  bus.advance(1.0);
  const double held = s.horn_angle_rad();
  EXPECT_NEAR(held, 1.02, 0.1);
  std::array<std::uint8_t, 2> load{};
  EXPECT_EQ(s.read(40, load), 0);
  EXPECT_NEAR(decode_signed(get_u16(load.data()), SignEncoding::direction_bit10, 2), 2.0 / 5.3 * 1023, 10);
  // 4 N m is above the limit: the horn gives way (and the load saturates at the limit).
  s.set_external_torque(-4.0);
  bus.advance(0.3);
  EXPECT_LT(s.horn_angle_rad(), held - 0.2);
  EXPECT_EQ(s.read(40, load), 0);
  EXPECT_EQ(decode_signed(get_u16(load.data()), SignEncoding::direction_bit10, 2), 512);
  // Torque off: limp.
  s.set_reg(Reg::torque_enable, 0);
  s.set_external_torque(0.5);
  const double before = s.horn_angle_rad();
  bus.advance(0.1);
  EXPECT_GT(s.horn_angle_rad(), before + 0.05);
}

TEST(DxlEmulator, FaultsSilenceDropCorruptAndErrorBits) {
  BusEmulator bus(Protocol::v1);
  EmulatedServo& s = bus.add(*find_model("RX-64"), 1);
  const auto ping = instruction(Protocol::v1, 1, inst::kPing, {});
  s.faults().drop_replies = 1;
  EXPECT_TRUE(send(bus, ping).empty());
  EXPECT_EQ(send(bus, ping).size(), 1u) << "only the next one is dropped";
  s.faults().corrupt_replies = 1;
  auto r = send(bus, ping);
  ASSERT_EQ(r.size(), 1u);
  PacketDecoder d(Protocol::v1, PacketDecoder::Expect::status);
  d.push(r[0].bytes);
  DecodedPacket p;
  EXPECT_FALSE(d.next(p)) << "the corrupted reply fails its checksum";
  EXPECT_EQ(d.stats().bad_checksum, 1u);
  s.faults().error_bits = err1::kOverload;
  r = send(bus, ping);
  EXPECT_EQ(decode(Protocol::v1, r.at(0)).code, err1::kOverload);
  s.set_reg(Reg::torque_enable, 1);
  bus.advance(0.01);
  EXPECT_EQ(s.reg(Reg::torque_limit), 0u) << "alarm shutdown (overload is in its default 36)";
  s.faults() = {};
  s.faults().silent = true;
  EXPECT_TRUE(send(bus, ping).empty());
  EXPECT_EQ(bus.stats().dropped, 1u);
  EXPECT_EQ(bus.stats().corrupted, 1u);

  BusEmulator v2(Protocol::v2);
  EmulatedServo& x = v2.add(*find_model("XM540-W270"), 1);
  x.faults().error_bits = hwerr::kOverheating;
  r = send(v2, instruction(Protocol::v2, 1, inst::kRead, {70, 0, 1, 0}));
  const DecodedPacket q = decode(Protocol::v2, r.at(0));
  EXPECT_EQ(q.code, err2::kAlert);
  EXPECT_EQ(q.params[0], hwerr::kOverheating) << "Hardware Error Status names the fault";
}

TEST(DxlEmulator, NoiseOnTheLineIsSurvived) {
  BusEmulator bus(Protocol::v2);
  bus.add(*find_model("XM540-W270"), 1);
  std::vector<std::uint8_t> noise(1 << 20);
  std::uint32_t x = 12345;
  for (auto& b : noise) b = static_cast<std::uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
  std::vector<Reply> replies;
  for (std::size_t at = 0; at < noise.size(); at += 300)
    bus.receive({noise.data() + at, std::min<std::size_t>(300, noise.size() - at)}, replies);
  replies.clear();
  std::vector<std::uint8_t> quiet(16, 0);
  bus.receive(quiet, replies);
  EXPECT_EQ(send(bus, hex("FF FF FD 00 01 03 00 01 19 4E")).size(), 1u)
      << "still answers after 1 MB of noise";
}

}  // namespace
}  // namespace cocarry::hw::dxl::emu
