// Control tables as data (addresses against the e-manual's tables) and the unit
// conversions of one joint's servo.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "hw/dynamixel/control_table.hpp"
#include "hw/dynamixel/joint_servo.hpp"

namespace cocarry::hw::dxl {
namespace {

TEST(DxlControlTable, KnowsTheFourModelsByNameAndNumber) {
  for (const char* name : {"RX-28", "RX-64", "EX-106+", "XM540-W270"}) {
    const ModelSpec* m = find_model(name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_EQ(find_model(m->model_number), m);
  }
  EXPECT_EQ(find_model("RX-10"), nullptr);
  EXPECT_EQ(find_model(std::uint16_t{9999}), nullptr);
  EXPECT_EQ(find_model("RX-64")->model_number, 64);
  EXPECT_EQ(find_model("EX-106+")->model_number, 107);
  EXPECT_EQ(find_model("XM540-W270")->model_number, 1120);
}

TEST(DxlControlTable, AddressesAreTheManuals) {
  const ModelSpec& rx = *find_model("RX-64");
  EXPECT_EQ(rx.at(Reg::torque_enable).address, 24);
  EXPECT_EQ(rx.at(Reg::goal_position).address, 30);
  EXPECT_EQ(rx.at(Reg::moving_speed).address, 32);
  EXPECT_EQ(rx.at(Reg::torque_limit).address, 34);
  EXPECT_EQ(rx.at(Reg::present_position).address, 36);
  EXPECT_EQ(rx.at(Reg::present_load).address, 40);
  EXPECT_EQ(rx.at(Reg::present_temperature).address, 43);  // the manual's READ example
  const ModelSpec& xm = *find_model("XM540-W270");
  EXPECT_EQ(xm.at(Reg::torque_enable).address, 64);
  EXPECT_EQ(xm.at(Reg::torque_limit).address, 102);  // Goal Current
  EXPECT_EQ(xm.at(Reg::goal_position).address, 116);
  EXPECT_EQ(xm.at(Reg::goal_position).size, 4);
  EXPECT_EQ(xm.at(Reg::present_position).address, 132);  // the manual's READ example
  EXPECT_EQ(xm.find(Reg::drive_mode)->address, 10);
  EXPECT_EQ(find_model("EX-106+")->find(Reg::drive_mode)->address, 10);
  EXPECT_EQ(rx.find(Reg::drive_mode), nullptr) << "reserved on the RX";
  EXPECT_EQ(rx.find(Reg::hardware_error_status), nullptr);
  try {
    (void)rx.at(Reg::operating_mode);
    FAIL() << "RX-64 has no operating mode";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("RX-64"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("operating_mode"), std::string::npos);
  }
}

TEST(DxlControlTable, RegistersFitTheTableAndDoNotOverlap) {
  for (const ModelSpec& m : known_models()) {
    for (const RegisterSpec& a : m.registers) {
      EXPECT_LE(a.address + a.size, m.table_size) << m.name << " " << to_string(a.reg);
      EXPECT_TRUE(a.size == 1 || a.size == 2 || a.size == 4) << m.name << " " << to_string(a.reg);
      for (const RegisterSpec& b : m.registers) {
        if (&a == &b) continue;
        EXPECT_NE(a.reg, b.reg) << m.name << " lists " << to_string(a.reg) << " twice";
        const bool overlap = a.address < b.address + b.size && b.address < a.address + a.size;
        EXPECT_FALSE(overlap) << m.name << ": " << to_string(a.reg) << " and " << to_string(b.reg);
      }
    }
  }
}

TEST(DxlControlTable, SignedEncodings) {
  EXPECT_EQ(decode_signed(0x400 | 100, SignEncoding::direction_bit10, 2), -100);
  EXPECT_EQ(decode_signed(100, SignEncoding::direction_bit10, 2), 100);
  EXPECT_EQ(encode_signed(-100, SignEncoding::direction_bit10, 2), 0x400u | 100u);
  EXPECT_EQ(encode_signed(-5000, SignEncoding::direction_bit10, 2), 0x400u | 0x3FFu) << "saturates";
  EXPECT_EQ(decode_signed(0xFFFF, SignEncoding::twos_complement, 2), -1);
  EXPECT_EQ(decode_signed(0xFFFFFFFF, SignEncoding::twos_complement, 4), -1);
  EXPECT_EQ(encode_signed(-2, SignEncoding::twos_complement, 2), 0xFFFEu);
  for (int v : {-32768, -1, 0, 1, 32767})
    EXPECT_EQ(
        decode_signed(encode_signed(v, SignEncoding::twos_complement, 2), SignEncoding::twos_complement, 2),
        v);
}

JointServoConfig config(const char* model, double sign = 1, double offset = 0, double ratio = 1) {
  return {.joint = "l_elbow",
          .model = find_model(model),
          .id = 4,
          .sign = sign,
          .offset = offset,
          .ratio = ratio};
}

TEST(DxlJointServo, TorqueLimitUnitsFollowTheStallTorque) {
  const JointServo s(config("RX-64"));
  EXPECT_DOUBLE_EQ(s.max_effort(), 5.3);
  EXPECT_EQ(s.torque_limit_units(5.3), 1023u);
  EXPECT_EQ(s.torque_limit_units(100.0), 1023u) << "capped";
  EXPECT_EQ(s.torque_limit_units(0.0), 0u);
  EXPECT_EQ(s.torque_limit_units(2.65), 512u);
  EXPECT_NEAR(s.torque_limit_effort(512), 2.65, 0.01);
  // Geared 3:1 and doubled (EX-106+ pair): three times the torque, twice over.
  JointServoConfig c = config("EX-106+", 1, 0, 3);
  c.servos = 2;
  const JointServo geared(c);
  EXPECT_NEAR(geared.max_effort(), 10.9 * 3 * 2, 1e-9);
  // X series: Goal Current units over the stall current.
  const JointServo x(config("XM540-W270"));
  EXPECT_NEAR(x.torque_limit_effort(1000), 1000 * 0.00269 / 4.4 * 10.6, 1e-9);
  EXPECT_EQ(x.torque_limit_units(100.0), 1636u) << "capped at the stall current, 4.4 A / 2.69 mA";
}

TEST(DxlJointServo, PresentLoadDirectionBitGivesTheEffortsSign) {
  const JointServo s(config("RX-64"));
  EXPECT_NEAR(s.joint_effort(decode_signed(1023, SignEncoding::direction_bit10, 2)), 5.3, 1e-9);
  EXPECT_NEAR(s.joint_effort(decode_signed(0x400 | 1023, SignEncoding::direction_bit10, 2)), -5.3, 1e-9);
  const JointServo mirrored(config("RX-64", -1));
  EXPECT_NEAR(mirrored.joint_effort(512), -5.3 * 512 / 1023, 1e-9);
  for (double e : {-4.0, -1.0, 0.0, 0.5, 5.0}) EXPECT_NEAR(s.joint_effort(s.load_units(e)), e, 5.3 / 1023);
}

TEST(DxlJointServo, PositionsRoundTripAndClampAtTheServosRange) {
  const JointServo s(config("RX-28", -1, 0.3, 1));
  EXPECT_EQ(s.position_ticks(0.3), 512);
  for (double q : {-1.5, -0.2, 0.3, 1.0, 2.5})
    EXPECT_NEAR(s.joint_position(s.position_ticks(q)), q, 300.0 / 1023 * M_PI / 180);
  EXPECT_EQ(s.position_ticks(100.0), 0) << "sign -1: far positive is tick 0";
  EXPECT_EQ(s.position_ticks(-100.0), 1023);
  EXPECT_NEAR(s.max_position() - s.min_position(), 300 * M_PI / 180, 1e-9);
  const JointServo ex(config("EX-106+"));
  EXPECT_NEAR(ex.max_position() - ex.min_position(), 250.92 * M_PI / 180, 1e-9);
  EXPECT_NEAR(s.joint_velocity(s.speed_units(1.0)), 1.0, 0.02);
  EXPECT_NEAR(s.joint_velocity(100), -100 * 0.111 * 2 * M_PI / 60, 1e-9);
}

TEST(DxlJointServo, BadConfigurationNamesTheJoint) {
  for (JointServoConfig c : {config("nope"), config("RX-64", 0.5), config("RX-64", 1, 0, 0)}) {
    try {
      JointServo s(c);
      FAIL() << "accepted a bad servo configuration";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("l_elbow"), std::string::npos) << e.what();
    }
  }
  JointServoConfig c = config("RX-64");
  c.id = 0xFE;
  EXPECT_THROW(JointServo{c}, std::invalid_argument);
}

}  // namespace
}  // namespace cocarry::hw::dxl
