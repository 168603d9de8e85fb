// bench_hw: one control cycle of both arms (14 servos on one bus at 1 Mbps: each arm's
// sync write, then each arm's read) through DynamixelArm, against the emulator on a pty
// that paces its answers at the baud rate. Per servo family: bytes on the wire, the wire
// time those bytes take (10 bits a byte), the wall time of the cycle over the pty, and
// the driver thread's CPU time (user + system: encoding, decoding, conversions and its
// system calls; the emulator runs in its own thread). Then the same cycle on an
// in-process loopback link, where nothing waits: the driver's and the emulator's CPU.
//
//   build/bin/bench_hw [cycles=400]
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "hw/dynamixel/arm_servos.hpp"
#include "hw/dynamixel/emulator/bus_emulator.hpp"
#include "hw/dynamixel/emulator/pty_bus.hpp"
#include "tests/hw/dxl_test_arm.hpp"

using namespace cocarry;
using namespace cocarry::hw::dxl;

namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The emulator called in-process: write() hands the bytes over, read_some() returns the
// replies at once. Nothing waits, so only computation is timed.
class LoopbackLink final : public ByteLink {
 public:
  explicit LoopbackLink(emu::BusEmulator& e) : emulator_(e) {}
  bool write(std::span<const std::uint8_t> bytes) override {
    replies_.clear();
    emulator_.receive(bytes, replies_);
    for (const emu::Reply& r : replies_) pending_.insert(pending_.end(), r.bytes.begin(), r.bytes.end());
    return true;
  }
  long read_some(std::span<std::uint8_t> out, SteadyTime) override {
    const std::size_t n = std::min(out.size(), pending_.size());
    std::copy_n(pending_.begin(), n, out.begin());
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<long>(n));
    return static_cast<long>(n);
  }
  void drop_input() override { pending_.clear(); }

 private:
  emu::BusEmulator& emulator_;
  std::vector<emu::Reply> replies_;
  std::deque<std::uint8_t> pending_;
};

struct Family {
  const char* label;
  Protocol protocol;
  const char* strong;
  const char* light;
};

struct Result {
  double wakes = 0;
  double bytes = 0, wire_us = 0, wall_us = 0, wall_p99_us = 0, cpu_us = 0, loop_cpu_us = 0;
  std::uint64_t errors = 0, retries = 0;
};

std::array<DynamixelArmParams, 2> arms(const Family& f) {
  std::array<DynamixelArmParams, 2> a{testing::example_arm("left", 1, f.strong, f.light),
                                      testing::example_arm("right", 11, f.strong, f.light)};
  for (auto& arm : a)
    for (auto& j : arm.joints)
      if (f.protocol == Protocol::v2) j.servos = 1;
  return a;
}

struct Run {
  std::vector<double> wall_s;  // per cycle
  double cpu_s = 0;            // the thread's CPU over the cycles
  std::uint64_t errors = 0, wakes = 0, bytes = 0, retries = 0;
  char first_error[400] = {};
};

// Starts both arms on `bus`, then runs `cycles` cycles; counts only the cycles.
Run run(DynamixelBus& bus, const std::array<DynamixelArmParams, 2>& params, int cycles) {
  DynamixelArm left(bus, params[0]), right(bus, params[1]);
  if (!left.start() || !right.start()) {
    std::fprintf(stderr, "bench_hw: start failed: %s%s\n", left.last_error(), right.last_error());
    std::exit(1);
  }
  ArmServoCommand cmd;
  cmd.torque_limit_nm.fill(3.0);
  ArmJointState ls, rs;
  Run r;
  r.wall_s.reserve(static_cast<std::size_t>(cycles));
  const BusStats before = bus.stats();
  for (int c = 0; c < cycles; ++c) {
    for (int j = 0; j < kArmDof; ++j)
      cmd.goal_rad[j] = params[0].joints[j].offset + 0.2 * std::sin(0.01 * c + j);
    const double t0 = now_s(), c0 = thread_cpu_s();
    r.errors += left.write(cmd) != DeviceStatus::ok;
    r.errors += right.write(cmd) != DeviceStatus::ok;
    r.errors += left.read(ls) != DeviceStatus::ok;
    r.errors += right.read(rs) != DeviceStatus::ok;
    if (r.errors && !r.first_error[0])  // say what failed first
      std::snprintf(r.first_error, sizeof r.first_error, "%s %s", left.last_error(), right.last_error());
    r.cpu_s += thread_cpu_s() - c0;
    r.wall_s.push_back(now_s() - t0);
  }
  const BusStats& after = bus.stats();
  r.wakes = after.link_reads - before.link_reads;
  r.retries = after.retries - before.retries;
  r.bytes = (after.bytes_written + after.bytes_read) - (before.bytes_written + before.bytes_read);
  return r;
}

Result measure(const Family& f, int cycles) {
  Result r;
  const auto params = arms(f);
  {
    emu::BusEmulator emulator(f.protocol);
    for (const auto& a : params) testing::add_arm(emulator, a);
    emu::PtyBus pty(emulator, {.baud = 1'000'000});
    SerialPort port({.device = pty.device(), .baud = 1'000'000});
    DynamixelBus bus(port, {.protocol = f.protocol, .baud = 1'000'000});
    (void)run(bus, params, 20);  // warm-up
    Run run_pty = run(bus, params, cycles);
    std::vector<double>& wall = run_pty.wall_s;
    std::sort(wall.begin(), wall.end());
    double sum = 0;
    for (double w : wall) sum += w;
    r.wall_us = 1e6 * sum / static_cast<double>(wall.size());
    r.wall_p99_us = 1e6 * wall[static_cast<std::size_t>(0.99 * static_cast<double>(wall.size() - 1))];
    r.cpu_us = 1e6 * run_pty.cpu_s / cycles;
    r.wakes = static_cast<double>(run_pty.wakes) / cycles;
    r.bytes = static_cast<double>(run_pty.bytes) / cycles;
    r.wire_us = r.bytes * 10.0;  // 1 Mbps, 10 bits a byte
    r.errors = run_pty.errors;
    r.retries = run_pty.retries;
    if (run_pty.errors) std::fprintf(stderr, "bench_hw: %s over the pty: %s\n", f.label, run_pty.first_error);
  }
  {
    emu::BusEmulator emulator(f.protocol);
    for (const auto& a : params) testing::add_arm(emulator, a);
    LoopbackLink link(emulator);
    DynamixelBus bus(link, {.protocol = f.protocol, .baud = 1'000'000});
    const Run loop = run(bus, params, cycles);
    r.loop_cpu_us = 1e6 * loop.cpu_s / cycles;
    if (loop.errors) std::fprintf(stderr, "bench_hw: %s on the loopback: %s\n", f.label, loop.first_error);
    r.errors += loop.errors;
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && (std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0)) {
    std::printf(
        "usage: bench_hw [CYCLES]\n\n"
        "Both arms' Dynamixel cycle (14 servos, one bus, 1 Mbps) through DynamixelArm and the pty\n"
        "emulator, per servo family, against the 5 ms goal.\n\n"
        "options:\n"
        "  CYCLES  control cycles per family (default 400, at least 10)\n"
        "  --help  show this help\n");
    return 0;
  }
  if (argc > 2 || (argc == 2 && std::atoi(argv[1]) <= 0)) {
    std::fprintf(stderr, "bench_hw: expected a number of cycles, got '%s' (try --help)\n", argv[argc - 1]);
    return 2;
  }
  const int cycles = argc > 1 ? std::max(10, std::atoi(argv[1])) : 400;
  const Family families[] = {
      {"1.0 EX-106+/RX-64, READ each", Protocol::v1, "EX-106+", "RX-64"},
      {"1.0 MX-64, BULK_READ", Protocol::v1, "MX-64", "MX-64"},
      {"2.0 XM540-W270, SYNC_READ", Protocol::v2, "XM540-W270", "XM540-W270"},
  };
  std::printf("bench_hw: both arms, 14 servos on one bus at 1 Mbps, %d cycles (write both, read both)\n",
              cycles);
  std::printf("%-30s %8s %9s %10s %10s %9s %7s %12s %7s %7s %9s %8s\n", "servos / read", "bytes", "wire us",
              "pty us", "pty p99 us", "cpu us", "wakes", "loopback us", "retries", "errors", "wire/5ms",
              "pty/5ms");
  for (const Family& f : families) {
    const Result r = measure(f, cycles);
    std::printf("%-30s %8.0f %9.0f %10.0f %10.0f %9.1f %7.1f %12.1f %7llu %7llu %9.2f %8.2f\n", f.label,
                r.bytes, r.wire_us, r.wall_us, r.wall_p99_us, r.cpu_us, r.wakes, r.loop_cpu_us,
                static_cast<unsigned long long>(r.retries), static_cast<unsigned long long>(r.errors),
                r.wire_us / 5000.0, r.wall_us / 5000.0);
  }
  std::printf(
      "wire us: the bytes' time at 1 Mbps (return delay 0); pty us: the cycle's wall time through the pty "
      "emulator (pacing, scheduling); cpu us: the driver thread's CPU per cycle (user + system); wakes: "
      "reads that returned bytes per cycle; x/5ms: against issue 21's goal of both arms in 5 ms; loopback "
      "us: driver + emulator CPU per cycle in one thread, "
      "nothing waiting\n");
  return 0;
}
