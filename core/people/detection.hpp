#pragma once
// Leg and trunk detection from laser segments with hand-tuned, range-aware thresholds.
//
// Why hand-tuned rather than leg_detector's random forest: the few discriminating
// quantities are physical (a shin at 0.24 m is 8-14 cm wide and round; table legs are
// 4 cm posts, obstacle disks >= 30 cm across, walls straight or, seen at a grazing
// angle, deep along the line of sight), so explicit bounds on width, depth and
// circle-fit radius separate them with rates that bench_people measures (per segment
// class), every rejection has a readable reason, and nothing has to be trained.
//
// Widths are measured across the line of sight (insensitive to range noise) and
// corrected for sampling: the first and last returns lie on average half a beam
// spacing inside the object's silhouette on each side, so one beam spacing
// (range * angle increment) is added before comparing with physical sizes.
// Roundness: with enough points, the circle-fit radius must be plausible and the
// middle must not be farther than the ends (a circle bulges by ~0.35 r toward the
// scanner; with 1 cm range noise a short flat piece is not reliably told from a 9 cm
// leg by its bulge, so the leg default only rejects concave shapes).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/people/segments.hpp"

namespace cocarry::people {

enum class RejectReason : std::uint8_t {
  none,  // accepted
  too_few_points,
  too_far,
  too_narrow,      // e.g. table legs (4 cm posts)
  too_wide,        // e.g. obstacle disks, walls, two people
  not_round,       // circle fit radius out of range, or concave
  not_foreground,  // both neighbours nearer: a visible gap in something, not an object
  too_deep,        // ends far apart along the line of sight: a wall seen at a grazing angle
};

const char* to_string(RejectReason reason);

struct LegClassifierParams {
  int min_points = 3;
  double max_range_m = 6.0;
  double min_width_m = 0.065;       // corrected width; above a 4 cm post's diagonal (5.7 cm)
  double max_width_m = 0.25;        // one shin, possibly with trousers; 30+ cm disks fail
  double max_depth_extent_m = 0.1;  // a round object's ends are at about the same range
  // The circle fit is trusted from this many points on (fewer points: width only).
  int radius_check_min_points = 6;
  double min_radius_m = 0.025;
  double max_radius_m = 0.16;
  int convexity_check_min_points = 5;
  double min_convexity_ratio = 0.0;  // convexity / corrected width (circle: ~0.15-0.2)
  // At least one side must step back by this much (a free-standing object).
  double min_foreground_jump_m = 0.03;
  // Distance from the centroid of the visible arc to the leg's axis (pi/4 r for
  // beams uniform across a circle of r = 5.5 cm).
  double center_offset_m = 0.043;
};

struct TrunkClassifierParams {
  int min_points = 4;
  double max_range_m = 6.0;
  double min_width_m = 0.20;  // corrected width of a torso seen from any side
  double max_width_m = 0.65;
  // A torso seen obliquely from nearby, with an arm on each side: up to ~0.4 m deep.
  double max_depth_extent_m = 0.4;
  int radius_check_min_points = 6;
  double min_radius_m = 0.08;
  double max_radius_m = 0.70;  // a flat wall piece fits a much larger circle
  int convexity_check_min_points = 6;
  // Not "convex" as for legs: a person whose hands are in front of or behind them (holding
  // the table behind their back while leading it) shows the arms nearer than the chest or
  // back at the chest laser's height, slightly concave (rendered scans: down to -0.14 x
  // width). Flat walls still fail the circle-fit radius, but some wall corners now pass
  // (bench_people, synthetic scans: 4 % of wall segments, was 0.25 %); acceptable because
  // a lone trunk never starts a track.
  double min_convexity_ratio = -0.15;
  double min_foreground_jump_m = 0.05;
  double center_offset_m = 0.08;  // pi/4 of a torso's half depth (~0.1 m)
};

// angle_increment_rad: the scan's beam spacing (sign ignored).
RejectReason classify_leg(const SegmentFeatures& f, double angle_increment_rad, const LegClassifierParams& p);
RejectReason classify_trunk(const SegmentFeatures& f, double angle_increment_rad,
                            const TrunkClassifierParams& p);

// One detected leg or trunk in the scanner's frame.
struct Detection {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // estimated axis of leg / trunk
  double width_m = 0;                                    // corrected width
  int segment = 0;                                       // index into the segments
};

// Detections among already computed segments (positions pushed from the arc's centroid
// to the estimated axis). `out` is cleared first; no allocation once it has capacity.
void detect_legs(const std::vector<Segment>& segments, double angle_increment_rad,
                 const LegClassifierParams& p, std::vector<Detection>& out);
void detect_trunks(const std::vector<Segment>& segments, double angle_increment_rad,
                   const TrunkClassifierParams& p, std::vector<Detection>& out);

}  // namespace cocarry::people
