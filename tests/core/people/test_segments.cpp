// Segment features and the leg / trunk classifiers on synthetic scans.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/people/detection.hpp"
#include "core/people/segments.hpp"
#include "tests/core/people/scan_synth.hpp"

namespace cocarry::people {
namespace {

using synth::Label;

// The segment containing the beam nearest the given bearing, or nullptr.
const Segment* segment_at(const SegmentationWorkspace& ws, const LaserScan& scan, double bearing_rad) {
  const int beam =
      static_cast<int>(std::lround((bearing_rad - scan.angle_min_rad) / scan.angle_increment_rad));
  for (const Segment& s : ws.segments)
    if (s.first <= beam && beam <= s.last) return &s;
  return nullptr;
}

struct Rendered {
  LaserScan scan;
  SegmentationWorkspace ws;
};

Rendered render_one(const synth::Layer& layer, double noise_sigma_m, unsigned seed) {
  synth::ScannerModel model;
  model.noise_sigma_m = noise_sigma_m;
  model.dropout_probability = 0;
  std::mt19937 rng(seed);
  Rendered r;
  synth::render(layer, Eigen::Isometry2d::Identity(), model, 0.0, rng, r.scan);
  segment_scan(r.scan, SegmentationParams{}, r.ws);
  return r;
}

TEST(SegmentFeatures, CircleFitRecoversRadiusAndCentreWithoutNoise) {
  synth::Layer layer;
  layer.circles.push_back({Eigen::Vector2d(1.5, 0.0), 0.06, {Label::leg, 0}});
  const Rendered r = render_one(layer, 0.0, 1);
  ASSERT_EQ(r.ws.segments.size(), 1u);
  const Segment& s = r.ws.segments[0];
  const SegmentFeatures& f = s.features;
  EXPECT_GE(f.num_points, 8);
  EXPECT_NEAR(f.radius_m, 0.06, 0.002);
  EXPECT_LT(f.circularity_m, 0.001);
  EXPECT_NEAR(s.circle_center_m.x(), 1.5, 0.003);
  EXPECT_NEAR(s.circle_center_m.y(), 0.0, 0.003);
  // The visible arc spans nearly the full diameter; sampling loses under a beam spacing.
  EXPECT_GT(f.width_m, 0.12 - 1.5 * 0.0131);
  EXPECT_LE(f.width_m, 0.12);
  EXPECT_GT(f.linearity_m, 0.005);  // an arc is not a line
  EXPECT_GT(f.mean_curvature_1_m, 5.0);
  EXPECT_LT(f.mean_curvature_1_m, 1.0 / 0.06 * 1.2);
  // Nothing behind it: both jumps are "no return".
  EXPECT_GT(f.jump_prev_m, 5.0);
  EXPECT_GT(f.jump_next_m, 5.0);
  EXPECT_NEAR(f.range_m, 1.5 - 0.06 * std::numbers::pi / 4, 0.005);
  // Bulge beyond the chord between the outermost returns (not the diameter).
  EXPECT_GT(f.convexity_m, 0.25 * 0.06);
  EXPECT_LT(f.convexity_m, 0.6 * 0.06);
  EXPECT_NEAR(f.lateral_width_m, f.width_m, 0.002);
}

TEST(SegmentFeatures, WallIsLinearAndJumpsAreSigned) {
  synth::Layer layer;
  layer.segments.push_back({Eigen::Vector2d(3.0, -1.0), Eigen::Vector2d(3.0, 1.0), {Label::wall, 0}});
  layer.circles.push_back({Eigen::Vector2d(2.0, 0.0), 0.06, {Label::leg, 0}});
  const Rendered r = render_one(layer, 0.0, 1);
  ASSERT_EQ(r.ws.segments.size(), 3u);  // wall, leg, wall
  const Segment* leg = segment_at(r.ws, r.scan, 0.0);
  const Segment* wall = segment_at(r.ws, r.scan, 0.3);
  ASSERT_NE(leg, nullptr);
  ASSERT_NE(wall, nullptr);
  EXPECT_LT(wall->features.linearity_m, 1e-6);
  EXPECT_TRUE(!std::isfinite(wall->features.radius_m) || wall->features.radius_m > 10.0);
  EXPECT_NEAR(wall->features.width_m, 1.0 - 2.0 * std::tan(0.06 / 2.0) * 1.5, 0.1);
  // The leg stands about 1 m in front of the wall on both sides.
  EXPECT_NEAR(leg->features.jump_prev_m, 1.0, 0.1);
  EXPECT_NEAR(leg->features.jump_next_m, 1.0, 0.1);
  // The wall next to the leg has the leg in front of it: a negative jump.
  EXPECT_LT(wall->features.jump_prev_m, -0.5);
}

TEST(SegmentFeatures, JumpDistanceSplitsCloseLegsButNotASurface) {
  synth::Layer layer;
  // Two legs 0.2 m apart (centre to centre) at 1.5 m: an 8 cm gap shows the far wall.
  layer.circles.push_back({Eigen::Vector2d(1.5, 0.1), 0.06, {Label::leg, 0}});
  layer.circles.push_back({Eigen::Vector2d(1.5, -0.1), 0.06, {Label::leg, 0}});
  layer.segments.push_back({Eigen::Vector2d(4.0, -3.0), Eigen::Vector2d(4.0, 3.0), {Label::wall, 0}});
  const Rendered r = render_one(layer, 0.005, 3);
  const Segment* a = segment_at(r.ws, r.scan, std::atan2(0.1, 1.5));
  const Segment* b = segment_at(r.ws, r.scan, std::atan2(-0.1, 1.5));
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_NE(a, b);
  // Noisy range on a wall still stays one segment.
  const Segment* wall = segment_at(r.ws, r.scan, 0.5);
  ASSERT_NE(wall, nullptr);
  EXPECT_GT(wall->features.width_m, 1.0);
}

TEST(SegmentFeatures, IgnoresTheRobotsOwnPartsBelowMinRange) {
  synth::Layer layer;
  layer.circles.push_back({Eigen::Vector2d(-0.05, 0.2), 0.04, {Label::robot_part, 0}});
  layer.circles.push_back({Eigen::Vector2d(1.0, 0.0), 0.06, {Label::leg, 0}});
  const Rendered r = render_one(layer, 0.0, 1);
  ASSERT_EQ(r.ws.segments.size(), 1u);
  EXPECT_NEAR(r.ws.segments[0].features.range_m, 1.0 - 0.04, 0.02);
}

TEST(SegmentFeatures, RejectsInconsistentParams) {
  LaserScan scan;
  SegmentationWorkspace ws;
  SegmentationParams p;
  p.jump_distance_m = 0;
  EXPECT_THROW(segment_scan(scan, p, ws), std::invalid_argument);
  p = {};
  p.max_range_m = 0.1;
  EXPECT_THROW(segment_scan(scan, p, ws), std::invalid_argument);
}

// Fraction of placements of `layer_of(range, bearing, yaw)` whose segment the leg
// classifier accepts, over ranges 0.6..4 m, bearings and seeds.
template <class LayerOf>
double leg_accept_rate(LayerOf layer_of, double noise_sigma_m, int* total_out = nullptr) {
  int accepted = 0, total = 0;
  unsigned seed = 11;
  for (double range = 0.6; range <= 4.0; range += 0.2)
    for (double bearing = -1.0; bearing <= 1.0; bearing += 0.5)
      for (double yaw = 0; yaw < 1.6; yaw += 0.4) {
        const Eigen::Vector2d c = range * Eigen::Vector2d(std::cos(bearing), std::sin(bearing));
        const Rendered r = render_one(layer_of(c, yaw), noise_sigma_m, seed++);
        const Segment* s = segment_at(r.ws, r.scan, bearing);
        ++total;
        if (s && classify_leg(s->features, r.scan.angle_increment_rad, LegClassifierParams{}) ==
                     RejectReason::none)
          ++accepted;
      }
  if (total_out) *total_out = total;
  return static_cast<double>(accepted) / total;
}

TEST(LegClassifier, AcceptsLegsFromNearToFar) {
  for (double radius : {0.045, 0.055, 0.065}) {
    const double rate = leg_accept_rate(
        [&](const Eigen::Vector2d& c, double) {
          synth::Layer l;
          l.circles.push_back({c, radius, {Label::leg, 0}});
          return l;
        },
        0.01);
    EXPECT_GE(rate, 0.95) << "leg radius " << radius;
  }
}

TEST(LegClassifier, RejectsRoundAndSquareTableLegs) {
  const double round = leg_accept_rate(
      [](const Eigen::Vector2d& c, double) {
        synth::Layer l;
        l.circles.push_back({c, 0.02, {Label::table_leg, 0}});
        return l;
      },
      0.01);
  const double square = leg_accept_rate(
      [](const Eigen::Vector2d& c, double yaw) {
        synth::Layer l;
        l.add_square(c, 0.04, yaw, {Label::table_leg, 0});
        return l;
      },
      0.01);
  EXPECT_LE(round, 0.01);
  EXPECT_LE(square, 0.03);
}

TEST(LegClassifier, RejectsObstacleDisksAndWallPieces) {
  for (double radius : {0.15, 0.2, 0.3, 0.5}) {
    const double rate = leg_accept_rate(
        [&](const Eigen::Vector2d& c, double) {
          synth::Layer l;
          l.circles.push_back({c * ((c.norm() + radius) / c.norm()), radius, {Label::obstacle, 0}});
          return l;
        },
        0.01);
    EXPECT_EQ(rate, 0.0) << "disk radius " << radius;
  }
  // A 15 cm wide flat piece (door frame, box edge) faces the laser.
  const double flat = leg_accept_rate(
      [](const Eigen::Vector2d& c, double) {
        synth::Layer l;
        const Eigen::Vector2d u = c.normalized();
        const Eigen::Vector2d t(-u.y(), u.x());
        l.segments.push_back({c - 0.075 * t, c + 0.075 * t, {Label::wall, 0}});
        return l;
      },
      0.01);
  // With 1 cm range noise a short flat piece is only partly separable from a 9 cm leg
  // (their bulges differ by about the noise); measured ~0.6. Such pieces only occur
  // as wall ends, which the tracker does not pair into people.
  EXPECT_LE(flat, 0.7);
}

TEST(LegClassifier, ReportsTheReason) {
  SegmentFeatures f;
  f.num_points = 2;
  EXPECT_EQ(classify_leg(f, 0.01, {}), RejectReason::too_few_points);
  f.num_points = 10;
  f.range_m = 1.0;
  f.width_m = f.lateral_width_m = 0.03;
  EXPECT_EQ(classify_leg(f, 0.0087, {}), RejectReason::too_narrow);
  f.width_m = f.lateral_width_m = 0.4;
  EXPECT_EQ(classify_leg(f, 0.0087, {}), RejectReason::too_wide);
  f.width_m = f.lateral_width_m = 0.11;
  f.radius_m = 2.0;
  EXPECT_EQ(classify_leg(f, 0.0087, {}), RejectReason::not_round);
  f.radius_m = 0.055;
  f.convexity_m = -0.01;  // concave: the middle is farther than the ends
  EXPECT_EQ(classify_leg(f, 0.0087, {}), RejectReason::not_round);
  f.convexity_m = 0.043;
  f.jump_prev_m = f.jump_next_m = -0.5;
  EXPECT_EQ(classify_leg(f, 0.0087, {}), RejectReason::not_foreground);
  f.jump_next_m = 2.0;
  EXPECT_EQ(classify_leg(f, 0.0087, {}), RejectReason::none);
  EXPECT_STREQ(to_string(RejectReason::too_narrow), "too_narrow");
  EXPECT_STREQ(to_string(RejectReason::too_deep), "too_deep");
  // A wall seen at a grazing angle: narrow across the line of sight, long along it.
  f.lateral_width_m = 0.08;
  f.depth_extent_m = 0.3;
  EXPECT_EQ(classify_leg(f, 0.0087, {}), RejectReason::too_deep);
}

TEST(TrunkClassifier, AcceptsTrunksAndRejectsWallsAndLegs) {
  const synth::ScannerModel model = synth::chest_scanner();
  int trunks = 0, trunks_ok = 0, walls_ok = 0, legs_ok = 0, n = 0;
  unsigned seed = 5;
  for (double range = 0.8; range <= 4.0; range += 0.4)
    for (double yaw = 0; yaw < 3.2; yaw += 0.4) {
      ++n;
      const Eigen::Vector2d c(range, 0.2);
      const double bearing = std::atan2(c.y(), c.x());
      auto classify_at = [&](const synth::Layer& l) {
        std::mt19937 rng(seed++);
        LaserScan scan;
        synth::render(l, Eigen::Isometry2d::Identity(), model, 0, rng, scan);
        SegmentationWorkspace ws;
        segment_scan(scan, SegmentationParams{.jump_distance_m = 0.15, .min_range_m = 0.3}, ws);
        const Segment* s = segment_at(ws, scan, bearing);
        return s && classify_trunk(s->features, scan.angle_increment_rad, {}) == RejectReason::none;
      };
      synth::Layer trunk, wall, leg;
      trunk.ellipses.push_back({c, 0.12, 0.2, yaw, {Label::trunk, 0}});
      const Eigen::Vector2d u = c.normalized(), t(-u.y(), u.x());
      wall.segments.push_back({c - 0.8 * t, c + 0.8 * t, {Label::wall, 0}});
      leg.circles.push_back({c, 0.055, {Label::leg, 0}});
      ++trunks;
      trunks_ok += classify_at(trunk);
      walls_ok += classify_at(wall);
      legs_ok += classify_at(leg);
    }
  EXPECT_GE(static_cast<double>(trunks_ok) / trunks, 0.95);
  EXPECT_EQ(walls_ok, 0);
  EXPECT_EQ(legs_ok, 0);
}

}  // namespace
}  // namespace cocarry::people
