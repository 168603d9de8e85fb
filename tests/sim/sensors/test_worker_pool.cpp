#include <gtest/gtest.h>

#include <atomic>
#include <vector>

#include "sim/sensors/worker_pool.hpp"

namespace cocarry::sim {
namespace {

TEST(WorkerPool, EveryChunkRunsExactlyOnceAcrossManyRuns) {
  for (int threads : {1, 2, 3}) {
    WorkerPool pool(threads);
    std::vector<std::atomic<int>> hits(64);
    for (int run = 0; run < 2000; ++run) {
      const int chunks = 1 + run % 64;
      for (auto& h : hits) h.store(0);
      auto job = [&](int c) { hits[static_cast<std::size_t>(c)].fetch_add(1); };
      pool.run(chunks, job);
      for (int c = 0; c < 64; ++c)
        ASSERT_EQ(hits[static_cast<std::size_t>(c)].load(), c < chunks ? 1 : 0)
            << "threads " << threads << " run " << run << " chunk " << c;
    }
  }
}

TEST(WorkerPool, RejectsZeroThreads) { EXPECT_THROW(WorkerPool(0), std::invalid_argument); }

}  // namespace
}  // namespace cocarry::sim
