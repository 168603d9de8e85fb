#include "server/carry/progress_writer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>

#include "server/carry/store.hpp"

namespace cocarry::server {

ProgressWriter::ProgressWriter(Store& store) : store_(store), thread_([this] { run(); }) {}

ProgressWriter::~ProgressWriter() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void ProgressWriter::post(std::int64_t task_id, const char* phase, double progress) {
  {
    std::lock_guard lock(mutex_);
    ++posted_;
    Update* const end = pending_.data() + pending_count_;
    Update* slot = std::find_if(pending_.data(), end, [&](const Update& u) { return u.task_id == task_id; });
    if (slot == end) {
      if (pending_count_ == kCapacity) {
        ++dropped_;
        return;
      }
      ++pending_count_;
    }
    *slot = {task_id, phase, progress};
  }
  wake_.notify_one();
}

void ProgressWriter::flush() {
  std::unique_lock lock(mutex_);
  const std::uint64_t target = posted_;
  written_.wait(lock, [&] { return written_up_to_ >= target; });
}

std::uint64_t ProgressWriter::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

void ProgressWriter::run() {
  std::array<Update, kCapacity> batch;
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || pending_count_ > 0; });
    const std::size_t n = pending_count_;
    const std::uint64_t up_to = posted_;
    std::copy_n(pending_.begin(), n, batch.begin());
    pending_count_ = 0;
    lock.unlock();
    for (std::size_t i = 0; i < n; ++i) {
      try {
        store_.update_progress(batch[i].task_id, batch[i].phase, batch[i].progress);
      } catch (const std::exception& e) {
        // A full disk or a locked database: the next phase writes again.
        spdlog::warn("carry: progress of task {} not stored: {}", batch[i].task_id, e.what());
      }
    }
    lock.lock();
    written_up_to_ = up_to;
    written_.notify_all();
    if (stop_ && pending_count_ == 0) return;
  }
}

}  // namespace cocarry::server
