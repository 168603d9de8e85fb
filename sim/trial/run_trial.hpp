#pragma once
// One carry trial: a world of its own (parcours, robot, table, human), the ray-cast
// sensors, and the robot loop (core's CarryRobot) that sees only the devices. Runs as
// fast as the machine allows or paced to the wall clock; a seed and the configuration
// fix the result.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>

#include "core/task/carry_robot.hpp"
#include "core/task/robot_runner.hpp"
#include "sim/trial/trial_result.hpp"
#include "sim/world/world.hpp"

namespace cocarry::sim {

// A staged sensor fault: the camera's lens is covered (black frames without depth) for
// duration_s, from start_s after the human's first step (from_walk_start) or after the
// trial's start. duration_s = 0: no outage.
struct CameraOutage {
  double start_s = 0;
  double duration_s = 0;
  bool from_walk_start = true;
};

struct TrialConfig {
  // What the robot brings to every trial (both required): its description (URDF) and the
  // table's learned model; shared read-only by trials run in parallel.
  std::shared_ptr<const hw::RobotDescription> robot_description;
  std::shared_ptr<const ObjectModel> table_model;
  Parcours parcours;
  std::uint64_t seed = 1;
  WorldParams world;       // its seed is replaced by `seed`
  CarryRobotParams robot;  // the task waits for its partner, as in the RoboCup demo
  double control_rate_hz = 100.0;
  double camera_rate_hz = 20.0;
  int camera_width = 160, camera_height = 120;
  // Exposure to delivery [s], in [0, 1 / camera_rate_hz]; default one frame period, as a
  // Kinect delivers. The next frame renders on a thread of its own meanwhile.
  std::optional<double> camera_latency_s;
  double max_sim_time_s = 400.0;  // the trial fails when it takes longer
  double pace = 0.0;              // 0: as fast as possible; 1: real time; 2: twice as fast ...
  double telemetry_rate_hz = 20.0;
  // Rows per second of robot time of TrialResult::trace (trial_trace.hpp); 0: no trace.
  // Reading the state for it changes nothing the robot or the world does.
  double trace_rate_hz = 10.0;
  int render_threads = 1;  // trials run in parallel get one each
  // Error of the robot's map knowledge of where the table stands (seeded): the robot
  // must find the table by registration, not be told.
  double table_prior_error_m = 0.05;
  double table_prior_error_rad = 0.05;
  CameraOutage camera_outage;
};

// What an observer sees while a trial runs (valid only during the callback).
struct TrialTelemetry {
  const CarryRobotSnapshot& robot;
  const WorldGroundTruth& truth;
  const WorldScore& score;
  const RgbdFrame* frame;  // the latest camera frame, or nullptr
  // Wall time of the last control cycle that processed a camera frame (table tracking
  // included) [ms]; 0 before the first. What TrialResult::tracker.ms_mean averages.
  double frame_cycle_ms = 0;
  // Paced trials: cycles so far that started more than one control period late (CycleTiming).
  std::uint64_t deadline_misses = 0;
};

// The wall-clock timing of one control cycle of a paced trial (pace > 0): the live
// robot's real-time health. A cycle is due at its sim time over the pace; when the
// previous cycle's work ends more than one control period after this one was due, this
// cycle starts late: a missed deadline.
struct CycleTiming {
  double work_ms = 0;                 // the cycle's work: camera wait, robot, physics, telemetry
  double late_ms = 0;                 // how late the next cycle can start (<= 0: on time)
  bool deadline_missed = false;       // late_ms > one control period
  std::uint64_t deadline_misses = 0;  // so far in this trial
  double tracker_ms = 0;              // camera frame processing in this cycle (0: no frame)
};

// Called on the trial's thread. cancel_requested() and abort_requested() are polled every
// control cycle and, while a paced trial sleeps, at least every kAbortPollWall (core's robot
// runner, core/task/robot_runner.hpp, runs the loop).
class TrialObserver {
 public:
  virtual ~TrialObserver() = default;
  // The user's cancel: the robot stops safely (safe stop, simulated to its end).
  virtual bool cancel_requested() { return false; }
  // Stop the trial now, e.g. the server is shutting down: run_trial returns within one
  // control cycle or one poll of the pacing sleep, with failure kAbortedFailure and the
  // world left where it was.
  virtual bool abort_requested() { return false; }
  virtual void on_telemetry(const TrialTelemetry& /*telemetry*/) {}
  // Every control cycle of a paced trial, after its work, before it sleeps.
  virtual void on_cycle(const CycleTiming& /*timing*/) {}
  virtual void on_phase(CarryPhase /*phase*/, double /*t_s*/) {}
  // Every camera frame the robot processed, with the ground truth it was rendered from.
  virtual void on_frame(const RgbdFrame& /*frame*/, const WorldGroundTruth& /*truth*/) {}
};

inline constexpr const char* kAbortedFailure = "aborted";

// Throws std::invalid_argument for an invalid configuration (rates, sizes, a missing robot
// description or table model).
TrialResult run_trial(const TrialConfig& config, TrialObserver* observer = nullptr);

}  // namespace cocarry::sim
