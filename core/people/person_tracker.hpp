#pragma once
// Multi-hypothesis person tracker fusing legs (base laser, ~0.24 m) and trunks (chest
// laser), after the paper's section V.A and the ROS leg_detector (REFERENCE.md).
//
// Every hypothesis is a constant-velocity Kalman filter on the person's floor position
// in the odometry frame. Each cycle (one scan pair):
//   1. predict all hypotheses to the scan time;
//   2. trunks update hypotheses by global-nearest-neighbour association (Mahalanobis
//      gate);
//   3. legs are assigned to hypotheses by the same rule, at most two per hypothesis and
//      only if the two are within max_leg_pair_distance_m of each other; a hypothesis
//      with two legs gets their midpoint as a precise measurement, with one leg a loose
//      one (a leg is up to ~0.3 m from the body centre while walking);
//   4. leftover legs are paired (nearest first, within max_leg_pair_distance_m) and each
//      pair, or a leftover trunk with a leftover leg under it, starts a tentative
//      hypothesis; single legs and lone trunks never start one (tall obstacle disks
//      look like trunks, isolated posts like legs);
//   5. confidence rises with each update and decays while unseen; a hypothesis is
//      confirmed once legs were associated in confirm_hits consecutive cycles (with
//      enough confidence), and deleted when unseen for max_unseen_s (tentative ones
//      sooner), when it duplicates an older one, or when no leg was associated for
//      max_unseen_legs_s (tentative) / max_unseen_legs_confirmed_s (confirmed): a trunk
//      alone, e.g. a tall pillar, does not make a person, but it carries a confirmed
//      person whose legs hide briefly behind a table leg. A confirmed hypothesis hidden
//      behind something nearer in the base scan (occluded) coasts longer, max_occluded_s:
//      a passer-by walking behind the partner reappears under the same id.
// No allocation in steady state: all buffers are reserved at construction.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/devices/devices.hpp"
#include "core/people/detection.hpp"
#include "core/people/segments.hpp"

namespace cocarry::people {

struct PersonTrackerParams {
  SegmentationParams base_segmentation;
  SegmentationParams chest_segmentation{.jump_distance_m = 0.15,
                                        .jump_angle_factor = 3.0,
                                        .min_range_m = 0.3,
                                        .max_range_m = 8.0,
                                        .min_points = 3};
  LegClassifierParams legs;
  TrunkClassifierParams trunks;

  double max_leg_pair_distance_m = 0.8;  // legs of one person (stride included)
  double accel_noise_m_s2 = 2.0;         // white acceleration noise (std dev per sqrt(s))
  double leg_pair_sigma_m = 0.08;        // midpoint of two legs vs body centre
  double single_leg_sigma_m = 0.20;      // one leg vs body centre
  double trunk_sigma_m = 0.07;           // trunk axis vs body centre
  double gate_chi2 = 9.21;               // 99 % of a 2-dof chi-square
  // Hard gates on top of the Mahalanobis one: a hypothesis coasting unseen has a wide
  // covariance and would otherwise grab clutter far away.
  double max_leg_distance_m = 0.7;    // leg to predicted body centre
  double max_trunk_distance_m = 0.5;  // trunk to predicted body centre
  double initial_position_sigma_m = 0.15;
  double initial_velocity_sigma_m_s = 1.0;
  double max_speed_m_s = 2.5;  // velocity estimate is clamped to this

  int confirm_hits = 3;
  double confirm_confidence = 0.5;
  double initial_confidence = 0.3;
  double pair_gain = 0.4;           // confidence gain per update with two legs or a trunk
  double single_gain = 0.15;        // ... with one leg only
  double confidence_decay_s = 0.5;  // e-folding time of confidence while unseen
  double max_unseen_s = 0.5;        // confirmed hypotheses
  double max_unseen_legs_s = 1.0;   // tentative, no leg for this long: deleted
  double max_unseen_legs_confirmed_s = 2.0;
  double tentative_max_unseen_s = 0.2;
  // A confirmed hypothesis that went unseen because something nearer hides it in the base
  // scan (someone walking behind another person or a pillar: at least occlusion_fraction
  // of the beams within occlusion_half_width_m of it return occlusion_margin_m nearer)
  // coasts up to max_occluded_s instead of max_unseen_s.
  double max_occluded_s = 1.5;
  double occlusion_margin_m = 0.3;
  double occlusion_half_width_m = 0.15;
  double occlusion_fraction = 0.5;
  double merge_distance_m = 0.25;  // two hypotheses closer than this are one person
  // A new hypothesis needs this much room from existing ones (else its legs are
  // probably an existing person's, poorly predicted).
  double new_track_min_separation_m = 0.5;
  double trunk_leg_max_distance_m = 0.5;  // lone trunk + leg that may start a hypothesis

  int max_tracks = 32;
  int max_detections = 128;  // per scan, for preallocation only (more still work)
};

// Planar transforms: T_a_b maps points from frame b to frame a.
using Transform2 = Eigen::Isometry2d;

struct PeopleInput {
  const LaserScan* base_scan = nullptr;   // base laser; nullptr if none this cycle
  const LaserScan* chest_scan = nullptr;  // chest laser (trunks); nullptr if none
  Odometry odometry;                      // base pose in the odometry frame at the scan time
  Transform2 T_base_base_laser = Transform2::Identity();
  Transform2 T_base_chest_laser = Transform2::Identity();  // changes with torso yaw
};

struct PersonTrack {
  int id = 0;                                                // unique over the tracker's life, never reused
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();      // odometry frame
  Eigen::Vector2d velocity_m_s = Eigen::Vector2d::Zero();    // odometry frame
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Identity();  // of (x, y, vx, vy), SI units
  double confidence = 0;                                     // 0..1
  bool confirmed = false;
  int hits = 0;        // cycles with any associated detection
  int leg_hits = 0;    // cycles with at least one associated leg
  int leg_streak = 0;  // consecutive such cycles up to the last one
  double first_seen_s = 0, last_seen_s = 0, last_leg_seen_s = 0;
  int legs_this_cycle = 0;  // 0, 1 or 2 legs associated in the last update
  bool trunk_this_cycle = false;
  bool occluded = false;  // unseen in the last update and hidden behind something nearer
};

struct PeopleOutput {
  double stamp_s = 0;
  std::vector<PersonTrack> tracks;             // all hypotheses (check `confirmed`)
  std::vector<Eigen::Vector2d> legs_odom_m;    // this cycle's leg detections
  std::vector<Eigen::Vector2d> trunks_odom_m;  // this cycle's trunk detections
};

class PersonTracker {
 public:
  // Throws std::invalid_argument for inconsistent parameters (naming the value).
  explicit PersonTracker(const PersonTrackerParams& params = {});

  // One cycle. The output's vectors are cleared and refilled (no allocation once they
  // have reached capacity; reserve_output() gives them that up front).
  void update(const PeopleInput& input, PeopleOutput& output);
  void reserve_output(PeopleOutput& output) const;
  void reset();

  const std::vector<PersonTrack>& tracks() const { return tracks_; }
  const PersonTrackerParams& params() const { return params_; }
  // The base laser's segments of the last cycle (for telemetry and tests).
  const SegmentationWorkspace& base_segments() const { return base_ws_; }
  const SegmentationWorkspace& chest_segments() const { return chest_ws_; }

 private:
  struct Candidate {  // a gated (track, detection) pair and its squared Mahalanobis distance
    double cost;
    int track, detection;
  };

  void predict(double dt_s);
  void kalman_update(PersonTrack& track, const Eigen::Vector2d& z, double sigma_m) const;
  double mahalanobis2(const PersonTrack& track, const Eigen::Vector2d& z, double sigma_m) const;
  void associate_trunks(double stamp_s);
  void associate_legs(double stamp_s);
  void start_tracks(double stamp_s);
  void start_track(const Eigen::Vector2d& position, double stamp_s);
  void prune(double stamp_s);
  // Whether the base scan's beams toward p_odom return from something nearer.
  bool occluded(const Eigen::Vector2d& p_odom, const LaserScan& scan, const Transform2& T_laser_odom) const;

  PersonTrackerParams params_;
  std::vector<PersonTrack> tracks_;
  int next_id_ = 1;
  double last_stamp_s_ = 0;
  bool has_stamp_ = false;

  SegmentationWorkspace base_ws_, chest_ws_;
  std::vector<Detection> leg_detections_, trunk_detections_;
  std::vector<Eigen::Vector2d> legs_, trunks_;  // odometry frame
  std::vector<char> leg_used_, trunk_used_;
  std::vector<Candidate> candidates_;
  std::vector<int> track_leg_a_, track_leg_b_;  // per track: assigned legs (-1 = none)
  std::vector<char> track_updated_;
};

}  // namespace cocarry::people
