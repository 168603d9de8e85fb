#pragma once
// Laser scan segmentation by jump distance and geometric segment features (after the
// ROS leg_detector's feature set; REFERENCE.md "People tracking").
//
// A segment is a run of consecutive valid returns whose neighbouring points lie closer
// than a jump threshold. Points are in the scanner's frame (x forward, y left), metres.
// Nothing here allocates once the caller's SegmentationWorkspace has grown to the
// largest scan it sees (buffers are reused from call to call).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/devices/devices.hpp"

namespace cocarry::people {

struct SegmentationParams {
  // Two neighbouring returns belong to one segment when their distance is below
  // max(jump_distance_m, jump_angle_factor * range * angle_increment): the second term
  // keeps far, sparsely sampled objects from falling apart.
  double jump_distance_m = 0.10;
  double jump_angle_factor = 3.0;
  // Returns closer than this are ignored (the robot's own parts next to the scanner);
  // the carried table's near legs, ~0.3 m away, are left to the classifier.
  double min_range_m = 0.25;
  double max_range_m = 8.0;  // returns farther away are treated as "no return"
  int min_points = 2;        // shorter segments are dropped
};

// Geometric features of one segment: leg_detector's 14 (its "speed" feature is
// replaced by the range, which makes thresholds range-aware) plus three.
struct SegmentFeatures {
  int num_points = 0;
  double std_dev_m = 0;              // rms distance of points from their centroid
  double avg_median_dev_m = 0;       // mean distance of points from the middle one (beam order)
  double jump_prev_m = 0;            // range step to the previous beam (+ = it is farther)
  double jump_next_m = 0;            // range step to the next beam (+ = it is farther)
  double width_m = 0;                // first to last point
  double linearity_m = 0;            // rms residual of the total-least-squares line
  double circularity_m = 0;          // rms residual of the algebraic circle fit
  double radius_m = 0;               // circle-fit radius (+inf when collinear)
  double boundary_length_m = 0;      // sum of consecutive point distances
  double boundary_regularity_m = 0;  // std dev of consecutive point distances
  double mean_curvature_1_m = 0;     // mean Menger curvature of consecutive triples
  double mean_angular_diff_rad = 0;  // mean turning angle along the boundary
  double range_m = 0;                // centroid distance from the scanner
  // More that separate round from flat and are robust to range noise:
  double lateral_width_m = 0;  // first to last point across the line of sight
  double depth_extent_m = 0;   // first to last point along the line of sight
  // Mean range of the outer thirds minus that of the middle third: how much the
  // middle bulges toward the scanner (circle of radius r: ~0.35 r; flat: ~0).
  double convexity_m = 0;
};

struct Segment {
  int first = 0;  // beam index of the first point
  int last = 0;   // beam index of the last point (inclusive)
  Eigen::Vector2d centroid_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d circle_center_m = Eigen::Vector2d::Zero();
  SegmentFeatures features;
};

// Reusable buffers; keep one per scanner.
struct SegmentationWorkspace {
  std::vector<Eigen::Vector2d> points_m;  // per beam; NaN for no return
  std::vector<Segment> segments;
};

// Splits `scan` into segments and computes their features into workspace.segments.
// Throws std::invalid_argument when params are inconsistent (configuration error).
void segment_scan(const LaserScan& scan, const SegmentationParams& params, SegmentationWorkspace& workspace);

// Features of the points [first, last] of workspace.points_m (all valid), with the
// ranges of the beams just outside the run for the jump features (+inf = no return).
SegmentFeatures compute_segment_features(const Eigen::Vector2d* points, int count, double range_before_m,
                                         double range_after_m, Eigen::Vector2d* circle_center_m = nullptr);

}  // namespace cocarry::people
