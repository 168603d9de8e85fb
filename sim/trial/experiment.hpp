#pragma once
// The paper's experiment (section VII, Table I): N trials of one parcours with seeds
// S .. S+N-1, each in a world of its own, run in parallel on a pool of threads. The
// results do not depend on the number of threads.

#include <atomic>
#include <functional>
#include <vector>

#include "sim/trial/run_trial.hpp"

namespace cocarry::sim {

struct ExperimentSpec {
  TrialConfig trial;  // its seed is the first seed
  int trials = 10;
  int threads = 0;  // 0: one per core
};

// Called from worker threads (serialised by the runner) as each trial finishes, with
// the number finished so far.
using TrialDone = std::function<void(const TrialResult& result, int finished, int total)>;

// Results in seed order. Trials not started when `cancel` becomes true are skipped
// (missing from the result). Throws std::invalid_argument for trials < 1.
std::vector<TrialResult> run_experiment(const ExperimentSpec& spec, const TrialDone& on_done = {},
                                        const std::atomic<bool>* cancel = nullptr);

}  // namespace cocarry::sim
