#include "core/people/detection.hpp"

#include <cmath>

namespace cocarry::people {
namespace {

struct Bounds {
  int min_points;
  double max_range_m, min_width_m, max_width_m, max_depth_extent_m;
  int radius_check_min_points;
  double min_radius_m, max_radius_m;
  int convexity_check_min_points;
  double min_convexity_ratio, min_foreground_jump_m;
};

double corrected_width(const SegmentFeatures& f, double angle_increment_rad) {
  return f.lateral_width_m + f.range_m * std::abs(angle_increment_rad);
}

RejectReason classify(const SegmentFeatures& f, double angle_increment_rad, const Bounds& b) {
  if (f.num_points < b.min_points) return RejectReason::too_few_points;
  if (f.range_m > b.max_range_m) return RejectReason::too_far;
  const double width = corrected_width(f, angle_increment_rad);
  if (width < b.min_width_m) return RejectReason::too_narrow;
  if (width > b.max_width_m) return RejectReason::too_wide;
  if (f.depth_extent_m > b.max_depth_extent_m) return RejectReason::too_deep;
  if (f.num_points >= b.radius_check_min_points &&
      !(f.radius_m >= b.min_radius_m && f.radius_m <= b.max_radius_m))
    return RejectReason::not_round;
  if (f.num_points >= b.convexity_check_min_points && f.convexity_m < b.min_convexity_ratio * width)
    return RejectReason::not_round;
  if (f.jump_prev_m < b.min_foreground_jump_m && f.jump_next_m < b.min_foreground_jump_m)
    return RejectReason::not_foreground;
  return RejectReason::none;
}

template <class Params>
Bounds bounds_of(const Params& p) {
  Bounds b;
  b.min_points = p.min_points;
  b.max_range_m = p.max_range_m;
  b.min_width_m = p.min_width_m;
  b.max_width_m = p.max_width_m;
  b.max_depth_extent_m = p.max_depth_extent_m;
  b.radius_check_min_points = p.radius_check_min_points;
  b.min_radius_m = p.min_radius_m;
  b.max_radius_m = p.max_radius_m;
  b.convexity_check_min_points = p.convexity_check_min_points;
  b.min_convexity_ratio = p.min_convexity_ratio;
  b.min_foreground_jump_m = p.min_foreground_jump_m;
  return b;
}

void detect(const std::vector<Segment>& segments, double angle_increment_rad, const Bounds& b,
            double center_offset_m, std::vector<Detection>& out) {
  out.clear();
  for (int i = 0; i < static_cast<int>(segments.size()); ++i) {
    const Segment& s = segments[i];
    if (classify(s.features, angle_increment_rad, b) != RejectReason::none) continue;
    Detection& d = out.emplace_back();
    const double r = s.centroid_m.norm();
    d.position_m = r > 1e-9 ? Eigen::Vector2d(s.centroid_m * ((r + center_offset_m) / r)) : s.centroid_m;
    d.width_m = corrected_width(s.features, angle_increment_rad);
    d.segment = i;
  }
}

}  // namespace

const char* to_string(RejectReason reason) {
  switch (reason) {
    case RejectReason::none:
      return "none";
    case RejectReason::too_few_points:
      return "too_few_points";
    case RejectReason::too_far:
      return "too_far";
    case RejectReason::too_narrow:
      return "too_narrow";
    case RejectReason::too_wide:
      return "too_wide";
    case RejectReason::not_round:
      return "not_round";
    case RejectReason::not_foreground:
      return "not_foreground";
    case RejectReason::too_deep:
      return "too_deep";
  }
  return "unknown";
}

RejectReason classify_leg(const SegmentFeatures& f, double angle_increment_rad,
                          const LegClassifierParams& p) {
  return classify(f, angle_increment_rad, bounds_of(p));
}

RejectReason classify_trunk(const SegmentFeatures& f, double angle_increment_rad,
                            const TrunkClassifierParams& p) {
  return classify(f, angle_increment_rad, bounds_of(p));
}

void detect_legs(const std::vector<Segment>& segments, double angle_increment_rad,
                 const LegClassifierParams& p, std::vector<Detection>& out) {
  detect(segments, angle_increment_rad, bounds_of(p), p.center_offset_m, out);
}

void detect_trunks(const std::vector<Segment>& segments, double angle_increment_rad,
                   const TrunkClassifierParams& p, std::vector<Detection>& out) {
  detect(segments, angle_increment_rad, bounds_of(p), p.center_offset_m, out);
}

}  // namespace cocarry::people
