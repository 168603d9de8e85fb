// The driver against the emulator over a pseudo-terminal, through the same SerialPort a
// real adapter uses: the bus's transactions, its retry and counters, the wire's timing,
// and DynamixelArm on a 7-servo arm (Protocol 1.0 one by one, 1.0 BULK_READ on MX,
// 2.0 SYNC_READ on X), its conversions and its faults.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <thread>

#include "hw/dynamixel/arm_servos.hpp"
#include "hw/dynamixel/bus.hpp"
#include "hw/dynamixel/byte_link.hpp"
#include "hw/dynamixel/emulator/bus_emulator.hpp"
#include "hw/dynamixel/emulator/device_backed_arm.hpp"
#include "hw/dynamixel/emulator/pty_bus.hpp"
#include "tests/hw/dxl_test_arm.hpp"

namespace cocarry::hw::dxl {
namespace {

using emu::BusEmulator;
using emu::EmulatedServo;
using emu::PtyBus;

// The tests' bus waits longer than a robot's (8 ms): the emulator's thread runs at the
// test's priority on a shared machine, where a niced thread can wait tens of
// milliseconds for a core; a real servo's answer does not wait for a scheduler.
constexpr BusParams kTestBus{.timeout_s = 0.1};

// An emulated bus on a pty with the driver's bus on top.
struct Rig {
  Rig(Protocol protocol, unsigned baud = 1'000'000, BusParams bus_params = kTestBus)
      : emulator(protocol),
        pty(emulator, {.baud = baud}),
        port({.device = pty.device(), .baud = baud}),
        bus(port, with(bus_params, protocol, baud)) {}
  static BusParams with(BusParams p, Protocol protocol, unsigned baud) {
    p.protocol = protocol;
    p.baud = baud;
    return p;
  }
  template <class F>
  auto servo(std::uint8_t id, F&& f) {
    return pty.with_emulator([&](BusEmulator& e) { return f(*e.servo(id)); });
  }
  BusEmulator emulator;
  PtyBus pty;
  SerialPort port;
  DynamixelBus bus;
};

TEST(DxlPty, PingReadWriteOverTheSerialPort) {
  Rig rig(Protocol::v1);
  rig.pty.with_emulator(
      [](BusEmulator& e) { e.add(*find_model("RX-64"), 7).set_reg(Reg::return_delay_time, 0); });
  EXPECT_TRUE(rig.bus.ping(7).ok());
  std::array<std::uint8_t, 2> model{};
  ASSERT_TRUE(rig.bus.read(7, 0, model).ok());
  EXPECT_EQ(get_u16(model.data()), 64u);
  EXPECT_TRUE(rig.bus.write(7, 25, std::array<std::uint8_t, 1>{1}).ok());
  EXPECT_EQ(rig.servo(7, [](EmulatedServo& s) { return s.reg(Reg::led); }), 1u);
  const TxStatus missing = rig.bus.ping(8);
  EXPECT_EQ(missing.result, TxResult::timeout);
  EXPECT_EQ(rig.bus.stats().retries, 1u) << "one retry, then give up";
  EXPECT_EQ(rig.bus.stats().timeouts, 2u);
}

TEST(DxlPty, ARefusedWriteReportsTheServosErrorBit) {
  Rig rig(Protocol::v1);
  rig.pty.with_emulator([](BusEmulator& e) { e.add(*find_model("RX-64"), 1); });
  const TxStatus st = rig.bus.write(1, 36, std::array<std::uint8_t, 2>{0, 0});  // present position
  EXPECT_EQ(st.result, TxResult::servo_error);
  EXPECT_EQ(st.error, err1::kRange);
  EXPECT_EQ(rig.bus.stats().retries, 0u) << "a refusal is not repeated";
}

TEST(DxlPty, ACorruptAnswerIsRepeatedOnceAndCounted) {
  Rig rig(Protocol::v2);
  rig.pty.with_emulator(
      [](BusEmulator& e) { e.add(*find_model("XM540-W270"), 1).faults().corrupt_replies = 1; });
  std::uint16_t model = 0;
  ASSERT_TRUE(rig.bus.ping(1, &model).ok());
  EXPECT_EQ(model, 1120u);
  EXPECT_EQ(rig.bus.stats().corrupt, 1u);
  EXPECT_EQ(rig.bus.stats().retries, 1u);
  // The corrupt answer is seen as such once its bytes are in, not after the timeout.
  Rig slow(Protocol::v2, 1'000'000, {.timeout_s = 0.5});
  slow.pty.with_emulator(
      [](BusEmulator& e) { e.add(*find_model("XM540-W270"), 1).faults().corrupt_replies = 1; });
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(slow.bus.ping(1).ok());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(250));
}

TEST(DxlPty, AnswerTimeFollowsTheBaudRateAndTheReturnDelay) {
  // 57600 bps: a 1.0 READ of 20 bytes is 8 bytes out, 26 back = 5.9 ms on the wire.
  Rig rig(Protocol::v1, 57600, {.timeout_s = 0.1});
  rig.pty.with_emulator(
      [](BusEmulator& e) { e.add(*find_model("RX-28"), 1).set_reg(Reg::return_delay_time, 0); });
  std::array<std::uint8_t, 20> out{};
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(rig.bus.read(1, 0, out).ok());
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(took, 34 * 10.0 / 57600 * 0.95);
  EXPECT_LT(took, 0.1);
  // The return delay (254 x 2 us) adds to it.
  rig.servo(1, [](EmulatedServo& s) { s.set_reg(Reg::return_delay_time, 254); });
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(rig.bus.read(1, 0, out).ok());
  const double took2 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  EXPECT_GT(took2, 34 * 10.0 / 57600 + 508e-6 * 0.95);
}

TEST(DxlPty, SyncReadAndBulkReadCollectEveryServoAndRetryTheSilentOne) {
  Rig v2(Protocol::v2);
  const std::array<std::uint8_t, 3> ids{1, 2, 3};
  v2.pty.with_emulator([&](BusEmulator& e) {
    for (std::uint8_t id : ids) e.add(*find_model("XM540-W270"), id).set_reg(Reg::goal_position, 100u * id);
    e.servo(2)->faults().drop_replies = 1;  // its answer to the SYNC_READ is lost
  });
  std::array<std::uint8_t, 12> out{};
  std::array<TxStatus, 3> st{};
  EXPECT_EQ(v2.bus.sync_read(116, 4, ids, out, st), 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(get_le(out.data() + 4 * i, 4), 100u * (i + 1)) << i;
  EXPECT_EQ(v2.bus.stats().retries, 1u) << "servo 2 asked again with READ";

  Rig v1(Protocol::v1);
  v1.pty.with_emulator([&](BusEmulator& e) {
    for (std::uint8_t id : ids) e.add(*find_model("MX-64"), id).set_reg(Reg::goal_position, 1000u + id);
  });
  const std::array<BulkReadItem, 3> items{{{3, 30, 2}, {1, 30, 2}, {2, 30, 2}}};
  std::array<std::uint8_t, 6> got{};
  EXPECT_EQ(v1.bus.bulk_read(items, got, st), 3);
  EXPECT_EQ(get_u16(got.data()), 1003u);
  EXPECT_EQ(get_u16(got.data() + 2), 1001u);
  EXPECT_EQ(get_u16(got.data() + 4), 1002u);
  v1.pty.with_emulator([](BusEmulator& e) { e.servo(1)->faults().silent = true; });
  EXPECT_EQ(v1.bus.bulk_read(items, got, st), 2);
  EXPECT_EQ(st[1].result, TxResult::timeout);
  EXPECT_TRUE(st[0].ok());
  EXPECT_TRUE(st[2].ok()) << "the servo after the silent one is still heard";
}

TEST(DxlPty, NoiseFromTheLineDoesNotBreakTheBus) {
  Rig rig(Protocol::v1, 1'000'000, {.timeout_s = 0.02});
  rig.pty.with_emulator([](BusEmulator& e) { e.add(*find_model("RX-64"), 1); });
  // A babbling device: 1 MB of noise arrives while the driver pings.
  std::atomic<bool> done{false};
  std::thread babble([&] {
    std::vector<std::uint8_t> noise(1 << 20);
    std::uint32_t x = 99;
    for (auto& b : noise) b = static_cast<std::uint8_t>((x = x * 1664525u + 1013904223u) >> 24);
    rig.pty.inject(noise);
    done = true;
  });
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  int pings = 0;
  while (!done && std::chrono::steady_clock::now() < give_up) {
    (void)rig.bus.ping(1);
    ++pings;
  }
  babble.join();
  ASSERT_TRUE(done) << "the noise was not taken in 30 s";
  // Most of it is flushed unread before each PING (drop_input); what was read went
  // through the decoder.
  EXPECT_GT(rig.bus.stats().bytes_read, 10'000u);
  EXPECT_GT(pings, 0);
  EXPECT_TRUE(rig.bus.ping(1).ok()) << "answers once the line is quiet";
}

// ---- the arm ----

struct ArmRig {
  explicit ArmRig(DynamixelArmParams params, Protocol protocol = Protocol::v1)
      : rig(protocol), arm_params(std::move(params)) {
    rig.pty.with_emulator([&](BusEmulator& e) { testing::add_arm(e, arm_params); });
    arm.emplace(rig.bus, arm_params);
  }
  Rig rig;
  DynamixelArmParams arm_params;
  std::optional<DynamixelArm> arm;
};

DynamixelArmParams x_arm() {
  DynamixelArmParams p = testing::example_arm("left", 1);
  for (auto& j : p.joints) j.model = find_model("XM540-W270"), j.servos = 1;
  return p;
}

TEST(DxlArm, StartConfiguresTheServosAndTurnsTheirTorqueOn) {
  ArmRig r(testing::example_arm("left", 1));
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  EXPECT_EQ(r.arm->read_method(), DynamixelArm::ReadMethod::one_by_one) << "the RX and EX have no BULK_READ";
  for (std::uint8_t id = 1; id <= 7; ++id) {
    EXPECT_EQ(r.rig.servo(id, [](EmulatedServo& s) { return s.reg(Reg::torque_enable); }), 1u) << int(id);
    EXPECT_EQ(r.rig.servo(id, [](EmulatedServo& s) { return s.reg(Reg::return_delay_time); }), 0u) << int(id);
  }
  ASSERT_TRUE(r.arm->stop());
  EXPECT_EQ(r.rig.servo(4, [](EmulatedServo& s) { return s.reg(Reg::torque_enable); }), 0u);
}

TEST(DxlArm, StartNamesAMissingServoAndAWrongModel) {
  DynamixelArmParams p = testing::example_arm("left", 1);
  {
    ArmRig r(p);
    r.rig.pty.with_emulator([](BusEmulator& e) { e.servo(5)->faults().silent = true; });
    EXPECT_FALSE(r.arm->start());
    EXPECT_NE(std::string(r.arm->last_error()).find("l_wrist_yaw"), std::string::npos) << r.arm->last_error();
  }
  DynamixelArmParams wrong = p;
  wrong.joints[6].model = find_model("RX-28");
  Rig rig(Protocol::v1);
  rig.pty.with_emulator([&](BusEmulator& e) { testing::add_arm(e, p); });
  DynamixelArm arm(rig.bus, wrong);
  EXPECT_FALSE(arm.start());
  EXPECT_NE(std::string(arm.last_error()).find("configured RX-28 (28), found RX-64 (64)"), std::string::npos)
      << arm.last_error();
}

TEST(DxlArm, GoalsAndTorqueLimitsArriveInTheRegistersAndTheArmGetsThere) {
  DynamixelArmParams params = testing::example_arm("left", 1);
  params.moving_speed_rad_s = 3.0;
  ArmRig r(params);
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  const auto speed_units = static_cast<std::uint32_t>(std::lround(3.0 / (0.111 * 2 * M_PI / 60)));  // 258
  EXPECT_EQ(r.rig.servo(7, [](EmulatedServo& s) { return s.reg(Reg::moving_speed); }), speed_units)
      << "the speed cap, written once at start";
  {
    const std::uint64_t instructions = r.rig.bus.stats().instructions;
    ASSERT_EQ(r.arm->write(ArmServoCommand{}), DeviceStatus::ok);
    EXPECT_EQ(r.rig.bus.stats().instructions, instructions + 1)
        << "1.0: goal to torque limit in one sync write";
    EXPECT_EQ(r.rig.servo(7, [](EmulatedServo& s) { return s.reg(Reg::moving_speed); }), speed_units)
        << "and the speed between them kept";
  }
  ArmServoCommand cmd;
  cmd.goal_rad = {-1.2, 1.0, 0.3, -1.0, 0.5, -0.4, 0.2};
  cmd.torque_limit_nm = {10.9, 10.9, 5.45, 21.8, 2.65, 5.3, 0.0};
  ArmJointState state;
  for (int cycle = 0; cycle < 150; ++cycle) {
    ASSERT_EQ(r.arm->write(cmd), DeviceStatus::ok) << r.arm->last_error();
    ASSERT_EQ(r.arm->read(state), DeviceStatus::ok) << r.arm->last_error();
    if (cycle == 0) {  // the registers, straight after the first sync write
      EXPECT_EQ(r.rig.servo(4, [](EmulatedServo& s) { return s.reg(Reg::torque_limit); }), 1023u);
      EXPECT_EQ(r.rig.servo(1, [](EmulatedServo& s) { return s.reg(Reg::torque_limit); }), 512u)
          << "10.9 of 21.8";
      EXPECT_EQ(r.rig.servo(6, [](EmulatedServo& s) { return s.reg(Reg::torque_limit); }), 1023u);
      EXPECT_EQ(r.rig.servo(5, [](EmulatedServo& s) { return s.reg(Reg::goal_position); }),
                static_cast<std::uint32_t>(r.arm->servo(4).position_ticks(0.5)));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(8));
  }
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(state.position_rad[j], cmd.goal_rad[j], 0.02) << "joint " << j;
  EXPECT_NEAR(state.position_rad[6], 0.0, 0.02) << "no torque: the wrist roll stays where it was";
  EXPECT_GT(state.stamp_s, 0);
  EXPECT_EQ(r.arm->counters().reads, 150u);
  EXPECT_EQ(r.arm->counters().read_errors, 0u);
}

TEST(DxlArm, PresentLoadGivesTheEffortWithItsSign) {
  ArmRig r(testing::example_arm("left", 1));
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  ArmServoCommand cmd;
  ArmJointState state;
  for (int j = 0; j < kArmDof; ++j)
    cmd.torque_limit_nm[j] = 5.0, cmd.goal_rad[j] = r.arm->servo(j).config().offset;
  cmd.torque_limit_nm[3] = 10.0;  // the pair: 5 N m on each servo
  ASSERT_EQ(r.arm->write(cmd), DeviceStatus::ok);
  // Push each servo of the elbow pair with 3 N m and wrist pitch the other way with 1 N m.
  r.rig.servo(4, [](EmulatedServo& s) { s.set_external_torque(3.0); });
  r.rig.servo(6, [](EmulatedServo& s) { s.set_external_torque(-1.0); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(r.arm->read(state), DeviceStatus::ok);
  // The servo holds against the push: its load opposes it. An EX-106+ pair's load is
  // the fraction of its stall torque, twice over at the joint.
  EXPECT_NEAR(state.effort_nm[3], -3.0 * 2, 0.3);
  EXPECT_NEAR(state.effort_nm[5], 1.0, 0.1);
  EXPECT_LT(state.position_rad[3] - cmd.goal_rad[3], 0.05);
  EXPECT_GT(state.position_rad[3] - cmd.goal_rad[3], 0.0) << "pushed a little off its goal";
}

TEST(DxlArm, ASilentServoMidRunMakesReadReturnErrorNamingIt) {
  ArmRig r(testing::example_arm("right", 11));
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  ArmJointState state;
  ASSERT_EQ(r.arm->read(state), DeviceStatus::ok);
  r.rig.servo(14, [](EmulatedServo& s) { s.faults().silent = true; });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(r.arm->read(state), DeviceStatus::error);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string error = r.arm->last_error();
  EXPECT_NE(error.find("right_arm"), std::string::npos) << error;
  EXPECT_NE(error.find("r_elbow"), std::string::npos) << error;
  EXPECT_NE(error.find("id 14"), std::string::npos) << error;
  EXPECT_NE(error.find("no status packet"), std::string::npos) << error;
  EXPECT_EQ(r.arm->counters().timeouts[3], 1u);
  // The first try and the retry each wait the timeout out, then the other servos' reads.
  EXPECT_GT(took, 2 * kTestBus.timeout_s);
  EXPECT_LT(took, 2 * kTestBus.timeout_s + 0.3);
}

TEST(DxlArm, AHardwareErrorBitMakesReadReturnErrorButACommandErrorDoesNot) {
  ArmRig r(testing::example_arm("left", 1));
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  ArmJointState state;
  r.rig.servo(2, [](EmulatedServo& s) { s.faults().error_bits = err1::kAngleLimit; });
  EXPECT_EQ(r.arm->read(state), DeviceStatus::ok);
  EXPECT_EQ(r.arm->counters().command_errors[1], 1u);
  for (std::uint8_t bit : {err1::kOverload, err1::kOverheating, err1::kInputVoltage}) {
    r.rig.servo(2, [&](EmulatedServo& s) { s.faults().error_bits = bit; });
    EXPECT_EQ(r.arm->read(state), DeviceStatus::error);
    const std::string error = r.arm->last_error();
    EXPECT_NE(error.find("l_shoulder_roll"), std::string::npos) << error;
    EXPECT_NE(error.find(describe_error(Protocol::v1, bit)), std::string::npos) << error;
  }
  r.rig.servo(2, [](EmulatedServo& s) { s.faults().error_bits = 0; });
  EXPECT_EQ(r.arm->read(state), DeviceStatus::ok) << "the fault cleared";
}

TEST(DxlArm, OneCorruptAnswerIsRetriedAndTheCycleSucceeds) {
  ArmRig r(testing::example_arm("left", 1));
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  const std::uint64_t corrupt_before = r.rig.bus.stats().corrupt;
  r.rig.servo(3, [](EmulatedServo& s) { s.faults().corrupt_replies = 1; });
  r.rig.servo(6, [](EmulatedServo& s) { s.faults().drop_replies = 1; });
  ArmJointState state;
  EXPECT_EQ(r.arm->read(state), DeviceStatus::ok) << r.arm->last_error();
  EXPECT_EQ(r.rig.bus.stats().corrupt, corrupt_before + 1);
  EXPECT_GE(r.rig.bus.stats().timeouts, 1u);
}

TEST(DxlArm, RejectsANonFiniteCommandWithoutWriting) {
  ArmRig r(testing::example_arm("left", 1));
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  const std::uint64_t written = r.rig.bus.stats().bytes_written;
  ArmServoCommand cmd;
  cmd.goal_rad[2] = std::nan("");
  EXPECT_EQ(r.arm->write(cmd), DeviceStatus::error);
  EXPECT_NE(std::string(r.arm->last_error()).find("l_shoulder_yaw"), std::string::npos);
  EXPECT_EQ(r.rig.bus.stats().bytes_written, written);
}

TEST(DxlArm, XSeriesArmUsesSyncReadAndCurrentBasedPositionMode) {
  ArmRig r(x_arm(), Protocol::v2);
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  EXPECT_EQ(r.arm->read_method(), DynamixelArm::ReadMethod::sync_read);
  EXPECT_EQ(r.rig.servo(3, [](EmulatedServo& s) { return s.reg(Reg::operating_mode); }), 5u);
  ArmServoCommand cmd;
  cmd.goal_rad = {-0.5, 0.5, 0.2, -0.8, 0.1, 0.1, 0.1};
  cmd.torque_limit_nm.fill(5.3);
  ArmJointState state;
  for (int i = 0; i < 150; ++i) {
    ASSERT_EQ(r.arm->write(cmd), DeviceStatus::ok);
    ASSERT_EQ(r.arm->read(state), DeviceStatus::ok) << r.arm->last_error();
    std::this_thread::sleep_for(std::chrono::milliseconds(8));
  }
  for (int j = 0; j < kArmDof; ++j) EXPECT_NEAR(state.position_rad[j], cmd.goal_rad[j], 0.01) << j;
  // Goal Current (102) and Goal Position (116) are 12 bytes apart: two sync writes.
  const std::uint64_t instructions = r.rig.bus.stats().instructions;
  ASSERT_EQ(r.arm->write(cmd), DeviceStatus::ok);
  EXPECT_EQ(r.rig.bus.stats().instructions, instructions + 2);
  EXPECT_NEAR(r.rig.servo(1, [](EmulatedServo& s) { return double(s.reg(Reg::torque_limit)); }), 818, 1)
      << "half the stall current";
  r.rig.servo(5, [](EmulatedServo& s) { s.faults().error_bits = hwerr::kOverload; });
  EXPECT_EQ(r.arm->read(state), DeviceStatus::error);
  EXPECT_NE(std::string(r.arm->last_error()).find("overload"), std::string::npos) << r.arm->last_error();
  EXPECT_NE(std::string(r.arm->last_error()).find("l_wrist_yaw"), std::string::npos) << r.arm->last_error();
}

TEST(DxlArm, MxArmUsesBulkRead) {
  ArmRig r(testing::example_arm("left", 1, "MX-64", "MX-64"));
  ASSERT_TRUE(r.arm->start()) << r.arm->last_error();
  EXPECT_EQ(r.arm->read_method(), DynamixelArm::ReadMethod::bulk_read);
  ArmJointState state;
  const std::uint64_t instructions = r.rig.bus.stats().instructions;
  ASSERT_EQ(r.arm->read(state), DeviceStatus::ok) << r.arm->last_error();
  EXPECT_EQ(r.rig.bus.stats().instructions, instructions + 1) << "one instruction for seven servos";
}

TEST(DxlArm, RefusesServosOfMixedLayoutsOrRepeatedIds) {
  Rig rig(Protocol::v1);
  DynamixelArmParams p = testing::example_arm("left", 1);
  p.joints[3].id = 2;
  EXPECT_THROW(DynamixelArm(rig.bus, p), std::invalid_argument);
  p = testing::example_arm("left", 1);
  p.joints[0].model = find_model("XM540-W270");
  try {
    DynamixelArm arm(rig.bus, p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("l_shoulder_pitch"), std::string::npos) << e.what();
  }
}

// A device that remembers the last command and reports a set state.
class RecordingArm final : public ArmServos {
 public:
  DeviceStatus read(ArmJointState& s) override {
    ++reads;
    s = state;
    return DeviceStatus::ok;
  }
  DeviceStatus write(const ArmServoCommand& c) override {
    ++writes;
    command = c;
    return DeviceStatus::ok;
  }
  ArmJointState state;
  ArmServoCommand command;
  int reads = 0, writes = 0;
};

TEST(DxlDeviceBackedArm, TheDriversCommandsReachTheDeviceAndItsStateComesBackQuantised) {
  const DynamixelArmParams params = testing::example_arm("left", 1);
  RecordingArm device;
  device.state.position_rad = {-0.7, 0.9, 0.1, -1.0, 0.3, -0.2, 0.05};
  device.state.velocity_rad_s = {0.1, -0.2, 0, 0, 0.5, 0, 0};
  device.state.effort_nm = {8.0, -4.0, 1.0, 0, 2.0, -1.0, 0.5};
  Rig rig(Protocol::v1);
  std::optional<emu::DeviceBackedArm> backed;
  rig.pty.with_emulator([&](BusEmulator& e) { backed.emplace(e, device, params); });
  DynamixelArm arm(rig.bus, params);
  ASSERT_TRUE(arm.start()) << arm.last_error();
  // Torque on: the servos hold where the device is (their goal was set to it).
  const ArmServoCommand held = rig.pty.with_emulator([&](BusEmulator&) { return device.command; });
  for (int j = 0; j < kArmDof; ++j)
    EXPECT_NEAR(held.goal_rad[j], device.state.position_rad[j], arm.servo(j).model().rad_per_tick) << j;
  ArmServoCommand cmd;
  cmd.goal_rad = {-0.5, 0.5, 0.2, -0.8, 0.1, 0.1, 0.1};
  cmd.torque_limit_nm = {10.0, 5.0, 2.0, 20.0, 1.0, 0.5, 0.0};
  ASSERT_EQ(arm.write(cmd), DeviceStatus::ok);
  ASSERT_TRUE(rig.pty.wait_taken(rig.bus.stats().bytes_written, std::chrono::seconds(2)));
  const ArmServoCommand got = rig.pty.with_emulator([&](BusEmulator&) { return device.command; });
  for (int j = 0; j < kArmDof; ++j) {
    EXPECT_NEAR(got.goal_rad[j], cmd.goal_rad[j], arm.servo(j).model().rad_per_tick) << j;
    EXPECT_NEAR(got.torque_limit_nm[j], cmd.torque_limit_nm[j], arm.servo(j).max_effort() / 1000) << j;
  }
  ArmJointState state;
  ASSERT_EQ(arm.read(state), DeviceStatus::ok) << arm.last_error();
  for (int j = 0; j < kArmDof; ++j) {
    EXPECT_NEAR(state.position_rad[j], device.state.position_rad[j], arm.servo(j).model().rad_per_tick) << j;
    EXPECT_NEAR(state.velocity_rad_s[j], device.state.velocity_rad_s[j], 0.007) << j;
    EXPECT_NEAR(state.effort_nm[j], device.state.effort_nm[j], arm.servo(j).max_effort() / 1000) << j;
  }
  EXPECT_EQ(backed->device_errors(), 0u);
}

}  // namespace
}  // namespace cocarry::hw::dxl
