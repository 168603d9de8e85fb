// Trials of the whole system: world, ray-cast sensors and core's robot loop.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "sim/trial/run_trial.hpp"

namespace cocarry::sim {
namespace {

class LastSnapshot : public TrialObserver {
 public:
  void on_telemetry(const TrialTelemetry& t) override {
    phase = t.robot.phase;
    T_base_table = t.robot.T_base_table;
    T_world_table = t.truth.table.T_world_table;
    T_world_base = t.truth.robot.T_world_base;
    tracked = t.robot.table_tracked;
  }
  CarryPhase phase = CarryPhase::wait_partner;
  Eigen::Isometry3d T_base_table, T_world_table, T_world_base;
  bool tracked = false;
};

TrialConfig short_trial(double sim_s, std::uint64_t seed) {
  TrialConfig config;
  config.parcours = load_parcours("parcours1");
  config.seed = seed;
  config.max_sim_time_s = sim_s;
  return config;
}

TEST(Trial, ApproachesAndGraspsTheTableFromARoughMapPrior) {
  LastSnapshot last;
  const TrialResult r = run_trial(short_trial(14.0, 3), &last);
  ASSERT_GE(r.phases.size(), 4u);
  // The partner, standing at the far end of the table, is found by the lasers at once.
  EXPECT_EQ(r.phases[0].phase, "wait_partner");
  EXPECT_LT(r.phases[0].end_s, 1.0);
  EXPECT_EQ(r.phases[1].phase, "approach");
  EXPECT_EQ(r.phases[2].phase, "grasp");
  EXPECT_EQ(r.phases[3].phase, "wait_lift");
  EXPECT_LT(r.hand_grasp_error_m, 0.03);
  // The estimate the robot acted on agrees with the truth it never saw.
  ASSERT_TRUE(last.tracked);
  const Eigen::Isometry3d T_world_table_est = last.T_world_base * last.T_base_table;
  EXPECT_LT((T_world_table_est.translation() - last.T_world_table.translation()).head<2>().norm(), 0.02);
  EXPECT_GT(r.tracker.frames, 100);
  EXPECT_EQ(r.tracker.lost_frames, 0);
}

TEST(Trial, SameSeedSameTrial) {
  const TrialResult a = run_trial(short_trial(9.0, 5));
  const TrialResult b = run_trial(short_trial(9.0, 5));
  ASSERT_EQ(a.phases.size(), b.phases.size());
  for (std::size_t i = 0; i < a.phases.size(); ++i) {
    EXPECT_EQ(a.phases[i].phase, b.phases[i].phase);
    EXPECT_EQ(a.phases[i].start_s, b.phases[i].start_s);
  }
  EXPECT_EQ(a.peak_force_n, b.peak_force_n);
  EXPECT_EQ(a.tracker.frames, b.tracker.frames);
}

TEST(Trial, CancelStopsSafely) {
  class Cancel : public TrialObserver {
   public:
    bool cancel_requested() override { return ++polls > 300; }  // after 3 s of control cycles
    int polls = 0;
  } cancel;
  const TrialResult r = run_trial(short_trial(60.0, 2), &cancel);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, "canceled by the user");
  EXPECT_LT(r.sim_time_s, 20.0);
}

TEST(Trial, AbortEndsAPacedTrialMidSleep) {
  // At pace 0.01 one 10 ms control cycle takes a second of wall time; an abort asked for
  // 50 ms after the first cycle must not wait for that second to end.
  using Clock = std::chrono::steady_clock;
  class Abort : public TrialObserver {
   public:
    void on_telemetry(const TrialTelemetry&) override {
      if (!started) first_cycle = Clock::now(), started = true;
    }
    bool abort_requested() override {
      return started && Clock::now() - first_cycle > std::chrono::milliseconds(50);
    }
    bool started = false;
    Clock::time_point first_cycle;
  } abort;
  TrialConfig config = short_trial(60.0, 1);
  config.pace = 0.01;
  const TrialResult r = run_trial(config, &abort);
  const double after_first_cycle_s = std::chrono::duration<double>(Clock::now() - abort.first_cycle).count();
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, kAbortedFailure);
  EXPECT_LE(r.sim_time_s, 0.011);
  EXPECT_LT(after_first_cycle_s, 0.5);  // not the second the paced cycle would take
}

TEST(Trial, RejectsBadConfiguration) {
  TrialConfig config = short_trial(5.0, 1);
  config.camera_rate_hz = 0;
  EXPECT_THROW(run_trial(config), std::invalid_argument);
}

}  // namespace
}  // namespace cocarry::sim

namespace cocarry::sim {
namespace {

TEST(Trial, CarriesTheTableToTheGoalOfParcours1) {
  TrialConfig config = short_trial(150.0, 1);
  const TrialResult r = run_trial(config);
  EXPECT_TRUE(r.success) << r.failure;
  ASSERT_EQ(r.waypoint_times_s.size(), 1u);
  EXPECT_TRUE(std::isfinite(r.waypoint_times_s[0]));
  EXPECT_TRUE(std::isfinite(r.goal_time_s));
  for (double e : r.goal_leg_errors_m) EXPECT_LT(e, 0.2);
  EXPECT_TRUE(r.collisions.empty());
  std::vector<std::string> phases;
  for (const PhaseInterval& p : r.phases) phases.push_back(p.phase);
  const std::vector<std::string> nominal = {"wait_partner", "approach", "grasp",   "wait_lift", "lift",
                                            "follow",       "lower",    "release", "done"};
  EXPECT_EQ(phases, nominal);
}

}  // namespace
}  // namespace cocarry::sim
