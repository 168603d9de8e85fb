#pragma once
// The paper's experiment (section VII, Table I) and its generalisation to populations:
// N trials with seeds S .. S+N-1, each in a world of its own, run in parallel on a pool
// of threads. A trial's seed fixes its human (drawn from the population) and, for
// generated parcours, its room and table. The results do not depend on the number of
// threads.

#include <atomic>
#include <functional>
#include <vector>

#include "sim/trial/run_trial.hpp"
#include "sim/trial/table_model.hpp"
#include "sim/world/parcours_generator.hpp"
#include "sim/world/population.hpp"

namespace cocarry::sim {

// Parcours drawn per trial (parcours_generator.hpp) instead of the spec's fixed one.
struct GeneratedParcoursSpec {
  Difficulty difficulty = Difficulty::paper;
  bool random_table = false;  // each room with a table of its own
};

struct ExperimentSpec {
  // Every trial's configuration; its seed is the first seed. Its table_model is used for
  // its parcours' table; other tables' models come from `models`.
  TrialConfig trial;
  int trials = 10;
  int threads = 0;  // 0: one per core
  // paper: trial.world.human for every trial (HumanParams{} unless set); varied: each
  // trial's human is sample_human(varied, seed).
  Population population = Population::paper;
  std::optional<GeneratedParcoursSpec> generated;  // nullopt: trial.parcours for every trial
  // Run each trial's human and parcours also with the ideal passive partner, for
  // TrialResult::time_ratio.
  bool reference = true;
  // The models of tables other than trial.parcours.table (generated random tables);
  // required when such a table occurs.
  std::shared_ptr<TableModelCache> models;
};

// The configuration of the experiment's trial `index` (0-based): seed, human, parcours and
// table model. Throws what the generator throws (std::runtime_error) and
// std::invalid_argument when a table needs a model and spec.models is null.
TrialConfig experiment_trial(const ExperimentSpec& spec, int index);

// One trial of the experiment: experiment_trial, run_trial and, with spec.reference, the
// passive reference run for the time ratio. When the observer aborts (during the trial or
// its reference run) the result's failure is kAbortedFailure and it has no reference.
TrialResult run_experiment_trial(const ExperimentSpec& spec, int index, TrialObserver* observer = nullptr);

// Trials run at once: spec.threads (0: one per core), at most spec.trials.
int experiment_threads(const ExperimentSpec& spec);

// Called from worker threads (serialised by the runner) as each trial finishes, with
// the number finished so far.
using TrialDone = std::function<void(const TrialResult& result, int finished, int total)>;

// Results in seed order. When `cancel` becomes true, trials not started are skipped and
// trials in flight are aborted within a control cycle (their reference run too); neither
// is in the result, nor reported to on_done. Throws std::invalid_argument for trials < 1.
std::vector<TrialResult> run_experiment(const ExperimentSpec& spec, const TrialDone& on_done = {},
                                        const std::atomic<bool>* cancel = nullptr);

}  // namespace cocarry::sim
