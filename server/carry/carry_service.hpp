#pragma once
// The carry service behind the REST API: it owns the Store, a worker pool that runs
// `fast` carry tasks and experiment trials (each in a world of its own, as fast as
// possible, identical results for identical seeds) and "the live robot": one thread that
// runs `realtime` tasks one at a time, paced to the wall clock, whose telemetry is what
// the dashboard shows. Every state change is persisted before it is published, so a
// restart finds it; tasks still queued at a stop are run after the next start, tasks
// that were running are failed with a reason.
//
// Thread-safe. Calls made from network threads return quickly (no trial runs on them).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "server/carry/carry_request.hpp"
#include "server/carry/progress_writer.hpp"
#include "server/carry/store.hpp"
#include "server/metrics.hpp"
#include "sim/trial/table_model.hpp"
#include "sim/trial/trial_result.hpp"

namespace cocarry {
struct RgbdFrame;
}

namespace cocarry::server {

struct CarryServiceParams {
  std::filesystem::path data_dir = "data";  // holds cocarry.sqlite3
  // What every trial brings along (both required): the robot's description and its table
  // model (learned or loaded once by the cache, shared by every trial).
  std::shared_ptr<const hw::RobotDescription> robot;
  std::shared_ptr<sim::TableModelCache> models;
  int fast_workers = 0;        // threads for fast tasks and trials; 0 = one per core
  double realtime_pace = 1.0;  // the live robot's pace (1 = wall clock)
  // SCHED_FIFO priority (1..99) of the live robot's thread while it runs a carry; 0 keeps
  // normal scheduling. 50 is ros2_control's controller manager's: level with threaded
  // interrupt handlers, below the kernel's watchdogs (99).
  int live_realtime_priority = 50;
  // Telemetry rate of the live robot in robot time (the runner emits on the k / rate grid
  // of its 10 ms control cycles, so 20 Hz is a steady 50 ms).
  double live_telemetry_hz = 20.0;
  double idle_telemetry_hz = 1.0;   // rate of the idle snapshot while the live robot waits
  double shutdown_timeout_s = 2.0;  // running tasks still running after this are failed (a trial
                                    // aborts within ~20 ms, so this is a backstop)
  bool warm_up_model = true;        // load or learn the table model at start (GET /api/surfels?map=model)
  // Back-pressure (try_submit_*): tasks submitted on their own that may wait in the queue,
  // and experiment trials that may be queued or running at once. A fast trial takes
  // 10-60 s of a core, so 64 queued tasks are minutes of work; 1000 trials are the largest
  // experiment (kMaxTrials: the CLI's and the API's range), hours of a machine's work.
  std::size_t max_queued_tasks = 64;
  std::size_t max_experiment_trials = 1000;
};

// Publishes a message on a hub topic ("telemetry", "task"); must not block.
using PublishFn = std::function<void(const std::string& topic, std::string text)>;

inline constexpr const char* kInterruptedReason = "server stopped while the task was running";
inline constexpr const char* kExperimentEndedReason =
    "its experiment ended: server stopped while the task was running";

// A trial that a server stop cut short: it has no result of its own (resume runs it again).
bool interrupted_trial(const TaskRecord& task);

// The live robot's real-time health over all its tasks, for GET /metrics: control cycle
// work and camera frame processing times [s] and the cycles that started more than one
// control period late (sim::CycleTiming).
struct LiveRobotStats {
  Histogram cycle_s{{0.0005, 0.001, 0.002, 0.003, 0.005, 0.0075, 0.01, 0.02, 0.05, 0.1}};
  Histogram tracker_s{{0.0005, 0.001, 0.002, 0.003, 0.005, 0.0075, 0.01, 0.02, 0.05, 0.1}};
  std::atomic<std::uint64_t> deadline_misses{0};
};

class CarryService {
 public:
  // Opens the store, fails tasks that were running when the server died, re-queues the
  // queued ones and starts the threads. Throws std::runtime_error if the store cannot
  // be opened, std::invalid_argument without a robot or a model cache (configuration time).
  CarryService(const CarryServiceParams& params, PublishFn publish);
  ~CarryService();  // shutdown()
  CarryService(const CarryService&) = delete;
  CarryService& operator=(const CarryService&) = delete;

  Store& store() { return store_; }
  const CarryServiceParams& params() const { return params_; }
  const LiveRobotStats& live_stats() const { return live_stats_; }
  // Built-in parcours first, then those stored by PUT /api/parcours/{name}.
  ParcoursSource parcours_source();

  // Precondition: `request` passed validate_carry_request.
  TaskRecord submit_task(const nlohmann::json& request);
  // Precondition: `request` passed validate_experiment_request. Creates the experiment
  // and one task per trial.
  ExperimentRecord submit_experiment(const nlohmann::json& request);

  // As submit_task and submit_experiment, but refused (nullopt, nothing stored) when
  // params.max_queued_tasks tasks are queued, or when the experiment's trials would put
  // more than params.max_experiment_trials unfinished trials in flight.
  std::optional<TaskRecord> try_submit_task(const nlohmann::json& request);
  std::optional<ExperimentRecord> try_submit_experiment(const nlohmann::json& request);

  enum class ResumeOutcome { resumed, not_found, not_interrupted };
  // An experiment that a server stop interrupted (state "interrupted"): its trials that
  // did not finish run again, same seeds; finished ones keep their results. `requeued`
  // gets how many trials were queued.
  ResumeOutcome resume_experiment(std::int64_t id, int* requeued = nullptr);

  enum class CancelOutcome { canceled, requested, already_finished, not_found };
  // A queued task is canceled at once; a running one is asked to stop (the robot stops
  // safely, then the task ends canceled).
  CancelOutcome cancel(std::int64_t id);

  // Cancels an experiment's queued trials at once and asks its running ones to stop; once
  // they have, the experiment ends canceled (at once when none was running). An
  // interrupted experiment (nothing of it runs) becomes canceled, so it can no longer be
  // resumed. already_finished for a succeeded, failed or canceled experiment.
  CancelOutcome cancel_experiment(std::int64_t id);

  enum class DeleteOutcome { deleted, not_found, unfinished, trial_of_experiment, builtin, in_use };
  // A finished task submitted on its own (a trial goes with its experiment: trial_of_experiment,
  // `experiment_id` set).
  DeleteOutcome delete_task(std::int64_t id, std::int64_t* experiment_id = nullptr);
  // An experiment with none of its trials queued or running, with its trials.
  DeleteOutcome delete_experiment(std::int64_t id);
  // An uploaded parcours that no queued or running task names (`users` gets those that do).
  DeleteOutcome delete_parcours(const std::string& name, std::vector<std::int64_t>* users = nullptr);

  // The latest telemetry JSON text of the live robot (idle snapshot when it has no task).
  std::string latest_telemetry() const;
  // Copies the live robot's latest camera frame; false when there is none yet. With
  // `T_camera_table`, also the robot's table estimate at that moment (T_camera_table is
  // set and *tracked true only when the robot was tracking the table).
  bool latest_frame(RgbdFrame& out, Eigen::Isometry3d* T_camera_table = nullptr,
                    bool* tracked = nullptr) const;
  // SurfelMap::to_json of the learned table model; nullopt while it is being learned.
  std::optional<std::string> model_surfels_json() const;
  // The table model once it is loaded or learned, else nullptr (never blocks).
  std::shared_ptr<const ObjectModel> table_model_if_ready() const { return params_.models->model_if_ready(); }
  const hw::RobotDescription& robot_description() const { return *params_.robot; }

  // Blocks until nothing is queued or running (for tests); false on timeout.
  bool wait_idle(double timeout_s);

  // Stops the threads: running tasks are asked to stop and are failed with
  // kInterruptedReason; queued tasks stay queued (run after the next start). Idempotent.
  void shutdown();

 private:
  class Observer;
  std::optional<TaskRecord> submit_task_within(const nlohmann::json& request, std::size_t max_queued);
  std::optional<ExperimentRecord> submit_experiment_within(const nlohmann::json& request,
                                                           std::size_t max_trials);
  void enqueue_locked(const TaskRecord& task);
  void fast_worker();
  void live_worker();
  void run_task(std::int64_t id, const std::shared_ptr<std::atomic<bool>>& cancel, bool live);
  void finish(std::int64_t id, const std::string& state, const std::string& result_json,
              const std::string& error, std::int64_t experiment_id);
  void experiment_trial_finished(std::int64_t experiment_id);
  void publish_task(std::int64_t id, const std::string& state, const std::string& phase);
  void set_telemetry(std::string text);

  CarryServiceParams params_;
  PublishFn publish_;
  Store store_;
  ProgressWriter progress_writer_{store_};  // phases of running tasks, off their threads

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::atomic<bool> stopping_{false};
  std::deque<std::int64_t> fast_queue_, live_queue_;
  std::map<std::int64_t, std::shared_ptr<std::atomic<bool>>> running_;  // id -> cancel flag
  // Results of the trials of experiments still running: experiment id -> task id -> result.
  std::map<std::int64_t, std::map<std::int64_t, sim::TrialResult>> experiment_results_;

  mutable std::mutex telemetry_mutex_;
  std::string telemetry_;
  std::unique_ptr<RgbdFrame> frame_;
  bool has_frame_ = false;
  Eigen::Isometry3d frame_T_camera_table_ = Eigen::Isometry3d::Identity();
  bool frame_table_tracked_ = false;
  std::optional<std::string> model_json_;
  LiveRobotStats live_stats_;
  bool realtime_warned_ = false;  // live thread only

  std::vector<std::thread> threads_;  // last: started after the members above exist
};

}  // namespace cocarry::server
