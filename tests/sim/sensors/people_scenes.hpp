#pragma once
// Test-only people scenes in the simulated world, for bench_people and the tests: the
// World (guide, passers-by, table, obstacles, walls, the robot) rendered through
// WorldScene and the real LaserRenderer (S300 on the base, chest laser, with their
// range noise), with per-beam ground-truth labels and the people's true positions in
// the robot's odometry frame. The tracker gets device data only (scans, odometry,
// extrinsics from the joint encoders); the labels and positions are for scoring.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/people/person_tracker.hpp"
#include "sim/world/world.hpp"
#include "tests/core/people/scenarios.hpp"

namespace cocarry::sim::testing {

struct PeopleScene {
  std::string name;
  Parcours parcours;  // with its passers-by and the guide's arrival
  WorldParams world;
  bool carry = false;  // an ideal passive follower carries the table with the guide; else the robot stands
  double duration_s = 10;
  double scan_rate_hz = 25;  // one scan pair (base + chest) per base-laser scan
};

// Person ids in PersonTruth: the guide (the partner) is 1, passers_by[i] is 2 + i.
inline constexpr int kGuideId = 1;

// "rendered_wait": the robot waits 2.25 m behind the table; the guide walks in and stops
//   at the far end; a passer-by crosses between robot and guide, another behind the guide.
// "rendered_crossing": the guide stands at the table; two passers-by cross each other
//   between robot and table, occluding the guide.
// "rendered_carry": parcours 1 carried to its goal; passers-by cross in front of the
//   guide and walk past the other way.
std::vector<PeopleScene> rendered_people_scenes();
PeopleScene rendered_people_scene(const std::string& name);  // throws std::invalid_argument

class PeopleSceneRun {
 public:
  PeopleSceneRun(const PeopleScene& scene, std::uint64_t seed);
  ~PeopleSceneRun();

  // Advances the world to the next scan time and renders the scan pair; false once the
  // scene's duration has passed.
  bool next();

  int frame() const { return frame_; }  // index of the current scan pair
  double stamp_s() const;
  const people::PeopleInput& input() const { return input_; }
  const std::vector<people::synth::PersonTruth>& people() const { return people_; }
  const std::vector<people::synth::Tag>& base_tags() const { return base_tags_; }
  const std::vector<people::synth::Tag>& chest_tags() const { return chest_tags_; }
  const LaserScan& base_scan() const { return base_scan_; }
  const LaserScan& chest_scan() const { return chest_scan_; }
  const WorldGroundTruth& truth() const { return truth_; }
  // The standing (or carried) table's true pose in the robot's odometry frame, in the
  // table frame of core/people/partner_region.hpp (scoring only).
  const Eigen::Isometry2d& T_odom_table() const { return T_odom_table_; }
  const World& world() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  PeopleScene scene_;
  int frame_ = -1;
  LaserScan base_scan_, chest_scan_;
  people::PeopleInput input_;
  WorldGroundTruth truth_;
  std::vector<people::synth::PersonTruth> people_;
  Eigen::Isometry2d T_odom_table_ = Eigen::Isometry2d::Identity();
  std::vector<people::synth::Tag> base_tags_, chest_tags_;
};

}  // namespace cocarry::sim::testing
