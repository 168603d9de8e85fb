// The robot loop through the Dynamixel driver (issue 21, "in the loop"): a carry on
// parcours 1 with both arms' servos driven by DynamixelArm over a pseudo-terminal, 1 Mbps
// Protocol 1.0, the emulated servos' mechanics being the simulated arms (DeviceBackedArm);
// everything else simulated. The same harness runs the carry with the simulated arms
// directly, and the two results must agree within the scoring tolerances. Then a servo
// goes silent mid-carry: the loop must stop safely.
//
// The harness is the trial's bare loop (rig, robot, runner, the rig's per-cycle hook) and
// the world's own score, not sim::run_trial: run_trial has no seam for other devices.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <optional>

#include "core/kinematics/planar.hpp"
#include "core/task/carry_robot.hpp"
#include "core/task/robot_runner.hpp"
#include "hw/dynamixel/arm_servos.hpp"
#include "hw/dynamixel/emulator/device_backed_arm.hpp"
#include "hw/dynamixel/emulator/pty_bus.hpp"
#include "sim/trial/sim_rig.hpp"
#include "tests/hw/dxl_test_arm.hpp"
#include "tests/support/trial_support.hpp"

namespace cocarry::hw::dxl {
namespace {

struct Outcome {
  bool success = false;
  std::string phase, failure;
  double goal_time_s = -1, end_s = 0, peak_force_n = 0, mean_force_n = 0;
  std::int64_t cycles = 0, deadline_misses = 0;
  double max_lateness_s = 0;
  std::uint64_t arm_read_errors = 0;
  std::string arm_errors;  // the arms' last errors
};

// The prior is where the parcours puts the table, exactly: both runs get the same one.
TablePrior exact_prior(const sim::TrialConfig& c) {
  const Eigen::Isometry3d T =
      planar_pose(c.parcours.robot_start.x_m, c.parcours.robot_start.y_m, c.parcours.robot_start.yaw_rad)
          .inverse() *
      planar_pose(c.parcours.table_start.x_m, c.parcours.table_start.y_m, c.parcours.table_start.yaw_rad);
  return {T.translation().x(), T.translation().y(), yaw_of(T)};
}

class RigHooks final : public RunnerHooks {
 public:
  explicit RigHooks(sim::SimRig& rig, std::function<void(double)> at = {}) : rig_(rig), at_(std::move(at)) {}
  void before_cycle(double t_s) override {
    rig_.prepare_cycle();
    if (at_) at_(t_s);
  }

 private:
  sim::SimRig& rig_;
  std::function<void(double)> at_;
};

// The rig's clock, stepping the world only once the emulator has applied every byte the
// driver sent (a SYNC_WRITE has no answer to wait for) and with the emulator held off, as
// its servos' mechanics are the world's arms.
class BusSyncedClock final : public RobotClock {
 public:
  BusSyncedClock(sim::SimRig& rig, emu::PtyBus& pty, const DynamixelBus& bus)
      : rig_(rig), pty_(pty), bus_(bus) {}
  double now_s() const override { return rig_.now_s(); }
  void advance_to(double t_s) override {
    if (!pty_.wait_taken(bus_.stats().bytes_written, std::chrono::seconds(2)))
      ADD_FAILURE() << "emulator stalled";
    pty_.with_emulator([&](emu::BusEmulator&) { rig_.advance_to(t_s); });
  }

 private:
  sim::SimRig& rig_;
  emu::PtyBus& pty_;
  const DynamixelBus& bus_;
};

Outcome score(const sim::SimRig& rig, const CarryRobot& robot, const RunnerResult& run) {
  Outcome o;
  const sim::WorldScore& s = rig.world().score();
  o.success = robot.state().phase == CarryPhase::done && s.success && run.end != RunEnd::aborted;
  o.phase = to_string(robot.state().phase);
  o.failure = robot.state().failure;
  o.goal_time_s = s.goal_time_s;
  o.peak_force_n = s.peak_interaction_force_n;
  o.mean_force_n = s.mean_interaction_force_n;
  o.end_s = run.end_s;
  o.cycles = run.cycles;
  o.deadline_misses = run.deadline_misses;
  o.max_lateness_s = run.max_lateness_s;
  return o;
}

const RobotRunnerParams kRunner{
    .rate_hz = 100.0, .pace = 0.0, .max_time_s = 150.0, .linger_after_finish_s = 3.0};

Outcome simulated_carry(const sim::TrialConfig& config) {
  sim::SimRig rig(config, *config.robot_description);
  CarryRobot robot(config.robot_description->model, *config.table_model, exact_prior(config), config.robot);
  RigHooks hooks(rig);
  const RunnerResult run = run_robot(robot, rig.devices(), rig, kRunner, &hooks);
  return score(rig, robot, run);
}

// Both arms on one bus (ids 1-7 and 11-17), as bench_hw measures; pace as the runner's.
// silent_at_s >= 0 makes the right elbow (id 14) go silent then.
Outcome driver_carry(const sim::TrialConfig& config, double pace, double silent_at_s = -1,
                     std::string* arm_error = nullptr) {
  sim::SimRig rig(config, *config.robot_description);
  CarryRobot robot(config.robot_description->model, *config.table_model, exact_prior(config), config.robot);
  // EX-106+ throughout: the URDF's wrists take 8 N m, more than an RX-64's 5.3 N m stall
  // torque, which capped them and lowered the carry's mean force by a fifth (9.6 vs 11.7 N).
  const DynamixelArmParams left = testing::example_arm("left", 1, "EX-106+", "EX-106+"),
                           right = testing::example_arm("right", 11, "EX-106+", "EX-106+");
  emu::BusEmulator emulator(Protocol::v1);
  emu::DeviceBackedArm left_servos(emulator, *rig.devices().left_arm, left);
  emu::DeviceBackedArm right_servos(emulator, *rig.devices().right_arm, right);
  emu::PtyBus pty(emulator, {.baud = 1'000'000});
  SerialPort port({.device = pty.device(), .baud = 1'000'000});
  // A long timeout: the emulator's thread shares a loaded machine (see test_dxl_pty.cpp);
  // a stall shows as a missed deadline, not as a servo error. With a servo gone silent
  // every later cycle waits out its timeout twice (the retry): 80 ms there, still ten
  // times what an 8 ms timeout needed on a machine at load 7, keeps the safe stop's
  // hundred-odd cycles short.
  const double timeout_s = silent_at_s >= 0 ? 0.08 : 0.2;
  DynamixelBus bus(port, {.protocol = Protocol::v1, .baud = 1'000'000, .timeout_s = timeout_s});
  DynamixelArm left_arm(bus, left, [&] { return rig.now_s(); });
  DynamixelArm right_arm(bus, right, [&] { return rig.now_s(); });
  EXPECT_TRUE(left_arm.start()) << left_arm.last_error();
  EXPECT_TRUE(right_arm.start()) << right_arm.last_error();
  RobotDevices devices = rig.devices();
  devices.left_arm = &left_arm;
  devices.right_arm = &right_arm;
  BusSyncedClock clock(rig, pty, bus);
  RigHooks hooks(rig, [&](double t_s) {
    if (silent_at_s >= 0 && t_s >= silent_at_s)
      pty.with_emulator([](emu::BusEmulator& e) { e.servo(14)->faults().silent = true; });
  });
  RobotRunnerParams runner = kRunner;
  runner.pace = pace;
  const RunnerResult run = run_robot(robot, devices, clock, runner, &hooks);
  Outcome o = score(rig, robot, run);
  o.arm_read_errors = left_arm.counters().read_errors + right_arm.counters().read_errors;
  if (arm_error) *arm_error = right_arm.last_error();
  o.arm_errors = std::string(left_arm.last_error()) + " " + right_arm.last_error();
  EXPECT_EQ(left_servos.device_errors() + right_servos.device_errors(), 0u);
  EXPECT_GT(right_servos.device_writes(), static_cast<std::uint64_t>(run.cycles) / 2);
  return o;
}

TEST(DxlInTheLoop, CarryOnParcours1ThroughTheDriverMatchesTheSimulatedArms) {
  const sim::TrialConfig config = testing::trial_config("parcours1", 1);
  const Outcome sim_arms = simulated_carry(config);
  const auto t0 = std::chrono::steady_clock::now();
  const Outcome driver = driver_carry(config, 1.0);  // in real time
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(sim_arms.success) << sim_arms.phase << " " << sim_arms.failure;
  EXPECT_TRUE(driver.success) << driver.phase << " " << driver.failure;
  EXPECT_EQ(driver.arm_read_errors, 0u) << driver.arm_errors;
  // The servos quantise (0.06 degrees, 0.1 % of the torque) and the EX-106+ pairs cap the
  // shoulders at 21.8 N m (the URDF says 25): the carry is not the same to the step, but
  // must score alike.
  EXPECT_NEAR(driver.goal_time_s, sim_arms.goal_time_s, 1.0);
  EXPECT_NEAR(driver.peak_force_n, sim_arms.peak_force_n, 0.1 * sim_arms.peak_force_n);
  EXPECT_NEAR(driver.mean_force_n, sim_arms.mean_force_n, 0.1 * sim_arms.mean_force_n);
  // Not a timing test (the machine is shared); printed for the README.
  std::printf(
      "in the loop, real time: %lld cycles in %.1f s wall, %lld deadline misses (latest %.1f ms late); goal "
      "%.2f s vs %.2f s; peak force %.1f vs %.1f N; mean %.1f vs %.1f N\n",
      static_cast<long long>(driver.cycles), wall_s, static_cast<long long>(driver.deadline_misses),
      1e3 * driver.max_lateness_s, driver.goal_time_s, sim_arms.goal_time_s, driver.peak_force_n,
      sim_arms.peak_force_n, driver.mean_force_n, sim_arms.mean_force_n);
}

TEST(DxlInTheLoop, AServoGoingSilentMidCarryStopsTheLoopSafely) {
  const sim::TrialConfig config = testing::trial_config("parcours1", 1);
  std::string error;
  const Outcome o = driver_carry(config, 0.0, 20.0, &error);
  EXPECT_FALSE(o.success);
  EXPECT_GT(o.arm_read_errors, 0u);
  EXPECT_NE(error.find("r_elbow"), std::string::npos) << error;
  EXPECT_NE(error.find("id 14"), std::string::npos) << error;
  EXPECT_LT(o.end_s, 40.0) << "stopped, not run to the time limit: phase " << o.phase << ", " << o.failure;
  std::printf("silent servo at 20 s: ended at %.2f s in phase %s, failure '%s'; arm: %s\n", o.end_s,
              o.phase.c_str(), o.failure.c_str(), error.c_str());
}

}  // namespace
}  // namespace cocarry::hw::dxl
