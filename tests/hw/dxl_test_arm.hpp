#pragma once
// An example arm for the tests and bench_hw: Cosero-like joints (names from the URDF) on
// Protocol 1.0 servos, the strong joints on EX-106+ pairs. It is an example wiring, not
// Cosero's documented build; the offsets put each servo's centre tick mid-range.
#include <array>
#include <string>

#include "hw/dynamixel/arm_servos.hpp"
#include "hw/dynamixel/emulator/bus_emulator.hpp"

namespace cocarry::testing {

inline hw::dxl::DynamixelArmParams example_arm(const std::string& side, std::uint8_t first_id,
                                               const char* strong = "EX-106+", const char* light = "RX-64") {
  using hw::dxl::find_model;
  struct J {
    const char* name;
    const char* model;
    double offset;
    int servos;
  };
  const std::array<J, kArmDof> joints{{{"shoulder_pitch", strong, -0.9, 2},
                                       {"shoulder_roll", strong, 0.85, 2},
                                       {"shoulder_yaw", strong, 0.0, 1},
                                       {"elbow", strong, -1.2, 2},
                                       {"wrist_yaw", light, 0.0, 1},
                                       {"wrist_pitch", light, 0.0, 1},
                                       {"wrist_roll", light, 0.0, 1}}};
  hw::dxl::DynamixelArmParams p;
  p.name = side + "_arm";
  for (std::size_t i = 0; i < joints.size(); ++i) {
    p.joints[i] = {
        .joint = side.substr(0, 1) + "_" + joints[i].name,
        .model = find_model(joints[i].model),
        .id = static_cast<std::uint8_t>(first_id + i),
        .offset = joints[i].offset,
        .servos = find_model(joints[i].model)->name == std::string("EX-106+") ? joints[i].servos : 1};
  }
  return p;
}

// The arm's servos on an emulated bus.
inline void add_arm(hw::dxl::emu::BusEmulator& bus, const hw::dxl::DynamixelArmParams& arm) {
  for (const auto& j : arm.joints) bus.add(*j.model, j.id);
}

}  // namespace cocarry::testing
