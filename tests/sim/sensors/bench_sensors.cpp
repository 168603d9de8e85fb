// Sensor simulation cost in the carry scene of the real world simulation (parcours1,
// robot holding the table, the person at the other end; sim/world) through WorldScene:
// RGB-D frames with the full error model against the raw
// Embree cost of the same rays in 8-wide coherent packets, and the two laser scanners.
// After the Google Benchmark table, a summary measured in the same run prints frames
// per second, the frame / raw ratio and the CPU load of 30 Hz RGB-D + both lasers, for
// that scene and for sim/sensors' own demo carry scene (demo_world.hpp).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "hw/robot/urdf_loader.hpp"
#include "sim/sensors/demo_world.hpp"
#include "sim/sensors/laser_renderer.hpp"
#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/world_scene.hpp"
#include "sim/world/world.hpp"
#include "tests/support/bench_report.hpp"
#include "tests/support/robot_files.hpp"

namespace {

using namespace cocarry;
using namespace cocarry::sim;

struct Resolution {
  int w, h;
};
constexpr Resolution kResolutions[] = {{160, 120}, {640, 480}};
constexpr int kThreads = 2;

WorldGroundTruth carry_world_ground_truth() {
  WorldParams params;
  params.start_grasped = true;
  World world(load_builtin_parcours("parcours1"), cocarry::testing::load_cosero(), params);
  world.step_for(0.5);
  return world.ground_truth();
}

struct Fixture {
  explicit Fixture(WorldGroundTruth truth) : gt(std::move(truth)), world(gt) {}
  WorldGroundTruth gt;
  WorldScene world;
};

Fixture& fixture() {
  static Fixture f(carry_world_ground_truth());
  return f;
}

Fixture& demo_fixture() {
  static Fixture f(make_demo_carry_world(1.0));
  return f;
}

RgbdRendererParams camera_params(Resolution r, int threads) {
  RgbdRendererParams p;
  p.kinect.width = r.w;
  p.kinect.height = r.h;
  p.threads = threads;
  return p;
}

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void BM_Rgbd(benchmark::State& state, Resolution r, int threads) {
  Fixture& f = fixture();
  RgbdRenderer renderer(camera_params(r, threads));
  RgbdFrame frame;
  std::uint64_t k = 0;
  for (auto _ : state) {
    renderer.render(f.world.scene(), f.gt.robot.T_world_camera, 0.0, k++, frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RawPackets8(benchmark::State& state, Resolution r, int threads) {
  Fixture& f = fixture();
  RgbdRenderer renderer(camera_params(r, threads));
  std::size_t hits = 0;
  for (auto _ : state)
    hits += renderer.cast_raw_packets(f.world.scene(), f.gt.robot.T_world_camera).camera_hits;
  benchmark::DoNotOptimize(hits);
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Laser(benchmark::State& state, bool chest) {
  Fixture& f = fixture();
  const LaserRenderer laser(chest ? chest_laser_params() : sick_s300_params());
  const Eigen::Isometry3d T = chest ? f.gt.robot.T_world_chest_laser : f.gt.robot.T_world_base_laser;
  LaserScan scan;
  std::uint64_t k = 0;
  for (auto _ : state) {
    laser.render(f.world.scene(), T, 0.0, k++, scan);
    benchmark::DoNotOptimize(scan.ranges_m.data());
  }
  state.counters["scans_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Moving the bodies and recommitting, as every sim step does: the demo carry world at
// 100 Hz over one second, played forwards and backwards (no jump at the ends).
void BM_SceneUpdate(benchmark::State& state) {
  Fixture& f = demo_fixture();
  std::vector<WorldGroundTruth> steps;
  for (int i = 0; i < 100; ++i) steps.push_back(make_demo_carry_world(1.0 + 0.01 * i));
  std::size_t i = 0;
  int dir = 1;
  for (auto _ : state) {
    f.world.update(steps[i]);
    if ((dir > 0 && i + 1 == steps.size()) || (dir < 0 && i == 0)) dir = -dir;
    i = static_cast<std::size_t>(static_cast<int>(i) + dir);
  }
  f.world.update(f.gt);
}

// Best of `rounds` rounds of `n` calls: wall seconds and process CPU seconds per call.
template <class F>
std::pair<double, double> time_per_call(F&& fn, int n, int rounds) {
  double best_wall = 1e30, best_cpu = 1e30;
  for (int r = 0; r < rounds; ++r) {
    const double w0 = wall_s(), c0 = process_cpu_s();
    for (int i = 0; i < n; ++i) fn(i);
    best_wall = std::min(best_wall, (wall_s() - w0) / n);
    best_cpu = std::min(best_cpu, (process_cpu_s() - c0) / n);
  }
  return {best_wall, best_cpu};
}

void print_summary(const char* name, Fixture& f) {
  const Scene& scene = f.world.scene();
  const Eigen::Isometry3d& T_cam = f.gt.robot.T_world_camera;
  std::printf(
      "\nSummary (%s, %zu triangles, %d threads; best of 5 rounds, same run)\n"
      "  *_ms: wall time per frame; *_cpu_ms: process CPU time per frame (all threads);\n"
      "  raw: the same camera + projector rays as 8-wide coherent packets, nothing else;\n"
      "  raw_Mrays/s: (camera rays + projector rays) / raw wall time;\n"
      "  proj_cast: projector rays the frame cast, in %% of raw's (one per hit in range);\n"
      "  no-cull: the same renderer casting a projector ray for every candidate pixel.\n",
      name, scene.triangle_count(), kThreads);
  std::printf("%-15s %9s %9s %8s %8s %7s %12s %12s %8s %12s %9s %10s\n", "mode", "frame_ms", "fps", "raw_ms",
              "raw_fps", "ratio", "frame_cpu_ms", "raw_cpu_ms", "cpu_ratio", "raw_Mrays/s", "proj_cast",
              "target_fps");
  double cpu_frame_160 = 0;
  for (const Resolution r : kResolutions) {
    // The shipped renderer, then one that casts a projector ray per candidate pixel.
    for (const bool cull : {true, false}) {
      RgbdRendererParams params = camera_params(r, kThreads);
      params.cull_projector_rays = cull;
      RgbdRenderer renderer(params);
      RgbdFrame frame;
      const int n = r.w == 160 ? 400 : 30;
      renderer.render(scene, T_cam, 0, 0, frame);  // warm up
      std::size_t hits = 0;
      const auto frame_t =
          time_per_call([&](int i) { renderer.render(scene, T_cam, 0, std::uint64_t(i), frame); }, n, 5);
      const auto raw_t =
          time_per_call([&](int) { hits += renderer.cast_raw_packets(scene, T_cam).camera_hits; }, n, 5);
      const RgbdRenderer::RawPacketCount count = renderer.cast_raw_packets(scene, T_cam);
      const std::size_t rays = count.camera_rays + count.projector_rays;
      const char* target = r.w == 160 ? ">= 2000" : ">= 120";
      char mode[32];
      std::snprintf(mode, sizeof mode, "%dx%d%s", r.w, r.h, cull ? "" : " no-cull");
      std::printf("%-15s %9.4f %9.1f %8.4f %8.1f %7.2f %12.4f %12.4f %8.2f %12.1f %8.1f%% %10s\n", mode,
                  1e3 * frame_t.first, 1.0 / frame_t.first, 1e3 * raw_t.first, 1.0 / raw_t.first,
                  frame_t.first / raw_t.first, 1e3 * frame_t.second, 1e3 * raw_t.second,
                  frame_t.second / raw_t.second, 1e-6 * static_cast<double>(rays) / raw_t.first,
                  100.0 * static_cast<double>(renderer.last_projector_rays()) /
                      static_cast<double>(std::max<std::size_t>(1, count.projector_rays)),
                  cull ? target : "");
      if (r.w == 160 && cull) cpu_frame_160 = frame_t.second;
      benchmark::DoNotOptimize(hits);
    }
  }
  const LaserRenderer s300(sick_s300_params()), chest(chest_laser_params());
  LaserScan scan;
  const auto s300_t = time_per_call(
      [&](int i) { s300.render(scene, f.gt.robot.T_world_base_laser, 0, std::uint64_t(i), scan); }, 2000, 5);
  const auto chest_t = time_per_call(
      [&](int i) { chest.render(scene, f.gt.robot.T_world_chest_laser, 0, std::uint64_t(i), scan); }, 2000,
      5);
  const double load = 30.0 * cpu_frame_160 + s300.params().scan_rate_hz * s300_t.second +
                      chest.params().scan_rate_hz * chest_t.second;
  std::printf("laser S300 %.1f us/scan (%d beams), chest %.1f us/scan (%d beams)\n", 1e6 * s300_t.first,
              s300.beam_count(), 1e6 * chest_t.first, chest.beam_count());
  std::printf(
      "CPU load of 30 Hz RGB-D 160x120 + S300 at %.0f Hz + chest at %.0f Hz: %.2f %% of one core (target < 5 "
      "%%)\n",
      s300.params().scan_rate_hz, chest.params().scan_rate_hz, 100.0 * load);
}

void print_help() {
  std::printf(
      "usage: bench_sensors [--no-summary] [Google Benchmark flags]\n\n"
      "RGB-D frames with the full Kinect error model vs the raw Embree cost of the same rays, and\n"
      "both lasers (fps, scans_per_s), then a summary of the sensors' CPU\n"
      "load on the carry scenes.\n\n"
      "options:\n"
      "  --no-summary  run the Google Benchmark cases only (e.g. to profile one of them)\n"
      "  --help        show this help\n\n");
  benchmark::PrintDefaultHelp();
}

}  // namespace

int main(int argc, char** argv) {
  for (const Resolution r : kResolutions) {
    const std::string res = std::to_string(r.w) + "x" + std::to_string(r.h);
    benchmark::RegisterBenchmark(("BM_Rgbd/" + res).c_str(), BM_Rgbd, r, kThreads)
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_RawPackets8/" + res).c_str(), BM_RawPackets8, r, kThreads)
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_Rgbd/" + res + "/threads:1").c_str(), BM_Rgbd, r, 1)
        ->UseRealTime()
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::RegisterBenchmark("BM_Laser/S300", BM_Laser, false)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_Laser/chest", BM_Laser, true)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("BM_SceneUpdate", BM_SceneUpdate)->Unit(benchmark::kMicrosecond);
  // --no-summary: the Google Benchmark runs only (for profiling one of them).
  bool summary = true;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--no-summary") {
      summary = false;
      for (int j = i; j + 1 < argc; ++j) argv[j] = argv[j + 1];
      --argc;
      break;
    }
  benchmark::Initialize(&argc, argv, print_help);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  cocarry::testing::PlainCountersReporter reporter;
  cocarry::testing::run_benchmarks(argc, argv, reporter);
  benchmark::Shutdown();
  if (!summary) return 0;
  print_summary("world carry scene, parcours1", fixture());
  print_summary("demo carry scene", demo_fixture());
  return 0;
}
