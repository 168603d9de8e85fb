#include "core/perception/lift_detector.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/perception/surfel_tracker.hpp"
#include "tests/core/perception/synthetic_scene.hpp"

namespace cocarry {
namespace {

// Table 1.2 m ahead of the robot, the human at its far (+x) end. Lifting the human end
// by theta is a rotation about the table's y axis by -theta.
Eigen::Isometry3d table_in_base(double lift_rad, double yaw_rad = 0.0, double z_m = 0.0) {
  return Eigen::Translation3d(1.2, 0.05, z_m) * Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(-lift_rad, Eigen::Vector3d::UnitY()) * Eigen::Isometry3d::Identity();
}

TEST(LiftDetector, PitchSignAndValue) {
  LiftDetector d;
  EXPECT_NEAR(d.pitch_of(table_in_base(0.03)), 0.03, 1e-12);
  EXPECT_NEAR(d.pitch_of(table_in_base(-0.03)), -0.03, 1e-12);
  // A table turned by 180 deg is the same table: the far end is still the human's.
  EXPECT_NEAR(d.pitch_of(table_in_base(0.0, M_PI) * Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY())), 0.03,
              1e-12);
  // Roll about the longitudinal axis is not pitch.
  EXPECT_NEAR(d.pitch_of(table_in_base(0.0) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())), 0.0, 1e-12);
}

// Steps the pitch from rest to `step_rad` and returns the first event (or none) within
// 300 frames at 30 Hz.
LiftEvent event_after_step(double step_rad, int* frames_to_event = nullptr) {
  LiftDetector d;
  d.set_reference(table_in_base(0.01));  // resting pose need not be level
  for (int i = 0; i < 300; ++i) {
    const LiftState s = d.update(i / 30.0, table_in_base(0.01 + (i >= 30 ? step_rad : 0.0)));
    if (s.event != LiftEvent::none) {
      if (frames_to_event) *frames_to_event = i - 30;
      return s.event;
    }
  }
  return LiftEvent::none;
}

TEST(LiftDetector, FiresAtTheThreshold) {
  int frames = -1;
  EXPECT_EQ(event_after_step(0.0205, &frames), LiftEvent::lifted);
  EXPECT_LT(frames, 30);  // within a second at 30 Hz
  EXPECT_EQ(event_after_step(-0.0205), LiftEvent::lowered);
  EXPECT_EQ(event_after_step(0.0195), LiftEvent::none);
  EXPECT_EQ(event_after_step(-0.0195), LiftEvent::none);
  EXPECT_EQ(event_after_step(0.05, &frames), LiftEvent::lifted);
  EXPECT_LE(frames, 5);
}

TEST(LiftDetector, ConfigurableThresholdAndHysteresis) {
  LiftDetectorParams p;
  p.threshold_rad = 0.05;
  p.filter_time_constant_s = 0;
  p.confirm_frames = 1;
  LiftDetector d(p);
  d.set_reference(table_in_base(0));
  EXPECT_EQ(d.update(0.0, table_in_base(0.04)).event, LiftEvent::none);
  EXPECT_EQ(d.update(0.1, table_in_base(0.051)).event, LiftEvent::lifted);
  EXPECT_EQ(d.update(0.2, table_in_base(0.047)).event, LiftEvent::none);  // inside the hysteresis band
  EXPECT_EQ(d.update(0.3, table_in_base(0.044)).event, LiftEvent::levelled);
  EXPECT_THROW(LiftDetector(LiftDetectorParams{0.0}), std::invalid_argument);
  LiftDetectorParams bad;
  bad.hysteresis_rad = 0.03;
  EXPECT_THROW(LiftDetector{bad}, std::invalid_argument);
}

TEST(LiftDetector, NoFalseAlarmsUnderRestNoise) {
  // One hour at 30 Hz of a resting table whose tracked pose jitters with 4 mrad (pitch)
  // white noise, several times the tracker's rest noise measured on rendered frames,
  // plus yaw / position jitter and a slow 3 mrad sway of the base.
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  LiftDetector d;
  d.set_reference(table_in_base(0));
  int events = 0;
  const int frames = 30 * 3600;
  double max_delta = 0;
  for (int i = 0; i < frames; ++i) {
    const double t = i / 30.0;
    const Eigen::Isometry3d T =
        table_in_base(0.004 * n(rng) + 0.003 * std::sin(0.2 * t), 0.01 * n(rng), 0.003 * n(rng));
    const LiftState s = d.update(t, T);
    max_delta = std::max(max_delta, std::abs(s.delta_pitch_rad));
    if (s.event == LiftEvent::lifted || s.event == LiftEvent::lowered) ++events;
  }
  const double false_alarms_per_hour = events * 3600.0 / (frames / 30.0);
  std::printf("rest noise: %d false alarms in %d frames (%.2f per hour), max |filtered delta| %.4f rad\n",
              events, frames, false_alarms_per_hour, max_delta);
  EXPECT_EQ(events, 0);
  EXPECT_LT(max_delta, 0.02);
}

TEST(LiftDetector, TrackedRenderedTableAtRestAndLifted) {
  // The whole chain on rendered frames: tracker -> pitch in the base frame -> detector.
  const SurfelMap model = test::build_table_model(test::model_map_params());
  SurfelTracker tracker(model);
  const Eigen::Isometry3d T_base_camera = test::look_at({0, 0, 1.5}, {1.2, 0, 0.6});  // base = world here
  std::mt19937 rng(23);
  test::SceneRenderParams rp;
  rp.depth_noise_coeff = 1.425e-3;
  LiftDetector d;
  RgbdFrame frame;
  Eigen::Isometry3d estimate =
      T_base_camera.inverse() * table_in_base(0) * Eigen::Translation3d(0.02, 0.01, 0);
  int false_alarms = 0;
  LiftEvent first_event = LiftEvent::none;
  int event_frame = -1;
  for (int i = 0; i < 120; ++i) {
    // Rest for 80 frames, then the human lifts their end by 0.03 rad over 20 frames
    // (the table turns about the robot's grasp at its near end).
    const double lift = i < 80 ? 0.0 : 0.03 * std::min(1.0, (i - 80) / 20.0);
    const Eigen::Isometry3d T_base_table = table_in_base(0) * Eigen::Translation3d(-0.5, 0, 0.75) *
                                           Eigen::AngleAxisd(-lift, Eigen::Vector3d::UnitY()) *
                                           Eigen::Translation3d(0.5, 0, -0.75);
    test::render(test::make_table(T_base_table), T_base_camera, test::kinect_intrinsics(160, 120), rp, rng,
                 frame);
    const SurfelTrackResult r = tracker.track(frame, estimate);
    ASSERT_FALSE(r.lost) << i;
    estimate = r.T_camera_object;
    if (i == 5) d.set_reference(T_base_camera * estimate);
    if (i < 5) continue;
    const LiftState s = d.update(i / 30.0, T_base_camera, estimate);
    if (s.event == LiftEvent::lifted || s.event == LiftEvent::lowered) {
      if (i < 80) ++false_alarms;
      if (first_event == LiftEvent::none) first_event = s.event, event_frame = i;
    }
  }
  EXPECT_EQ(false_alarms, 0);
  EXPECT_EQ(first_event, LiftEvent::lifted);
  // 0.02 rad is reached at frame 80 + 13.3; allow the filter's and confirmation's lag.
  EXPECT_GE(event_frame, 92);
  EXPECT_LE(event_frame, 102);
}

}  // namespace
}  // namespace cocarry
