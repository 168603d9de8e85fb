// Two whole trials pinned to the result JSON they gave when the test was written: code that
// is only moved or renamed must not change what a seed does. A deliberate change of
// behaviour updates the files (COCARRY_UPDATE_PINNED=1 writes them) in the same commit,
// which says why the results moved.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "sim/trial/run_trial.hpp"
#include "sim/trial/trial_json.hpp"
#include "tests/support/trial_support.hpp"

namespace cocarry::sim {
namespace {

// What a seed and the configuration fix: everything but the wall-clock figures.
nlohmann::json deterministic_part(const TrialResult& result) {
  nlohmann::json j = to_json(result);
  j.erase("wall_time_s");
  j.erase("real_time_factor");
  j["tracker"].erase("ms_mean");
  j["tracker"].erase("ms_p95");
  return j;
}

TrialConfig trial(const std::string& parcours, std::uint64_t seed) {
  return testing::trial_config(parcours, seed);
}

// The trace recorded beside the result (it must not change the result: the pinned files
// were written before traces existed): 10 Hz over the whole run, the result's phases in
// their order, the robot and the table where the world put them.
void expect_sound_trace(const TrialResult& result) {
  const TrialTrace& trace = result.trace;
  EXPECT_EQ(trace.rate_hz, 10.0);
  EXPECT_NEAR(static_cast<double>(trace.rows()), result.sim_time_s * 10 + 1, 1.5);
  EXPECT_EQ(trace.values.size(), trace.rows() * kTraceColumnCount);
  std::vector<std::string> phases;
  for (std::uint8_t p : trace.phases)
    if (phases.empty() || phases.back() != trace.phase_names.at(p)) phases.push_back(trace.phase_names[p]);
  std::vector<std::string> expected;
  for (const PhaseInterval& p : result.phases)
    if (p.end_s - p.start_s >= 0.1) expected.push_back(p.phase);  // shorter ones may fall between rows
  for (const std::string& phase : expected)
    EXPECT_NE(std::find(phases.begin(), phases.end(), phase), phases.end()) << phase;
  const auto col = [&](TraceColumn c) { return static_cast<std::size_t>(c); };
  double travelled = 0, peak_force = 0, worst_tracking = 0;
  int tracked = 0;
  for (std::size_t r = 1; r < trace.rows(); ++r) {
    EXPECT_NEAR(trace.at(r, col(TraceColumn::t_s)) - trace.at(r - 1, col(TraceColumn::t_s)), 0.1, 0.011);
    travelled +=
        std::hypot(trace.at(r, col(TraceColumn::robot_x_m)) - trace.at(r - 1, col(TraceColumn::robot_x_m)),
                   trace.at(r, col(TraceColumn::robot_y_m)) - trace.at(r - 1, col(TraceColumn::robot_y_m)));
    peak_force = std::max(peak_force, trace.at(r, col(TraceColumn::human_force_n)));
    if (trace.at(r, col(TraceColumn::table_tracked)) == 1) {
      ++tracked;
      worst_tracking = std::max(worst_tracking, trace.at(r, col(TraceColumn::tracking_error_m)));
    } else {
      EXPECT_TRUE(std::isnan(trace.at(r, col(TraceColumn::tracked_x_m))));
    }
  }
  EXPECT_GT(travelled, 2.0);  // the carry moved the robot
  EXPECT_GT(tracked, static_cast<int>(trace.rows()) / 2);
  EXPECT_LT(worst_tracking, 0.5);
  // The result's peak is over every physics step while walking; 10 Hz samples of the
  // whole run come near it.
  EXPECT_GT(peak_force, 0.3 * result.peak_force_n);
}

void expect_pinned(const TrialConfig& config, const std::string& name) {
  const std::string file = std::string(COCARRY_SOURCE_DIR) + "/tests/sim/trial/pinned/" + name + ".json";
  const TrialResult result = run_trial(config);
  expect_sound_trace(result);
  const nlohmann::json actual = deterministic_part(result);
  if (std::getenv("COCARRY_UPDATE_PINNED") != nullptr) {
    std::ofstream(file) << actual.dump(2) << "\n";
    GTEST_SKIP() << "wrote " << file;
  }
  std::ifstream in(file);
  ASSERT_TRUE(in) << "cannot read " << file;
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json expected = nlohmann::json::parse(text.str());
  EXPECT_EQ(actual, expected) << "changes against " << file << ":\n"
                              << nlohmann::json::diff(expected, actual).dump(2);
}

TEST(PinnedTrial, Parcours1Seed1) { expect_pinned(trial("parcours1", 1), "parcours1_seed1"); }
TEST(PinnedTrial, Parcours2Seed3) { expect_pinned(trial("parcours2", 3), "parcours2_seed3"); }

// The recovery paths' code: relocalizing by global registration after the camera was
// covered, and regrasping after a lost grip (as in test_recovery).
TEST(PinnedTrial, CameraCoveredWhileCarrying) {
  TrialConfig config = trial("parcours1", 1);
  config.camera_outage = {.start_s = 20.0, .duration_s = 2.0, .from_walk_start = true};
  expect_pinned(config, "parcours1_seed1_camera_covered");
}

TEST(PinnedTrial, GripLostAndRegrasped) {
  TrialConfig config = trial("parcours1", 1);
  config.world.human.drag_too_hard = true;
  config.world.robot_grip.max_force_n = 40;
  expect_pinned(config, "parcours1_seed1_grip_lost");
}

}  // namespace
}  // namespace cocarry::sim
