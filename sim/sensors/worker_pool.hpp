#pragma once
// A tiny fork-join pool for the renderers: run(chunks, job) calls job(chunk) once for
// every chunk in [0, chunks), spread over the workers and the calling thread, and
// returns when all chunks are done. Completion counts chunks, not workers, so a worker
// that wakes late (a loaded machine) never delays the caller: it finds no work left.
// No allocation per run; idle workers spin for 50 us, then sleep on a futex
// (std::atomic::wait).

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace cocarry::sim {

class WorkerPool {
 public:
  // threads >= 1, counting the caller.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return threads_; }

  // Not reentrant: one run at a time per pool. chunks < 2^31.
  template <class F>
  void run(int chunks, F& job) {
    run_impl(chunks, &job, [](void* ctx, int chunk) { (*static_cast<F*>(ctx))(chunk); });
  }

 private:
  using Trampoline = void (*)(void*, int);
  void run_impl(int chunks, void* ctx, Trampoline fn);
  void worker_loop();
  // Claims and runs chunks of generation `gen` until none is left.
  void drain(std::uint32_t gen);

  int threads_;
  std::vector<std::thread> workers_;
  // (generation << 32) | next chunk (kClosed while a job is being set up): claiming a
  // chunk checks the generation, so a late worker cannot take a chunk of a later job
  // with an earlier job's function.
  std::atomic<std::uint64_t> cursor_{0};
  std::atomic<std::uint32_t> generation_{0};  // futex the workers sleep on
  std::atomic<int> done_{0};
  std::atomic<bool> stop_{false};
  std::atomic<void*> ctx_{nullptr};
  std::atomic<Trampoline> fn_{nullptr};
  std::atomic<int> chunks_shared_{0};
  static constexpr std::uint32_t kClosed = 0xffffffffu;
};

}  // namespace cocarry::sim
