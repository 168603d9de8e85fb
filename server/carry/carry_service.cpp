#include "server/carry/carry_service.hpp"

#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>

#include "server/carry/telemetry_json.hpp"
#include "sim/trial/experiment.hpp"
#include "sim/trial/trial_json.hpp"
#include "sim/trial/trial_trace.hpp"
#include "sim/world/parcours.hpp"

namespace cocarry::server {
namespace {

using nlohmann::json;

// Rough share of a carry done when a phase starts, for the task's "progress". A switch on
// core's phases: a phase added there without a share here is a compiler warning.
double phase_progress(CarryPhase phase) {
  switch (phase) {
    case CarryPhase::wait_partner:
      return 0.02;
    case CarryPhase::approach:
    case CarryPhase::relocalize:
      return 0.05;
    case CarryPhase::grasp:
      return 0.2;
    case CarryPhase::wait_lift:
      return 0.3;
    case CarryPhase::lift:
      return 0.35;
    case CarryPhase::follow:
    case CarryPhase::regrasp:
      return 0.4;
    case CarryPhase::lower:
      return 0.85;
    case CarryPhase::release:
      return 0.92;
    case CarryPhase::done:
      return 0.98;
    case CarryPhase::safe_stop:
    case CarryPhase::failed:
      return 0.0;  // keep what was reached
  }
  return 0.0;
}

bool is_finished_state(const std::string& state) { return state != "queued" && state != "running"; }

std::int64_t experiment_of(Store& store, std::int64_t task_id) {
  const auto task = store.task(task_id);
  return task ? task->experiment_id : 0;
}

// Runs a task on a worker thread: nothing it throws may end the thread (that would end
// the server).
template <class Run, class Fail>
void run_contained(std::int64_t id, Run&& run, Fail&& fail) {
  try {
    run();
  } catch (const std::exception& e) {
    spdlog::error("carry: task {} failed with an exception: {}", id, e.what());
    try {
      fail(std::string("internal error: ") + e.what());
    } catch (const std::exception& again) {
      spdlog::error("carry: task {} could not be marked failed: {}", id, again.what());
    }
  }
}

// A trial's world and sensors take tens to hundreds of MB that glibc keeps in the
// worker thread's arena after they are freed; this returns them to the system (README
// "Hardening" has the figures). Called once the task is off the books, so that a cancel
// or wait_idle() does not wait for it.
void release_trial_memory() { malloc_trim(0); }

// The live robot's thread drives each carry under SCHED_FIFO, as ros2_control's controller
// manager runs its loop: at normal priority on a busy machine the scheduler delays its
// cycles past their deadline (README "Hardening" has the figures). Threads the trial
// starts (the simulated camera's renderer) inherit the policy. Back to normal scheduling
// between carries, so that learning a model or idling never holds a core.
class RealtimeScope {
 public:
  // priority 0 keeps normal scheduling. When the OS refuses (no CAP_SYS_NICE or
  // RLIMIT_RTPRIO), warns once per `warned` flag and runs at normal priority.
  RealtimeScope(int priority, bool& warned) {
    if (priority <= 0) return;
    sched_param param{};
    param.sched_priority = priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    active_ = err == 0;
    if (!active_ && !warned) {
      warned = true;
      spdlog::warn(
          "live robot: SCHED_FIFO priority {} refused ({}): it runs at normal priority and may miss "
          "control deadlines under load (give the process CAP_SYS_NICE or RLIMIT_RTPRIO, systemd "
          "LimitRTPRIO=, or --realtime-priority 0 to silence this)",
          priority, std::strerror(err));
    }
  }
  ~RealtimeScope() {
    if (!active_) return;
    sched_param param{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &param);
  }
  RealtimeScope(const RealtimeScope&) = delete;
  RealtimeScope& operator=(const RealtimeScope&) = delete;

 private:
  bool active_ = false;
};

std::string parcours_name(const json& request) {
  const json& p = request.at("parcours");
  if (p.is_string()) return p.get<std::string>();
  return p.value("name", std::string("inline"));
}

}  // namespace

// Runs inside run_trial on the worker's thread.
class CarryService::Observer final : public sim::TrialObserver {
 public:
  Observer(CarryService& service, std::int64_t id, std::shared_ptr<std::atomic<bool>> cancel, bool live)
      : service_(service), id_(id), cancel_(std::move(cancel)), live_(live) {}

  bool cancel_requested() override { return cancel_->load(); }
  // A server shutdown does not wait for the safe stop of a simulated robot.
  bool abort_requested() override { return service_.stopping_.load(); }

  void on_phase(CarryPhase phase, double /*t_s*/) override {
    progress_ = std::max(progress_, phase_progress(phase));
    service_.progress_writer_.post(id_, to_string(phase), progress_);
    service_.publish_task(id_, "running", to_string(phase));
  }

  void on_cycle(const sim::CycleTiming& timing) override {
    if (!live_) return;
    LiveRobotStats& stats = service_.live_stats_;
    stats.cycle_s.observe(timing.work_ms / 1000.0);
    if (timing.tracker_ms > 0) stats.tracker_s.observe(timing.tracker_ms / 1000.0);
    if (timing.deadline_missed) stats.deadline_misses.fetch_add(1, std::memory_order_relaxed);
  }

  void on_telemetry(const sim::TrialTelemetry& telemetry) override {
    if (!live_) return;
    std::string text = telemetry_json(telemetry, id_).dump();
    // The frame is stored before the telemetry announcing it is published: a client that
    // fetches GET /api/camera/rgb.png on the announcement must find it.
    {
      std::lock_guard lock(service_.telemetry_mutex_);
      service_.telemetry_ = text;
      store_frame(telemetry);
    }
    service_.publish_("telemetry", std::move(text));
  }

 private:
  // Called with the service's telemetry_mutex_ held.
  void store_frame(const sim::TrialTelemetry& telemetry) {
    if (telemetry.frame != nullptr && telemetry.frame->stamp_s != last_frame_stamp_s_) {
      last_frame_stamp_s_ = telemetry.frame->stamp_s;
      // assign() reuses the buffers' capacity after the first frame.
      RgbdFrame& f = *service_.frame_;
      f.stamp_s = telemetry.frame->stamp_s;
      f.intrinsics = telemetry.frame->intrinsics;
      f.rgb.assign(telemetry.frame->rgb.begin(), telemetry.frame->rgb.end());
      f.depth_m.assign(telemetry.frame->depth_m.begin(), telemetry.frame->depth_m.end());
      service_.has_frame_ = true;
    }
    // Kept with the frame for GET /api/surfels/associations.
    if (telemetry.frame != nullptr) {
      const CarryRobotSnapshot& robot = telemetry.robot;
      service_.frame_table_tracked_ = robot.table_tracked && !robot.track.lost;
      if (service_.frame_table_tracked_) service_.frame_T_camera_table_ = robot.track.T_camera_object;
    }
  }

  CarryService& service_;
  std::int64_t id_;
  std::shared_ptr<std::atomic<bool>> cancel_;
  bool live_;
  double progress_ = 0;
  double last_frame_stamp_s_ = -1;
};

CarryService::CarryService(const CarryServiceParams& params, PublishFn publish)
    : params_(params),
      publish_(publish ? std::move(publish) : PublishFn([](const std::string&, std::string) {})),
      store_(params.data_dir),
      frame_(std::make_unique<RgbdFrame>()) {
  if (!params_.robot || !params_.models)
    throw std::invalid_argument("carry service: a robot description and a table model cache are required");
  telemetry_ = idle_telemetry_json(0).dump();
  const int failed = store_.fail_interrupted(kInterruptedReason);
  if (failed > 0)
    spdlog::warn("carry: {} task(s) were running when the server stopped; marked failed", failed);
  {
    std::lock_guard lock(mutex_);
    for (const TaskRecord& task : store_.queued_tasks()) enqueue_locked(task);
    if (!fast_queue_.empty() || !live_queue_.empty())
      spdlog::info("carry: re-queued {} fast and {} realtime task(s)", fast_queue_.size(),
                   live_queue_.size());
  }
  int workers =
      params_.fast_workers > 0 ? params_.fast_workers : static_cast<int>(std::thread::hardware_concurrency());
  workers = std::max(workers, 1);
  threads_.emplace_back([this] { live_worker(); });
  for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { fast_worker(); });
}

CarryService::~CarryService() { shutdown(); }

ParcoursSource CarryService::parcours_source() {
  return [this](const std::string& name) -> std::optional<std::string> {
    for (const std::string& builtin : sim::builtin_parcours_names())
      if (builtin == name) return std::string(sim::builtin_parcours_json(name));
    return store_.parcours(name);
  };
}

void CarryService::enqueue_locked(const TaskRecord& task) {
  json request = json::parse(task.request_json, nullptr, false);
  if (request.is_discarded() || !request.is_object()) {
    store_.finish_task(task.id, "failed", "", "stored request is not valid JSON");
    return;
  }
  if (task.experiment_id != 0 && !experiment_results_.contains(task.experiment_id)) {
    const auto experiment = store_.experiment(task.experiment_id);
    if (!experiment || is_finished_state(experiment->state)) {
      store_.finish_task(task.id, "failed", "", kExperimentEndedReason);
      return;
    }
    experiment_results_[task.experiment_id];
  }
  (request.value("pace", std::string("fast")) == "realtime" ? live_queue_ : fast_queue_).push_back(task.id);
  wake_.notify_all();
}

constexpr std::size_t kUnbounded = std::numeric_limits<std::size_t>::max();

TaskRecord CarryService::submit_task(const json& request) { return *submit_task_within(request, kUnbounded); }

std::optional<TaskRecord> CarryService::try_submit_task(const json& request) {
  return submit_task_within(request, params_.max_queued_tasks);
}

ExperimentRecord CarryService::submit_experiment(const json& request) {
  return *submit_experiment_within(request, kUnbounded);
}

std::optional<ExperimentRecord> CarryService::try_submit_experiment(const json& request) {
  return submit_experiment_within(request, params_.max_experiment_trials);
}

std::optional<TaskRecord> CarryService::submit_task_within(const json& request, std::size_t max_queued) {
  TaskRecord task;
  {
    std::lock_guard lock(mutex_);
    if (static_cast<std::size_t>(store_.count_queued_tasks()) >= max_queued) return std::nullopt;
    task = store_.create_task("carry", request.dump());
    enqueue_locked(task);
  }
  publish_task(task.id, task.state, task.phase);
  return task;
}

std::optional<ExperimentRecord> CarryService::submit_experiment_within(const json& request,
                                                                       std::size_t max_trials) {
  ExperimentRecord experiment;
  std::vector<TaskRecord> trials;
  {
    std::lock_guard lock(mutex_);
    const auto in_flight = static_cast<std::size_t>(store_.count_unfinished_trials());
    if (in_flight > max_trials || request.at("trials").get<std::size_t>() > max_trials - in_flight)
      return std::nullopt;
    experiment = store_.create_experiment(request.dump());
    experiment_results_[experiment.id];
    const int n = request.at("trials").get<int>();
    for (int i = 0; i < n; ++i) {
      trials.push_back(
          store_.create_task("carry", experiment_trial_request(request, i).dump(), experiment.id));
      enqueue_locked(trials.back());
    }
  }
  for (const TaskRecord& t : trials) publish_task(t.id, t.state, t.phase);
  return experiment;
}

bool interrupted_trial(const TaskRecord& task) {
  return task.state == "failed" && (task.error == kInterruptedReason || task.error == kExperimentEndedReason);
}

CarryService::ResumeOutcome CarryService::resume_experiment(std::int64_t id, int* requeued) {
  std::vector<TaskRecord> again;
  {
    std::lock_guard lock(mutex_);
    const auto experiment = store_.experiment(id);
    if (!experiment) return ResumeOutcome::not_found;
    if (experiment->state != "interrupted" || !store_.requeue_experiment(id))
      return ResumeOutcome::not_interrupted;
    experiment_results_[id];  // earlier trials' results are read back from the store
    for (const TaskRecord& t : store_.experiment_tasks(id)) {
      if (!interrupted_trial(t) || !store_.requeue_task(t.id)) continue;
      again.push_back(*store_.task(t.id));
      enqueue_locked(again.back());
    }
  }
  if (requeued != nullptr) *requeued = static_cast<int>(again.size());
  spdlog::info("carry: experiment {} resumed, {} trial(s) queued again", id, again.size());
  for (const TaskRecord& t : again) publish_task(t.id, t.state, t.phase);
  if (again.empty()) experiment_trial_finished(id);
  return ResumeOutcome::resumed;
}

CarryService::CancelOutcome CarryService::cancel(std::int64_t id) {
  std::int64_t experiment_id = 0;
  {
    std::lock_guard lock(mutex_);
    const auto task = store_.task(id);
    if (auto it = running_.find(id); it != running_.end()) {
      // Finished already, and its worker has not let go of it yet.
      if (task && is_finished_state(task->state)) return CancelOutcome::already_finished;
      it->second->store(true);
      return CancelOutcome::requested;
    }
    if (!task) return CancelOutcome::not_found;
    if (is_finished_state(task->state)) return CancelOutcome::already_finished;
    // Queued: the worker that takes it will find it no longer queued.
    if (!store_.finish_task(id, "canceled", "", "canceled by the user"))
      return CancelOutcome::already_finished;
    std::erase(fast_queue_, id);
    std::erase(live_queue_, id);
    experiment_id = task->experiment_id;
    wake_.notify_all();
  }
  publish_task(id, "canceled", "");
  if (experiment_id != 0) experiment_trial_finished(experiment_id);
  return CancelOutcome::canceled;
}

CarryService::CancelOutcome CarryService::cancel_experiment(std::int64_t id) {
  std::vector<std::int64_t> canceled;
  bool running = false;
  {
    std::lock_guard lock(mutex_);
    const auto experiment = store_.experiment(id);
    if (!experiment) return CancelOutcome::not_found;
    if (experiment->state == "interrupted") {
      store_.finish_experiment(id, "canceled", experiment->result_json);
      return CancelOutcome::canceled;
    }
    if (is_finished_state(experiment->state)) return CancelOutcome::already_finished;
    for (const TaskRecord& t : store_.experiment_tasks(id)) {
      if (auto it = running_.find(t.id); it != running_.end()) {
        it->second->store(true);
        running = true;
      } else if (t.state == "queued" && store_.finish_task(t.id, "canceled", "", "canceled by the user")) {
        std::erase(fast_queue_, t.id);
        std::erase(live_queue_, t.id);
        canceled.push_back(t.id);
      }
    }
    wake_.notify_all();
  }
  for (std::int64_t t : canceled) publish_task(t, "canceled", "");
  // Ends the experiment when nothing of it runs any more; a running trial's end does it
  // otherwise.
  experiment_trial_finished(id);
  return running ? CancelOutcome::requested : CancelOutcome::canceled;
}

CarryService::DeleteOutcome CarryService::delete_task(std::int64_t id, std::int64_t* experiment_id) {
  std::lock_guard lock(mutex_);  // against a resume requeueing it
  const auto task = store_.task(id);
  if (!task) return DeleteOutcome::not_found;
  if (task->experiment_id != 0) {
    if (experiment_id != nullptr) *experiment_id = task->experiment_id;
    return DeleteOutcome::trial_of_experiment;
  }
  if (!is_finished_state(task->state) || running_.contains(id) || !store_.delete_task(id))
    return DeleteOutcome::unfinished;
  return DeleteOutcome::deleted;
}

CarryService::DeleteOutcome CarryService::delete_experiment(std::int64_t id) {
  std::lock_guard lock(mutex_);
  const auto experiment = store_.experiment(id);
  if (!experiment) return DeleteOutcome::not_found;
  if (experiment_results_.contains(id) || !store_.delete_experiment(id)) return DeleteOutcome::unfinished;
  return DeleteOutcome::deleted;
}

CarryService::DeleteOutcome CarryService::delete_parcours(const std::string& name,
                                                          std::vector<std::int64_t>* users) {
  for (const std::string& builtin : sim::builtin_parcours_names())
    if (builtin == name) return DeleteOutcome::builtin;
  // Under the lock that submissions take, so that no task naming it is queued meanwhile.
  std::lock_guard lock(mutex_);
  if (!store_.parcours(name)) return DeleteOutcome::not_found;
  std::vector<std::int64_t> using_it = store_.unfinished_tasks_using_parcours(name);
  if (!using_it.empty()) {
    if (users != nullptr) *users = std::move(using_it);
    return DeleteOutcome::in_use;
  }
  return store_.delete_parcours(name) ? DeleteOutcome::deleted : DeleteOutcome::not_found;
}

std::string CarryService::latest_telemetry() const {
  std::lock_guard lock(telemetry_mutex_);
  return telemetry_;
}

bool CarryService::latest_frame(RgbdFrame& out, Eigen::Isometry3d* T_camera_table, bool* tracked) const {
  std::lock_guard lock(telemetry_mutex_);
  if (!has_frame_) return false;
  out = *frame_;
  if (T_camera_table != nullptr) *T_camera_table = frame_T_camera_table_;
  if (tracked != nullptr) *tracked = frame_table_tracked_;
  return true;
}

std::optional<std::string> CarryService::model_surfels_json() const {
  std::lock_guard lock(telemetry_mutex_);
  return model_json_;
}

bool CarryService::wait_idle(double timeout_s) {
  std::unique_lock lock(mutex_);
  return wake_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [this] { return fast_queue_.empty() && live_queue_.empty() && running_.empty(); });
}

void CarryService::shutdown() {
  {
    std::unique_lock lock(mutex_);
    if (stop_) return;
    stop_ = true;
    stopping_ = true;
    wake_.notify_all();
    // Running trials see cancel_requested() and stop the robot; give them a moment.
    const bool ended = wake_.wait_for(lock, std::chrono::duration<double>(params_.shutdown_timeout_s),
                                      [this] { return running_.empty(); });
    if (!ended) {
      for (const auto& [id, flag] : running_) {
        if (store_.finish_task(id, "failed", "", kInterruptedReason))
          spdlog::warn("carry: task {} still running at shutdown; marked failed", id);
      }
    }
  }
  for (std::thread& t : threads_) t.join();
  threads_.clear();
}

void CarryService::fast_worker() {
  for (;;) {
    std::int64_t id = 0;
    auto flag = std::make_shared<std::atomic<bool>>(false);
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stop_ || !fast_queue_.empty(); });
      if (stop_) return;
      id = fast_queue_.front();
      fast_queue_.pop_front();
      running_[id] = flag;
    }
    run_contained(
        id, [&] { run_task(id, flag, false); },
        [&](const std::string& reason) { finish(id, "failed", "", reason, experiment_of(store_, id)); });
    {
      std::lock_guard lock(mutex_);
      running_.erase(id);
      wake_.notify_all();
    }
    release_trial_memory();
  }
}

void CarryService::live_worker() {
  if (params_.warm_up_model) {
    // Loaded or learned once; later trials reuse it.
    try {
      std::string model = params_.models->model()->map.to_json();
      std::lock_guard lock(telemetry_mutex_);
      model_json_ = std::move(model);
    } catch (const std::exception& e) {
      spdlog::error("carry: learning the table model failed: {}", e.what());
    }
  }
  const auto idle_period = std::chrono::duration<double>(1.0 / std::max(params_.idle_telemetry_hz, 0.01));
  for (;;) {
    std::int64_t id = 0;
    auto flag = std::make_shared<std::atomic<bool>>(false);
    std::size_t queued = 0;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, idle_period, [this] { return stop_ || !live_queue_.empty(); });
      if (stop_) return;
      if (!live_queue_.empty()) {
        id = live_queue_.front();
        live_queue_.pop_front();
        running_[id] = flag;
      }
      queued = live_queue_.size();
    }
    if (id == 0) {
      std::string text = idle_telemetry_json(static_cast<std::int64_t>(queued)).dump();
      publish_("telemetry", text);
      set_telemetry(std::move(text));
      continue;
    }
    run_contained(
        id,
        [&] {
          const RealtimeScope realtime(params_.live_realtime_priority, realtime_warned_);
          run_task(id, flag, true);
        },
        [&](const std::string& reason) { finish(id, "failed", "", reason, experiment_of(store_, id)); });
    set_telemetry(idle_telemetry_json(static_cast<std::int64_t>(queued)).dump());
    {
      std::lock_guard lock(mutex_);
      running_.erase(id);
      wake_.notify_all();
    }
    release_trial_memory();
  }
}

void CarryService::set_telemetry(std::string text) {
  std::lock_guard lock(telemetry_mutex_);
  telemetry_ = std::move(text);
}

void CarryService::run_task(std::int64_t id, const std::shared_ptr<std::atomic<bool>>& cancel, bool live) {
  const std::optional<TaskRecord> task = store_.task(id);
  if (!task || !store_.mark_running(id)) return;  // canceled while queued
  if (task->experiment_id != 0) store_.mark_experiment_running(task->experiment_id);
  publish_task(id, "running", "");

  sim::ExperimentSpec spec;
  try {
    spec = trial_spec(json::parse(task->request_json), parcours_source());
  } catch (const std::exception& e) {
    finish(id, "failed", "", std::string("invalid request: ") + e.what(), task->experiment_id);
    return;
  }
  sim::TrialConfig& config = spec.trial;
  config.robot_description = params_.robot;
  spec.models = params_.models;
  try {
    // The model of the request's parcours' table (a generated room's table is drawn
    // later: run_experiment_trial takes its model from spec.models). Waits while the model
    // is being learned.
    config.table_model = params_.models->model(config.parcours.table);
  } catch (const std::exception& e) {
    finish(id, "failed", "", std::string("no table model: ") + e.what(), task->experiment_id);
    return;
  }
  config.pace = live ? params_.realtime_pace : 0.0;
  if (live) config.telemetry_rate_hz = params_.live_telemetry_hz;

  Observer observer(*this, id, cancel, live);
  sim::TrialResult result;
  try {
    // Draws the generated parcours and the population's human, learns another table's
    // model on first use, runs the trial and its reference.
    result = sim::run_experiment_trial(spec, 0, &observer);
  } catch (const std::exception& e) {
    finish(id, "failed", "", std::string("trial failed to run: ") + e.what(), task->experiment_id);
    return;
  }
  std::string state, error;
  if (stopping_) {
    state = "failed", error = kInterruptedReason;
  } else if (cancel->load()) {
    state = "canceled", error = "canceled by the user";
  } else {
    state = result.success ? "succeeded" : "failed", error = result.failure;
  }
  // The trace is stored before the task finishes: a client told of the finish finds it.
  // An interrupted trial keeps none (it runs again on resume).
  if (!stopping_ && !result.trace.empty()) store_.put_trace(id, sim::to_json(result.trace).dump());
  result.trace = {};  // experiments keep their trials' results, not their traces
  if (task->experiment_id != 0 && !stopping_) {
    std::lock_guard lock(mutex_);
    if (auto it = experiment_results_.find(task->experiment_id); it != experiment_results_.end())
      it->second[id] = result;
  }
  finish(id, state, sim::to_json(result).dump(), error, task->experiment_id);
}

void CarryService::finish(std::int64_t id, const std::string& state, const std::string& result_json,
                          const std::string& error, std::int64_t experiment_id) {
  progress_writer_.flush();  // a finished task shows the phase it ended in
  if (store_.finish_task(id, state, result_json, error)) {
    const auto task = store_.task(id);
    publish_task(id, state, task ? task->phase : "");
  }
  if (experiment_id != 0) experiment_trial_finished(experiment_id);
}

void CarryService::experiment_trial_finished(std::int64_t experiment_id) {
  if (stopping_) return;  // the experiment is failed at the next start
  const auto experiment = store_.experiment(experiment_id);
  if (!experiment) return;
  const std::vector<TaskRecord> trials = store_.experiment_tasks(experiment_id);
  std::vector<sim::TrialResult> results;
  int finished = 0;
  bool canceled = false;
  {
    std::lock_guard lock(mutex_);
    const auto& done = experiment_results_[experiment_id];
    for (const TaskRecord& t : trials) {
      if (is_finished_state(t.state) && !interrupted_trial(t)) ++finished;
      canceled = canceled || t.state == "canceled";
      if (auto it = done.find(t.id); it != done.end()) {
        results.push_back(it->second);
      } else if (is_finished_state(t.state) && !interrupted_trial(t) && !t.result_json.empty()) {
        // Finished before a restart (resume): its stored result.
        const json stored = json::parse(t.result_json, nullptr, false);
        if (stored.is_object()) results.push_back(sim::trial_result_from_json(stored));
      }
    }
  }
  const json request = json::parse(experiment->request_json);
  const json table = sim::table_one_json(sim::summarize_experiment(parcours_name(request), results), finished,
                                         static_cast<int>(trials.size()));
  if (finished < static_cast<int>(trials.size())) {
    store_.update_experiment_result(experiment_id, table.dump());
    return;
  }
  store_.finish_experiment(experiment_id, canceled ? "canceled" : "succeeded", table.dump());
  std::lock_guard lock(mutex_);
  experiment_results_.erase(experiment_id);
}

void CarryService::publish_task(std::int64_t id, const std::string& state, const std::string& phase) {
  publish_("task", task_event_json(id, state, phase).dump());
}

}  // namespace cocarry::server
