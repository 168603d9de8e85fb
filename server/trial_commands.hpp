#pragma once
// The headless subcommands: `cocarry run` (one trial), `cocarry experiment` (Table I),
// `cocarry record` (an RGB-D sequence in the TUM layout), `cocarry learn-model` (the
// table model) and `cocarry generate-parcours` (a room the robot has never seen). Each returns the process
// exit code: 0 on success, 1 when the trial or experiment failed, 2 for bad input.

#include <cstdint>
#include <memory>
#include <string>

namespace cocarry::sim {
struct TrialConfig;
class TableModelCache;
}  // namespace cocarry::sim
namespace cocarry::hw {
struct RobotDescription;
}

namespace cocarry::cli {

// Where a command finds the robot's files: the table model (model_file, or
// data_dir/table_model.bin) and the robot description (robot_dir, or the installed one:
// server/install_paths.hpp).
struct RobotFilesOptions {
  std::string data_dir = "data";
  std::string model_file;  // empty: in data_dir
  std::string robot_dir;   // empty: default_robot_dir()
  // A model_file that does not exist is learned and saved there only when set (a typo
  // must not silently cost a learning run and a 21 MB file); data_dir's is always learned.
  bool learn = false;
  std::string path() const { return model_file.empty() ? data_dir + "/table_model.bin" : model_file; }
  std::string urdf_path() const;
};

struct RunOptions {
  RobotFilesOptions store;
  // As ExperimentOptions': `run --seed N` with an experiment's parcours, population and
  // table runs that experiment's trial of seed N (its trace, its result).
  std::string parcours;              // a name, a file, or "generated[:difficulty]"
  std::string generated_difficulty;  // set when parcours is "generated...": easy, paper or hard
  std::string population = "paper";  // paper or varied
  bool random_table = false;         // generated parcours only
  std::uint64_t seed = 1;
  bool json = false;
  std::string trace_file;  // --trace: the trial's trace as CSV (sim/trial/trial_trace.hpp)
};

struct ExperimentOptions {
  RobotFilesOptions store;
  std::string parcours;              // a name, a file, or "generated[:difficulty]"
  std::string generated_difficulty;  // set when parcours is "generated...": easy, paper or hard
  std::string population = "paper";  // paper or varied
  bool random_table = false;         // generated parcours only
  bool reference = true;             // run the ideal passive partner for the time ratio
  int trials = 10;
  std::uint64_t seed = 1;
  bool json = false;
  std::string csv_file;  // --csv: Table I with every trial's figures as CSV
  int threads = 0;       // 0: one per core
};

struct RecordOptions {
  RobotFilesOptions store;
  std::string parcours;
  std::string out_dir;
  std::uint64_t seed = 1;
  int width = 160, height = 120;
  double max_sim_time_s = 60.0;  // record at most this much of the trial
  bool force = false;            // clear a non-empty out_dir instead of refusing
};

struct GenerateParcoursOptions {
  RobotFilesOptions store;  // the robot the feasibility check carries with
  std::uint64_t seed = 0;
  bool has_seed = false;
  std::string difficulty = "paper";  // easy, paper or hard
  bool random_table = false;         // --table random
  std::string out_file;              // empty: standard output
};

struct LearnModelOptions {
  RobotFilesOptions store;  // --out sets store.model_file
  int views = 24;
  bool json = false;
};

// The robot description of robot_dir; nullptr after printing one line naming what is wrong.
std::shared_ptr<const hw::RobotDescription> load_robot(const RobotFilesOptions& store);

// What every trial of a command brings along: the robot's description, and the model of
// the table config.parcours describes, loaded or (when its file does not exist) learned and
// saved (the paper's table in store.path(), others beside it in models/). Returns the
// model cache (for other tables' models), or nullptr after printing one line naming the
// unreadable or invalid file, or a store.model_file that does not exist without
// store.learn. Prints what it did on stderr when report is set.
[[nodiscard]] std::shared_ptr<sim::TableModelCache> load_robot_knowledge(const RobotFilesOptions& store,
                                                                         sim::TrialConfig& config,
                                                                         bool report = true);

// The one-line refusal of a --model FILE that does not exist without --learn, or empty.
std::string missing_model_problem(const std::string& model_file, bool learn);

int run_trial_command(const RunOptions& options);
int run_experiment_command(const ExperimentOptions& options);
int run_record_command(const RecordOptions& options);
int run_learn_model_command(const LearnModelOptions& options);
// Writes a generated, feasibility-checked parcours (sim/world/parcours_generator.hpp).
int run_generate_parcours_command(const GenerateParcoursOptions& options);

}  // namespace cocarry::cli
