#pragma once
// What one carry trial measured (scored from simulator ground truth, never fed back to
// the robot), and the paper's Table I layout over several trials.

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace cocarry::sim {

inline constexpr double kNotReached = std::numeric_limits<double>::quiet_NaN();

struct PhaseInterval {
  std::string phase;
  double start_s = 0;  // sim time
  double end_s = 0;
};

struct TrialCollision {
  double t_s = 0;
  std::string body;   // "robot", "table" or "human"
  std::string other;  // "wall 3", "obstacle 1"
  double x_m = 0, y_m = 0;
};

struct TrackerStats {
  int frames = 0;
  int lost_frames = 0;
  int relocalizations = 0;
  int global_registrations = 0;  // poses found by global registration and taken
  double ms_mean = 0;
  double ms_p95 = 0;
};

struct TrialResult {
  std::string parcours;
  std::uint64_t seed = 0;
  bool success = false;
  std::string failure;  // why it failed; empty on success
  // From the human's first step; kNotReached (NaN) when never reached.
  std::vector<std::string> waypoint_names;
  std::vector<double> waypoint_times_s;
  double goal_time_s = kNotReached;
  std::array<double, 4> goal_leg_errors_m{kNotReached, kNotReached, kNotReached, kNotReached};
  std::vector<TrialCollision> collisions;
  double peak_force_n = 0;  // human-table interaction force
  double mean_force_n = 0;
  double hand_grasp_error_m = kNotReached;  // robot hands vs grasp points at lift time
  std::vector<PhaseInterval> phases;
  double sim_time_s = 0;
  double wall_time_s = 0;  // of the trial itself, without learning or loading the table model
  TrackerStats tracker;
};

// One column of Table I (a waypoint or the goal).
struct DurationColumn {
  std::string name;
  std::vector<double> values_s;  // per trial, NaN when not reached
  double mean_s = kNotReached;   // over reached trials
  double std_s = kNotReached;    // sample standard deviation (n - 1), as the paper's
  // The paper's figures for this column, when the parcours is one of the paper's.
  std::vector<double> paper_values_s;
  double paper_mean_s = kNotReached;
  double paper_std_s = kNotReached;
};

struct ExperimentSummary {
  std::string parcours;
  int trials = 0;
  int successes = 0;
  std::vector<std::uint64_t> seeds;
  std::vector<DurationColumn> columns;  // waypoints in order, then "goal"
  double peak_force_max_n = 0;
  double mean_force_mean_n = 0;
  double real_time_factor = 0;  // total sim time / total wall time
};

ExperimentSummary summarize_experiment(const std::string& parcours, const std::vector<TrialResult>& trials);

// Table I as text: one row per trial, then mean and std, with the paper's columns
// beside ours when the parcours is one of the paper's.
std::string format_table_one(const ExperimentSummary& summary);

}  // namespace cocarry::sim
