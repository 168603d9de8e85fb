#pragma once
// The headless subcommands: `cocarry run` (one trial), `cocarry experiment` (Table I)
// and `cocarry record` (an RGB-D sequence in the TUM layout). Each returns the process
// exit code: 0 on success, 1 when the trial or experiment failed, 2 for bad input.

#include <cstdint>
#include <string>

namespace cocarry::cli {

struct RunOptions {
  std::string parcours;  // built-in name or a JSON file
  std::uint64_t seed = 1;
  bool json = false;
};

struct ExperimentOptions {
  std::string parcours;
  int trials = 10;
  std::uint64_t seed = 1;
  bool json = false;
  int threads = 0;  // 0: one per core
};

struct RecordOptions {
  std::string parcours;
  std::string out_dir;
  std::uint64_t seed = 1;
  int width = 160, height = 120;
  double max_sim_time_s = 60.0;  // record at most this much of the trial
};

int run_trial_command(const RunOptions& options);
int run_experiment_command(const ExperimentOptions& options);
int run_record_command(const RecordOptions& options);

}  // namespace cocarry::cli
