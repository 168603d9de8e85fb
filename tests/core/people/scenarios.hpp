#pragma once
// Test-only scene sequences for the people tests and bench_people: a partner (who
// carries the table with the robot or walks up to it), passers-by, and the hard
// negatives (table legs, obstacle disks, a tall pillar, walls, the robot's own parts).

#include <Eigen/Geometry>
#include <random>
#include <string>
#include <vector>

#include "core/devices/devices.hpp"
#include "core/people/person_tracker.hpp"
#include "tests/core/people/scan_synth.hpp"

namespace cocarry::people::synth {

struct Scenario {
  std::string name;
  double duration_s = 10;
  double rate_hz = 25;  // the simulated S300's scan rate
  Path robot_path;      // base pose follows the path's heading
  // Table: either carried (rigid in the robot frame) or standing in the world.
  bool table_carried = false;
  Eigen::Isometry2d T_world_table = Eigen::Isometry2d::Identity();  // if not carried
  bool square_table_legs = false;
  std::vector<WalkingPerson> people;
  int partner_id = 1;
  std::vector<Circle> obstacles;  // disks below the chest laser
  std::vector<Circle> pillars;    // tall: both lasers see them
  std::vector<LineSegment> walls;
  // Odometry frame vs world (the robot's odometry starts wherever it was switched on)
  // and a slow yaw drift of odometry about the world origin (rad/s).
  Eigen::Isometry2d T_odom_world = Eigen::Isometry2d::Identity();
  double odom_yaw_drift_rad_s = 0;
  ScannerModel base_model;
  ScannerModel chest_model = chest_scanner();
};

inline const Eigen::Isometry2d kT_base_base_laser = Eigen::Translation2d(0.2, 0.0) * Eigen::Rotation2Dd(0.0);
inline const Eigen::Isometry2d kT_base_chest_laser =
    Eigen::Translation2d(0.05, 0.0) * Eigen::Rotation2Dd(0.0);
// Robot base centre 0.85 m behind the table centre, holding its -x end.
inline const Eigen::Isometry2d kT_base_table = Eigen::Translation2d(0.85, 0.0) * Eigen::Rotation2Dd(0.0);
constexpr double kTableLength_m = 1.0, kTableWidth_m = 0.6, kTableLegInset_m = 0.05;

constexpr double kEvaluationRange_m = 5.0;

struct PersonTruth {
  int id = 0;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();    // odometry frame (as the tracks)
  Eigen::Vector2d velocity_m_s = Eigen::Vector2d::Zero();  // odometry frame
  int leg_beams = 0;                                       // base-laser beams on its legs
  int trunk_beams = 0;                                     // chest-laser beams on its trunk
  double range_m = 0;                                      // from the base laser
  // Scored as a person to detect: legs in view and within the evaluation range (the
  // leg classifier's 6 m limit minus a margin). Others are neither hits nor misses.
  bool visible() const { return leg_beams >= 3 && range_m <= kEvaluationRange_m; }
};

struct Frame {
  double stamp_s = 0;
  Odometry odometry;  // the base pose in the odometry frame
  Eigen::Isometry2d T_odom_world = Eigen::Isometry2d::Identity();
  Eigen::Isometry2d T_world_base = Eigen::Isometry2d::Identity();
  Eigen::Isometry2d T_world_table = Eigen::Isometry2d::Identity();
  Eigen::Isometry2d T_odom_table = Eigen::Isometry2d::Identity();
  LaserScan base_scan, chest_scan;
  std::vector<Tag> base_tags, chest_tags;
  std::vector<PersonTruth> people;
  Layer base_layer, chest_layer;  // scratch
};

// The frames of a scenario are k / rate_hz, k = 0, 1, ...
int frame_count(const Scenario& s);
void render_frame(const Scenario& s, int k, std::mt19937& rng, Frame& frame);

// The named scenarios of bench_people (and the tests): "approach", "carry_straight",
// "carry_turn", "crossing".
std::vector<Scenario> standard_scenarios();

// Confirmed track id matched to each person (-1 = none): greedy nearest pairs within
// max_distance_m, each track used once.
std::vector<int> match_people(const std::vector<PersonTruth>& people, const std::vector<PersonTrack>& tracks,
                              double max_distance_m);

}  // namespace cocarry::people::synth
