#pragma once
// The carry task's start condition: "a confirmed person is standing at the far side of
// the table" (in the RoboCup demonstration the robot waited behind the table until its
// partner appeared in front of it).
//
// Table frame as in the simulator's ground truth: origin at the top's centre, x along
// the long side from the robot's end (x < 0) to the partner's end (x > 0), y along the
// short side. The region is a box beyond the partner's end of the table.

#include <optional>
#include <vector>

#include "core/people/person_tracker.hpp"

namespace cocarry::people {

struct PartnerRegionParams {
  double table_length_m = 1.0;    // along the table's x
  double table_width_m = 0.6;     // along the table's y
  double min_gap_m = 0.0;         // region starts this far beyond the table's +x edge
  double depth_m = 1.0;           // and extends this far further out
  double lateral_margin_m = 0.3;  // beyond the table's half width on each side
  double max_speed_m_s = 0.3;     // a person walking through is not waiting for us
  double min_confidence = 0.5;
};

struct PartnerCandidate {
  int track_id = 0;
  Eigen::Vector2d position_table_m = Eigen::Vector2d::Zero();  // in the table frame
  double distance_to_table_edge_m = 0;                         // along the table's x
};

// The confirmed track inside the region that is closest to the table's +x edge, or
// nothing. T_odom_table: the table's planar pose in the tracks' (odometry) frame.
// Throws std::invalid_argument for non-positive table sizes or depth.
std::optional<PartnerCandidate> find_partner_at_far_side(const std::vector<PersonTrack>& tracks,
                                                         const Eigen::Isometry2d& T_odom_table,
                                                         const PartnerRegionParams& params = {});

}  // namespace cocarry::people
