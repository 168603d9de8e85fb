// Trials of the whole system: world, ray-cast sensors and core's robot loop.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <set>

#include "sim/sensors/rgbd_renderer.hpp"
#include "sim/sensors/world_scene.hpp"
#include "sim/trial/run_trial.hpp"
#include "tests/support/trial_support.hpp"

namespace cocarry::sim {
namespace {

// The latest telemetry sample in a phase up to `until` (in CarryPhase's order).
class LastSnapshot : public TrialObserver {
 public:
  explicit LastSnapshot(CarryPhase until) : until_(until) {}
  void on_telemetry(const TrialTelemetry& t) override {
    if (t.robot.phase > until_) return;
    phase = t.robot.phase;
    T_base_table = t.robot.T_base_table;
    T_world_table = t.truth.table.T_world_table;
    T_world_base = t.truth.robot.T_world_base;
    tracked = t.robot.table_tracked;
  }
  CarryPhase phase = CarryPhase::wait_partner;
  Eigen::Isometry3d T_base_table, T_world_table, T_world_base;
  bool tracked = false;

 private:
  CarryPhase until_;
};

TrialConfig short_trial(double sim_s, std::uint64_t seed) {
  TrialConfig config = testing::trial_config("parcours1", seed);
  config.max_sim_time_s = sim_s;
  return config;
}

TEST(Trial, ApproachesAndGraspsTheTableFromARoughMapPrior) {
  // The estimate is compared at the end of wait_lift, with the table at rest and grasped:
  // while the table is lifted and carried, estimate (last processed frame) and truth
  // (telemetry sample) are not of the same instant, and during the lift the estimate
  // lags by up to 6 cm for about a second.
  LastSnapshot last(CarryPhase::wait_lift);
  const TrialResult r = run_trial(short_trial(13.0, 3), &last);
  ASSERT_GE(r.phases.size(), 4u);
  // The partner, standing at the far end of the table, is found by the lasers at once.
  EXPECT_EQ(r.phases[0].phase, "wait_partner");
  EXPECT_LT(r.phases[0].end_s, 1.0);
  EXPECT_EQ(r.phases[1].phase, "approach");
  EXPECT_EQ(r.phases[2].phase, "grasp");
  EXPECT_EQ(r.phases[3].phase, "wait_lift");
  EXPECT_LT(r.hand_grasp_error_m, 0.03);
  // The estimate the robot acted on agrees with the truth it never saw.
  ASSERT_EQ(last.phase, CarryPhase::wait_lift);
  ASSERT_TRUE(last.tracked);
  const Eigen::Isometry3d T_world_table_est = last.T_world_base * last.T_base_table;
  EXPECT_LT((T_world_table_est.translation() - last.T_world_table.translation()).head<2>().norm(), 0.02);
  EXPECT_GT(r.tracker.frames, 100);
  EXPECT_EQ(r.tracker.lost_frames, 0);
}

TEST(Trial, StandingTableStaysPutInTheOdometryFrameWhileTheBaseDrivesUpToIt) {
  // The camera delivers each frame one period (50 ms) after its exposure; the robot must
  // place the frame where it was at the exposure, or the standing table's estimate moves
  // with the base (0.35 m/s here) and the tracker starts from a guess that is off.
  class Approach : public TrialObserver {
   public:
    void on_telemetry(const TrialTelemetry& t) override {
      if (t.robot.phase != CarryPhase::approach || !t.robot.table_tracked) return;
      const Odometry& o = t.robot.odometry;
      if (std::hypot(o.twist.vx_m_s, o.twist.vy_m_s) < 0.15) return;
      const Eigen::Isometry3d T_odom_base =
          Eigen::Translation3d(o.x_m, o.y_m, 0) * Eigen::AngleAxisd(o.yaw_rad, Eigen::Vector3d::UnitZ());
      const Eigen::Isometry3d T_world_table_est =
          t.truth.robot.T_world_base * T_odom_base.inverse() * t.robot.T_odom_table;
      const double e =
          (T_world_table_est.translation() - t.truth.table.T_world_table.translation()).head<2>().norm();
      max_error_m = std::max(max_error_m, e);
      sum_error_m += e;
      ++samples;
    }
    double max_error_m = 0, sum_error_m = 0;
    int samples = 0;
  } approach;
  run_trial(short_trial(8.0, 3), &approach);
  ASSERT_GT(approach.samples, 50);
  // Measured: mean 4.6 mm, max 1.7 cm (tracking noise 2-3 m away at 160x120, the same
  // without latency); placed at delivery instead: mean 2.1 cm, max 21 cm.
  EXPECT_LT(approach.sum_error_m / approach.samples, 0.008);
  EXPECT_LT(approach.max_error_m, 0.03);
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
  EXPECT_EQ(r.failure_cause, "canceled");
  EXPECT_LT(r.sim_time_s, 20.0);
}

TEST(Trial, DoesNotStartWithoutItsPartnerAndStartsWhenTheyArrive) {
  // Nobody at the table: the robot waits.
  TrialConfig lonely = short_trial(6.0, 4);
  lonely.parcours.human_arrival = {100.0, {2.2, 3.2}, 1.0};
  const TrialResult alone = run_trial(lonely);
  ASSERT_EQ(alone.phases.size(), 1u);
  EXPECT_EQ(alone.phases[0].phase, "wait_partner");

  // The guide steps in at 3 s, 3.5 m from their place at the table, and walks up.
  TrialConfig late = short_trial(14.0, 4);
  late.parcours.human_arrival = {3.0, {2.2, 3.2}, 1.0};
  const double arrival_s = 3.0 + (Eigen::Vector2d(2.2, 3.2) - Eigen::Vector2d(0.76, 0.0)).norm();
  const TrialResult r = run_trial(late);
  ASSERT_GE(r.phases.size(), 2u);
  EXPECT_EQ(r.phases[0].phase, "wait_partner");
  EXPECT_GT(r.phases[0].end_s, arrival_s - 0.2) << "started before the partner stood at the table";
  EXPECT_LT(r.phases[0].end_s, arrival_s + 2.0) << "the partner standing there was not found";
  EXPECT_EQ(r.phases[1].phase, "approach");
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
  EXPECT_EQ(r.failure_cause, "aborted");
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

// The renderer casts a projector ray only where the depth row admits a shadow. Over
// the poses of a whole carry (robot, table, guide and arms moving, both resolutions)
// that must give the frames of a ray for every pixel, but for the shadows of occluders
// that no pixel ray of the row hits (in this carry: the robot's fingers at 160x120,
// a table corner between two rows; 16 pixels of 207,000 in shadow when measured).
TEST(Trial, ProjectorRayCullingKeepsTheFramesOfACarry) {
  class Compare : public TrialObserver {
   public:
    void on_frame(const RgbdFrame&, const WorldGroundTruth& truth) override {
      if (frames_++ % 3 != 0) return;
      if (!scene_)
        scene_.emplace(truth);
      else
        scene_->update(truth);
      const bool vga = frames_ % 30 == 1;
      render(vga ? vga_culled_ : culled_, vga ? vga_cast_all_ : cast_all_, truth);
      if (vga) return;
      // Pixels that only the projector shadow takes depth from: the frames have shadows.
      unshadowed_.render(scene_->scene(), truth.robot.T_world_camera, truth.stamp_s, 0, a_);
      for (std::size_t i = 0; i < a_.depth_m.size(); ++i) shadowed += a_.depth_m[i] > 0 && b_.depth_m[i] == 0;
    }
    int compared = 0, differing_pixels = 0, shadowed = 0;
    std::size_t rays_culled = 0, rays_all = 0;

   private:
    static RgbdRendererParams params(int width, int height, bool cull, bool shadows = true) {
      RgbdRendererParams p;
      p.kinect.width = width;
      p.kinect.height = height;
      p.kinect.shadows = shadows;
      p.cull_projector_rays = cull;
      p.threads = 1;
      return p;
    }
    void render(RgbdRenderer& culled, RgbdRenderer& cast_all, const WorldGroundTruth& truth) {
      culled.render(scene_->scene(), truth.robot.T_world_camera, truth.stamp_s, 0, a_);
      cast_all.render(scene_->scene(), truth.robot.T_world_camera, truth.stamp_s, 0, b_);
      ++compared;
      for (std::size_t i = 0; i < a_.depth_m.size(); ++i) differing_pixels += a_.depth_m[i] != b_.depth_m[i];
      rays_culled += culled.last_projector_rays();
      rays_all += cast_all.last_projector_rays();
    }
    int frames_ = 0;
    std::optional<WorldScene> scene_;
    RgbdRenderer culled_{params(160, 120, true)}, cast_all_{params(160, 120, false)};
    RgbdRenderer unshadowed_{params(160, 120, true, false)};
    RgbdRenderer vga_culled_{params(640, 480, true)}, vga_cast_all_{params(640, 480, false)};
    RgbdFrame a_, b_;
  } compare;
  const TrialResult r = run_trial(short_trial(150.0, 1), &compare);
  EXPECT_TRUE(r.success) << r.failure;
  std::printf(
      "compared %d frames: %d pixels differ, %d pixels in projector shadow at 160x120; projector rays cast "
      "%zu "
      "of %zu (%.1f %%)\n",
      compare.compared, compare.differing_pixels, compare.shadowed, compare.rays_culled, compare.rays_all,
      100.0 * static_cast<double>(compare.rays_culled) / static_cast<double>(compare.rays_all));
  EXPECT_GT(compare.compared, 300);
  EXPECT_LE(compare.differing_pixels, compare.shadowed / 5000);
  EXPECT_GT(compare.shadowed, 100 * compare.compared / 2);
  EXPECT_LT(compare.rays_culled, compare.rays_all / 3);  // the culling does cull
}

}  // namespace
}  // namespace cocarry::sim

namespace cocarry::sim {
namespace {

// Which confirmed track the robot's people tracker has on the guide (matched by the
// truth, for scoring): one id all along means no partner ID switch.
class PartnerWatch : public TrialObserver {
 public:
  void on_telemetry(const TrialTelemetry& t) override {
    const CarryPhase phase = t.robot.phase;
    if (phase == CarryPhase::wait_partner) return;
    if (start_partner_id < 0) start_partner_id = t.robot.partner_id;
    const bool carrying = phase == CarryPhase::follow;
    const Odometry& o = t.robot.odometry;
    const Eigen::Vector3d x = t.truth.robot.T_world_base.linear().col(0);
    const Eigen::Isometry2d T_world_base =
        Eigen::Translation2d(t.truth.robot.T_world_base.translation().head<2>()) *
        Eigen::Rotation2Dd(std::atan2(x.y(), x.x()));
    const Eigen::Isometry2d T_odom_world =
        Eigen::Translation2d(o.x_m, o.y_m) * Eigen::Rotation2Dd(o.yaw_rad) * T_world_base.inverse();
    const Eigen::Vector2d guide = T_odom_world * t.truth.human.T_world_human.translation().head<2>();
    int best = -1;
    double best_d = 0.5;
    for (const people::PersonTrack& track : t.robot.people) {
      const double d = (track.position_m - guide).norm();
      if (track.confirmed && d < best_d) best = track.id, best_d = d;
    }
    for (const HumanGroundTruth& p : t.truth.passers_by) passer_seen = passer_seen || p.present;
    if (carrying) ++carry_samples;
    if (best < 0) return;
    ids.insert(best);
    if (carrying) ++carry_matched;
  }
  int start_partner_id = -1;
  std::set<int> ids;
  int carry_samples = 0, carry_matched = 0;
  bool passer_seen = false;
};

TEST(Trial, CarriesParcours1WithPassersByAndKeepsItsPartner) {
  TrialConfig config = short_trial(150.0, 1);
  // One crosses the room ahead of the guide while they carry, one walks past the other
  // way beside the table (clear of robot and table).
  PasserBy ahead;
  ahead.name = "ahead";
  ahead.path_m = {{3.0, -3.2}, {3.0, 7.5}};  // through the walls, as through doors
  ahead.start_s = 15.8;                      // 1 m ahead of the guide when crossing their way
  PasserBy oncoming;
  oncoming.name = "oncoming";
  oncoming.path_m = {{7.5, 1.8}, {-6.3, 1.8}};
  oncoming.start_s = 22.7;
  config.parcours.passers_by = {ahead, oncoming};
  PartnerWatch watch;
  const TrialResult r = run_trial(config, &watch);
  EXPECT_TRUE(r.success) << r.failure;
  for (const TrialCollision& c : r.collisions)
    ADD_FAILURE() << "collision at " << c.t_s << " s: " << c.body << " with " << c.other;
  EXPECT_TRUE(watch.passer_seen);
  EXPECT_GT(watch.start_partner_id, 0);
  EXPECT_EQ(watch.ids, std::set<int>{watch.start_partner_id}) << "the partner's track id changed";
  ASSERT_GT(watch.carry_samples, 100);
  EXPECT_GE(double(watch.carry_matched) / watch.carry_samples, 0.9);
}

}  // namespace
}  // namespace cocarry::sim
