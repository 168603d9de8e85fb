// bench_sim: cost of one physics step of the world (no rendering), as a real-time factor.
// The robot side is the tests' passive follower at 100 Hz, so the trial is a real carry.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "hw/robot/urdf_loader.hpp"
#include "sim/world/passive_follower.hpp"
#include "sim/world/world.hpp"
#include "tests/support/bench_report.hpp"
#include "tests/support/robot_files.hpp"

namespace cocarry::sim {
namespace {

void BM_WorldStep(benchmark::State& state, const char* parcours_name) {
  const hw::RobotDescription robot = cocarry::testing::load_cosero();
  const Parcours parcours = load_builtin_parcours(parcours_name);
  WorldParams params;
  params.start_grasped = true;
  auto world = std::make_unique<World>(parcours, robot, params);
  auto follower = std::make_unique<PassiveFollower>(robot.model, world->devices());
  const int control_every = static_cast<int>(std::lround(0.01 / world->dt_s()));
  std::int64_t steps = 0;
  for (auto _ : state) {
    if (steps % control_every == 0) follower->step();
    world->step();
    ++steps;
    if (world->human().phase() == HumanPhase::done) {
      state.PauseTiming();
      world = std::make_unique<World>(parcours, robot, params);
      follower = std::make_unique<PassiveFollower>(robot.model, world->devices());
      state.ResumeTiming();
    }
  }
  // Simulated seconds per wall-clock second.
  state.counters["real_time_factor"] =
      benchmark::Counter(world->dt_s(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["target"] = 500;
}

BENCHMARK_CAPTURE(BM_WorldStep, parcours1, "parcours1")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_WorldStep, parcours2, "parcours2")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cocarry::sim

namespace {

void print_help() {
  std::printf(
      "usage: bench_sim [Google Benchmark flags]\n\n"
      "One physics step of the world carrying the table with the passive follower, on parcours 1\n"
      "and 2, as real_time_factor (simulated seconds per wall second; target 500). No options of\n"
      "its own.\n\n");
  benchmark::PrintDefaultHelp();
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv, print_help);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  cocarry::testing::PlainCountersReporter reporter;
  cocarry::testing::run_benchmarks(argc, argv, reporter);
  benchmark::Shutdown();
  return 0;
}
