#pragma once
// Packets as byte vectors for the Dynamixel tests: "FF FF 01 ..." text and built packets.
#include <gtest/gtest.h>

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "hw/dynamixel/protocol.hpp"

namespace cocarry::testing {

inline std::vector<std::uint8_t> hex(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::uint8_t> out;
  std::string byte;
  while (in >> byte) out.push_back(static_cast<std::uint8_t>(std::stoul(byte, nullptr, 16)));
  return out;
}

inline std::vector<std::uint8_t> instruction(hw::dxl::Protocol protocol, std::uint8_t id, std::uint8_t inst,
                                             const std::vector<std::uint8_t>& params) {
  hw::dxl::Packet p;
  EXPECT_TRUE(hw::dxl::encode_instruction(protocol, id, inst, params, p));
  return {p.bytes.begin(), p.bytes.begin() + static_cast<long>(p.size)};
}

}  // namespace cocarry::testing
