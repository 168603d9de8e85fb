#include "sim/sensors/worker_pool.hpp"

#include <chrono>
#include <stdexcept>
#include <string>

namespace cocarry::sim {

namespace {

// A frame's passes follow each other within microseconds, and a futex wake-up takes
// tens of them on a loaded or virtual machine: spin this long before sleeping.
constexpr auto kSpinBeforeSleep = std::chrono::microseconds(50);

// Spins until pred() or kSpinBeforeSleep has passed; returns pred().
template <class Pred>
bool spin_until(Pred pred) {
  const auto until = std::chrono::steady_clock::now() + kSpinBeforeSleep;
  for (;;) {
    for (int i = 0; i < 32; ++i) {
      if (pred()) return true;
      __builtin_ia32_pause();
    }
    if (std::chrono::steady_clock::now() >= until) return pred();
  }
}

}  // namespace

WorkerPool::WorkerPool(int threads) : threads_(threads) {
  if (threads < 1)
    throw std::invalid_argument("WorkerPool: threads must be >= 1, got " + std::to_string(threads));
  workers_.reserve(static_cast<std::size_t>(threads - 1));
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this] { worker_loop(); });
}

WorkerPool::~WorkerPool() {
  stop_.store(true);
  generation_.fetch_add(1);
  generation_.notify_all();
  for (auto& t : workers_) t.join();
}

// Memory order is seq_cst throughout: the argument that a late worker cannot run a
// chunk with another job's function relies on one total order of the cursor and the
// job fields. The caller closes the cursor for the new generation before it writes the
// job and opens it after; a worker reads the job between seeing the open cursor and
// claiming a chunk by compare-exchange, which fails if the cursor changed meanwhile.
void WorkerPool::drain(std::uint32_t gen) {
  for (;;) {
    std::uint64_t cur = cursor_.load();
    if (static_cast<std::uint32_t>(cur >> 32) != gen) return;
    const std::uint32_t next = static_cast<std::uint32_t>(cur & 0xffffffffu);
    if (next == kClosed) return;
    void* ctx = ctx_.load();
    Trampoline fn = fn_.load();
    const int chunks = chunks_shared_.load();
    if (static_cast<int>(next) >= chunks) return;
    if (!cursor_.compare_exchange_strong(cur, cur + 1)) continue;
    fn(ctx, static_cast<int>(next));
    if (done_.fetch_add(1) + 1 == chunks) done_.notify_all();
  }
}

void WorkerPool::run_impl(int chunks, void* ctx, Trampoline fn) {
  if (chunks <= 0) return;
  if (threads_ == 1) {
    for (int c = 0; c < chunks; ++c) fn(ctx, c);
    return;
  }
  const std::uint32_t gen = generation_.load() + 1;
  const std::uint64_t tag = static_cast<std::uint64_t>(gen) << 32;
  cursor_.store(tag | kClosed);
  ctx_.store(ctx);
  fn_.store(fn);
  chunks_shared_.store(chunks);
  done_.store(0);
  cursor_.store(tag);
  generation_.store(gen);
  generation_.notify_all();
  drain(gen);
  if (spin_until([&] { return done_.load() == chunks; })) return;
  for (int d = done_.load(); d != chunks; d = done_.load()) done_.wait(d);
}

void WorkerPool::worker_loop() {
  std::uint32_t seen = 0;
  for (;;) {
    if (!spin_until([&] { return generation_.load() != seen; })) generation_.wait(seen);
    seen = generation_.load();
    if (stop_.load()) return;
    drain(seen);
  }
}

}  // namespace cocarry::sim
