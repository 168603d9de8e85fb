#pragma once
// Writes running tasks' phase and progress to the Store on a thread of its own. A trial's
// thread (the live robot's control loop among them) must not wait for SQLite: a commit
// under `synchronous = FULL` waits for the disk, another process's lock can hold it for
// the store's busy timeout (seconds), and the store's mutex is shared with every HTTP
// read. The live robot missed one control deadline per carry on that wait (README
// "Hardening"). Progress is advisory and superseded by the next phase, so updates of one
// task coalesce: the store sees the latest, a little later.

#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>

namespace cocarry::server {

class Store;

class ProgressWriter {
 public:
  // Starts the writer thread; `store` must outlive this object.
  explicit ProgressWriter(Store& store);
  ~ProgressWriter();  // writes what is pending, then joins
  ProgressWriter(const ProgressWriter&) = delete;
  ProgressWriter& operator=(const ProgressWriter&) = delete;

  // Queues the task's phase (a string with static storage, e.g. to_string(CarryPhase)) and
  // progress in [0, 1]. Never blocks on the store and never allocates: it replaces a
  // pending update of the same task, and drops the update (counted) when kCapacity other
  // tasks are pending, which needs more running tasks than there are workers.
  void post(std::int64_t task_id, const char* phase, double progress);

  // Blocks until every update posted before the call is in the store (tests, shutdown).
  void flush();
  std::uint64_t dropped() const;

  static constexpr std::size_t kCapacity = 64;

 private:
  struct Update {
    std::int64_t task_id = 0;
    const char* phase = "";
    double progress = 0;
  };
  void run();

  Store& store_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, written_;
  std::array<Update, kCapacity> pending_{};
  std::size_t pending_count_ = 0;
  std::uint64_t posted_ = 0, written_up_to_ = 0, dropped_ = 0;
  bool stop_ = false;
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace cocarry::server
