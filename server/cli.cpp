#include "server/cli.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <span>
#include <sstream>
#include <stdexcept>

#include "core/version.hpp"
#include "server/cli_options.hpp"
#include "server/install_paths.hpp"
#include "server/trial_limits.hpp"

namespace cocarry::cli {
namespace {

namespace fs = std::filesystem;
using Error = OptionError;

constexpr std::size_t kMaxBodyLimitBytes = std::size_t{1} << 30;
constexpr int kMaxThreads = 64;
// Deeper documents would let nlohmann's recursive dump() and copy run out of stack.
constexpr int kMaxJsonDepth = 1000;
constexpr int kMaxRealtimePriority = 99;  // sched_get_priority_max(SCHED_FIFO) on Linux

const OptionSpec<ServeOptions> kServeOptions[] = {
    {"--listen", "HOST:PORT", "address to listen on (default 127.0.0.1:8080; port 0 picks a free port)",
     [](std::string_view v, ServeOptions& o) -> Error {
       std::string host;
       std::uint16_t port = 0;
       if (auto e = parse_listen(v, host, port)) return e;
       o.host = host;
       o.port = port;
       return std::nullopt;
     }},
    {"--data", "DIR", "directory for persistent data, created if missing (default ./data)",
     [](std::string_view v, ServeOptions& o) -> Error {
       if (v.empty()) return "expected a directory, got ''";
       o.data_dir = std::string(v);
       return std::nullopt;
     }},
    {"--model", "FILE",
     "table model file (default: DATA/table_model.bin, learned in the background and saved if missing); "
     "must exist unless --learn",
     [](std::string_view v, ServeOptions& o) -> Error {
       if (v.empty()) return "expected a file, got ''";
       o.model_file = std::string(v);
       return std::nullopt;
     }},
    {"--learn", "", "with --model FILE: learn the model and save it there when the file does not exist",
     [](std::string_view, ServeOptions& o) -> Error {
       o.learn = true;
       return std::nullopt;
     }},
    {"--web", "DIR",
     "root of the static dashboard files (default: PREFIX/share/cocarry/web beside the executable)",
     [](std::string_view v, ServeOptions& o) -> Error {
       if (v.empty()) return "expected a directory, got ''";
       o.web_root = std::string(v);
       return std::nullopt;
     }},
    {"--robot-dir", "DIR",
     "folder of the robot description cosero.urdf (default: PREFIX/share/cocarry/robot beside the "
     "executable)",
     [](std::string_view v, ServeOptions& o) -> Error {
       if (v.empty()) return "expected a directory, got ''";
       o.robot_dir = std::string(v);
       return std::nullopt;
     }},
    {"--config", "FILE", "JSON configuration; its \"server\" section sets the options below",
     [](std::string_view v, ServeOptions& o) -> Error {
       if (v.empty()) return "expected a file, got ''";
       o.config_file = std::string(v);
       return std::nullopt;
     }},
    {"--body-limit", "BYTES", "largest accepted request body (default 1048576)",
     [](std::string_view v, ServeOptions& o) -> Error {
       std::size_t n = 0;
       if (auto e = parse_integer<std::size_t>(v, 1, kMaxBodyLimitBytes, n)) return e;
       o.body_limit_bytes = n;
       return std::nullopt;
     }},
    {"--json-max-depth", "N", "deepest nesting of a JSON body or WebSocket message (default 64)",
     [](std::string_view v, ServeOptions& o) -> Error {
       int n = 0;
       if (auto e = parse_integer<int>(v, 1, kMaxJsonDepth, n)) return e;
       o.json_max_depth = n;
       return std::nullopt;
     }},
    {"--max-queued-tasks", "N",
     "tasks that may wait in the queue; beyond, POST /api/tasks is 429 (default 64)",
     [](std::string_view v, ServeOptions& o) -> Error {
       std::size_t n = 0;
       if (auto e = parse_integer<std::size_t>(v, 1, 1 << 20, n)) return e;
       o.max_queued_tasks = n;
       return std::nullopt;
     }},
    {"--realtime-priority", "N",
     "SCHED_FIFO priority 1..99 of the live robot's thread during a carry; 0: normal scheduling (default 50)",
     [](std::string_view v, ServeOptions& o) -> Error {
       int n = 0;
       if (auto e = parse_integer<int>(v, 0, kMaxRealtimePriority, n)) return e;
       o.realtime_priority = n;
       return std::nullopt;
     }},
    {"--token-file", "FILE",
     "bearer token (16+ of [A-Za-z0-9._~+-]) for the API, /metrics and /ws; required beyond loopback",
     [](std::string_view v, ServeOptions& o) -> Error {
       if (v.empty()) return "expected a file, got ''";
       o.token_file = std::string(v);
       return std::nullopt;
     }},
    {"--open-reads", "", "GET and HEAD need no token (mutating requests still do)",
     [](std::string_view, ServeOptions& o) -> Error {
       o.open_reads = true;
       return std::nullopt;
     }},
    {"--cors-origin", "ORIGINS", "comma-separated origins allowed cross-origin (default: none, CORS off)",
     [](std::string_view v, ServeOptions& o) -> Error {
       o.cors_origins = std::string(v);
       return std::nullopt;
     }},
    {"--threads", "N", "network threads (default 2)",
     [](std::string_view v, ServeOptions& o) -> Error {
       int n = 0;
       if (auto e = parse_integer<int>(v, 1, kMaxThreads, n)) return e;
       o.threads = n;
       return std::nullopt;
     }},
    {"--read-timeout", "SECONDS", "time allowed for a whole request or a keep-alive gap (default 15)",
     [](std::string_view v, ServeOptions& o) -> Error {
       double s = 0.0;
       if (auto e = parse_positive_double(v, 3600.0, s)) return e;
       o.read_timeout_s = s;
       return std::nullopt;
     }},
    {"--heartbeat-hz", "HZ", "rate of the WebSocket heartbeat (default 1)",
     [](std::string_view v, ServeOptions& o) -> Error {
       double hz = 0.0;
       if (auto e = parse_positive_double(v, 1000.0, hz)) return e;
       o.heartbeat_hz = hz;
       return std::nullopt;
     }},
};

// Options the trial subcommands share.
template <class Options>
OptionError set_parcours(std::string_view v, Options& o) {
  if (v.empty()) return "expected a built-in parcours name or a JSON file, got ''";
  o.parcours = std::string(v);
  return std::nullopt;
}
template <class Options>
OptionError set_parcours_or_generated(std::string_view v, Options& o) {
  if (v == "generated" || v.starts_with("generated:")) {
    const std::string_view difficulty = v == "generated" ? "paper" : v.substr(10);
    if (difficulty != "easy" && difficulty != "paper" && difficulty != "hard")
      return "expected generated, generated:easy, generated:paper or generated:hard, got '" + std::string(v) +
             "'";
    o.generated_difficulty = std::string(difficulty);
  }
  return set_parcours(v, o);
}
template <class Options>
OptionError set_table(std::string_view v, Options& o) {
  if (v != "paper" && v != "random") return "expected paper or random, got '" + std::string(v) + "'";
  o.random_table = v == "random";
  return std::nullopt;
}
template <class Options>
OptionError set_population(std::string_view v, Options& o) {
  if (v != "paper" && v != "varied") return "expected paper or varied, got '" + std::string(v) + "'";
  o.population = std::string(v);
  return std::nullopt;
}
template <class Options>
OptionError set_seed(std::string_view v, Options& o) {
  return parse_integer<std::uint64_t>(v, 0, static_cast<std::uint64_t>(server::kMaxSeed), o.seed);
}
template <class Options>
OptionError set_json(std::string_view, Options& o) {
  o.json = true;
  return std::nullopt;
}
template <class Options>
OptionError set_data(std::string_view v, Options& o) {
  if (v.empty()) return "expected a directory, got ''";
  o.store.data_dir = std::string(v);
  return std::nullopt;
}
template <class Options>
OptionError set_model(std::string_view v, Options& o) {
  if (v.empty()) return "expected a file, got ''";
  o.store.model_file = std::string(v);
  return std::nullopt;
}
template <class Options>
OptionError set_learn(std::string_view, Options& o) {
  o.store.learn = true;
  return std::nullopt;
}
template <class Options>
OptionError set_robot_dir(std::string_view v, Options& o) {
  if (v.empty()) return "expected a directory, got ''";
  o.store.robot_dir = std::string(v);
  return std::nullopt;
}
constexpr std::string_view kRobotDirHelp =
    "folder of the robot description cosero.urdf (default: PREFIX/share/cocarry/robot beside the executable)";
constexpr std::string_view kDataHelp =
    "directory of stored data; the table model is DIR/table_model.bin, learned and saved there at the first "
    "start (default ./data)";
constexpr std::string_view kModelHelp =
    "table model file instead of the data directory's; must exist unless --learn";
constexpr std::string_view kLearnHelp =
    "with --model FILE: learn the model and save it there when the file does not exist";

const OptionSpec<RunOptions> kRunOptions[] = {
    {"--parcours", "NAME|FILE|generated[:DIFFICULTY]",
     "parcours to carry through (parcours1, parcours2, a JSON file, or generated from the seed as in an "
     "experiment); required",
     set_parcours_or_generated<RunOptions>},
    {"--population", "paper|varied",
     "the paper's guide (default) or the one an experiment draws for this seed", set_population<RunOptions>},
    {"--human", "paper|varied", "the same as --population", set_population<RunOptions>},
    {"--table", "paper|random", "with a generated parcours: the paper's table (default) or the seed's",
     set_table<RunOptions>},
    {"--seed", "N", "seed of the trial (default 1); with an experiment's options, its trial of this seed",
     set_seed<RunOptions>},
    {"--json", "", "print the result as JSON", set_json<RunOptions>},
    {"--trace", "FILE", "write the trial's trace (10 Hz: poses, commands, forces, tracker) as CSV",
     [](std::string_view v, RunOptions& o) -> Error {
       if (v.empty()) return "expected a file, got ''";
       o.trace_file = std::string(v);
       return std::nullopt;
     }},
    {"--data", "DIR", kDataHelp, set_data<RunOptions>},
    {"--model", "FILE", kModelHelp, set_model<RunOptions>},
    {"--learn", "", kLearnHelp, set_learn<RunOptions>},
    {"--robot-dir", "DIR", kRobotDirHelp, set_robot_dir<RunOptions>},
};

const OptionSpec<ExperimentOptions> kExperimentOptions[] = {
    {"--parcours", "NAME|FILE|generated[:DIFFICULTY]",
     "parcours of the experiment, or one generated per trial from its seed (easy, paper or hard; "
     "default paper); required",
     set_parcours_or_generated<ExperimentOptions>},
    {"--population", "paper|varied",
     "the paper's guide for every trial (default) or one drawn per trial (the API's population)",
     set_population<ExperimentOptions>},
    {"--human", "paper|varied", "the same as --population (kept for scripts)",
     set_population<ExperimentOptions>},
    {"--table", "paper|random", "with generated parcours: the paper's table (default) or one drawn per trial",
     set_table<ExperimentOptions>},
    {"--no-reference", "", "skip the ideal passive partner's run per trial (no time ratio)",
     [](std::string_view, ExperimentOptions& o) -> Error {
       o.reference = false;
       return std::nullopt;
     }},
    {"--trials", "N", "number of trials, seeds S..S+N-1 (default 10)",
     [](std::string_view v, ExperimentOptions& o) -> Error {
       return parse_integer<int>(v, 1, server::kMaxTrials, o.trials);
     }},
    {"--seed", "S", "first seed (default 1)", set_seed<ExperimentOptions>},
    {"--threads", "N", "trials run at once (default: one per core)",
     [](std::string_view v, ExperimentOptions& o) -> Error {
       return parse_integer<int>(v, 1, kMaxThreads, o.threads);
     }},
    {"--json", "", "print the experiment as JSON (the shape of GET /api/experiments/{id}: trials, table)",
     set_json<ExperimentOptions>},
    {"--csv", "FILE", "also write Table I with every trial's figures as CSV",
     [](std::string_view v, ExperimentOptions& o) -> Error {
       if (v.empty()) return "expected a file, got ''";
       o.csv_file = std::string(v);
       return std::nullopt;
     }},
    {"--data", "DIR", kDataHelp, set_data<ExperimentOptions>},
    {"--model", "FILE", kModelHelp, set_model<ExperimentOptions>},
    {"--learn", "", kLearnHelp, set_learn<ExperimentOptions>},
    {"--robot-dir", "DIR", kRobotDirHelp, set_robot_dir<ExperimentOptions>},
};

const OptionSpec<RecordOptions> kRecordOptions[] = {
    {"--parcours", "NAME|FILE", "parcours of the recorded trial; required", set_parcours<RecordOptions>},
    {"--out", "DIR", "folder for the TUM RGB-D sequence (created; must be empty unless --force); required",
     [](std::string_view v, RecordOptions& o) -> Error {
       if (v.empty()) return "expected a directory, got ''";
       o.out_dir = std::string(v);
       return std::nullopt;
     }},
    {"--seed", "N", "seed of the trial (default 1)", set_seed<RecordOptions>},
    {"--resolution", "WxH", "160x120 (default) or 640x480",
     [](std::string_view v, RecordOptions& o) -> Error {
       if (v == "160x120")
         o.width = 160, o.height = 120;
       else if (v == "640x480")
         o.width = 640, o.height = 480;
       else
         return "expected 160x120 or 640x480, got '" + std::string(v) + "'";
       return std::nullopt;
     }},
    {"--duration", "SECONDS", "record at most this much sim time (default 60)",
     [](std::string_view v, RecordOptions& o) -> Error {
       return parse_positive_double(v, 3600.0, o.max_sim_time_s);
     }},
    {"--force", "", "clear a non-empty --out folder (default: refuse it)",
     [](std::string_view, RecordOptions& o) -> Error {
       o.force = true;
       return std::nullopt;
     }},
    {"--data", "DIR", kDataHelp, set_data<RecordOptions>},
    {"--model", "FILE", kModelHelp, set_model<RecordOptions>},
    {"--learn", "", kLearnHelp, set_learn<RecordOptions>},
    {"--robot-dir", "DIR", kRobotDirHelp, set_robot_dir<RecordOptions>},
};

const OptionSpec<LearnModelOptions> kLearnModelOptions[] = {
    {"--out", "FILE", "where to save the model (default: DIR/table_model.bin of --data)",
     set_model<LearnModelOptions>},
    {"--data", "DIR", "data directory whose table model to re-learn (default ./data)",
     set_data<LearnModelOptions>},
    {"--views", "N", "training views (default 24)",
     [](std::string_view v, LearnModelOptions& o) -> Error { return parse_integer<int>(v, 3, 64, o.views); }},
    {"--json", "", "print the per-view marker pose errors and the model's size as JSON",
     set_json<LearnModelOptions>},
    {"--robot-dir", "DIR", kRobotDirHelp, set_robot_dir<LearnModelOptions>},
};

const OptionSpec<GenerateParcoursOptions> kGenerateParcoursOptions[] = {
    {"--seed", "N", "seed of the parcours; required",
     [](std::string_view v, GenerateParcoursOptions& o) -> Error {
       o.has_seed = true;
       return parse_integer<std::uint64_t>(v, 0, static_cast<std::uint64_t>(server::kMaxSeed), o.seed);
     }},
    {"--difficulty", "easy|paper|hard", "how tight (default paper)",
     [](std::string_view v, GenerateParcoursOptions& o) -> Error {
       if (v != "easy" && v != "paper" && v != "hard")
         return "expected easy, paper or hard, got '" + std::string(v) + "'";
       o.difficulty = std::string(v);
       return std::nullopt;
     }},
    {"--table", "paper|random", "the paper's table (default) or a random one",
     set_table<GenerateParcoursOptions>},
    {"--out", "FILE", "where to write the parcours JSON (default: standard output)",
     [](std::string_view v, GenerateParcoursOptions& o) -> Error {
       if (v.empty()) return "expected a file, got ''";
       o.out_file = std::string(v);
       return std::nullopt;
     }},
    {"--robot-dir", "DIR", kRobotDirHelp, set_robot_dir<GenerateParcoursOptions>},
};

ParsedCommandLine error(std::string message) {
  return {ParseOutcome::kError, std::string(kProgram) + ": " + std::move(message), {}};
}

// Lifts a subcommand's ParsedOptions into the program's ParsedCommandLine.
template <class Options>
ParsedCommandLine lift(ParsedOptions<Options>&& p) {
  return {p.outcome, std::move(p.text), CommandOptions{std::move(p.options)}};
}

// Adding a subcommand (run, experiment, record): give it an options struct and an
// OptionSpec table (flags have an empty metavar), add the struct to CommandOptions in
// cli.hpp, an entry to kCommands below, and an operator() to Runner in run_main.
struct CommandSpec {
  std::string_view name;
  std::string_view summary;
  ParsedCommandLine (*parse)(const std::vector<std::string>& args);
};

constexpr std::string_view kServeSummary =
    "Run the HTTP/WebSocket server: the JSON API under /api/, telemetry on /ws and the dashboard.";

constexpr std::string_view kRunSummary =
    "Run one headless carry trial as fast as the machine allows and print its result.";
constexpr std::string_view kExperimentSummary =
    "Run N carry trials in parallel and print Table I beside the paper's figures.";
constexpr std::string_view kRecordSummary =
    "Record a carry trial's RGB-D frames with ground truth in the TUM RGB-D layout.";
constexpr std::string_view kGenerateParcoursSummary =
    "Write a generated parcours that the ideal passive partner has carried through without collision.";
constexpr std::string_view kLearnModelSummary =
    "Re-learn the table model from rendered views with the checkerboard marker and save it.";

// Parses a trial subcommand and insists on its required options.
template <class Options, std::size_t N>
ParsedCommandLine parse_trial(std::string_view name, std::string_view summary,
                              const OptionSpec<Options> (&specs)[N], const std::vector<std::string>& args,
                              bool needs_out) {
  ParsedOptions<Options> p =
      parse_options<Options>(name, summary, specs, std::span<const std::string>(args).subspan(1));
  if (p.outcome == ParseOutcome::kRun) {
    if (p.options.parcours.empty()) return error(std::string(name) + ": --parcours is required");
    if constexpr (requires { p.options.out_dir; })
      if (needs_out && p.options.out_dir.empty()) return error(std::string(name) + ": --out is required");
    // As POST /api/experiments: every trial's seed is in range.
    if constexpr (requires { p.options.trials; })
      if (p.options.seed + static_cast<std::uint64_t>(p.options.trials) - 1 >
          static_cast<std::uint64_t>(server::kMaxSeed))
        return error(std::string(name) + ": --seed + --trials - 1 must be at most " +
                     std::to_string(server::kMaxSeed));
  }
  return lift(std::move(p));
}

std::string server_config_help();  // the keys of --config's file, below

const CommandSpec kCommands[] = {
    {"serve", kServeSummary,
     [](const std::vector<std::string>& args) {
       ParsedCommandLine p = lift(parse_options<ServeOptions>("serve", kServeSummary, kServeOptions,
                                                              std::span<const std::string>(args).subspan(1)));
       if (p.outcome == ParseOutcome::kHelp) p.text += server_config_help();
       return p;
     }},
    {"run", kRunSummary,
     [](const std::vector<std::string>& args) {
       return parse_trial("run", kRunSummary, kRunOptions, args, false);
     }},
    {"experiment", kExperimentSummary,
     [](const std::vector<std::string>& args) {
       return parse_trial("experiment", kExperimentSummary, kExperimentOptions, args, false);
     }},
    {"record", kRecordSummary,
     [](const std::vector<std::string>& args) {
       return parse_trial("record", kRecordSummary, kRecordOptions, args, true);
     }},
    {"learn-model", kLearnModelSummary,
     [](const std::vector<std::string>& args) {
       return lift(parse_options<LearnModelOptions>("learn-model", kLearnModelSummary, kLearnModelOptions,
                                                    std::span<const std::string>(args).subspan(1)));
     }},
    {"generate-parcours", kGenerateParcoursSummary,
     [](const std::vector<std::string>& args) {
       auto p = parse_options<GenerateParcoursOptions>("generate-parcours", kGenerateParcoursSummary,
                                                       kGenerateParcoursOptions,
                                                       std::span<const std::string>(args).subspan(1));
       if (p.outcome == ParseOutcome::kRun && !p.options.has_seed)
         return error("generate-parcours: --seed is required");
       return lift(std::move(p));
     }},
};

std::string program_help() {
  std::ostringstream s;
  s << "usage: " << kProgram << " <command> [options]\n\n"
    << "cocarry: a robot that carries a table together with a person.\n\ncommands:\n";
  std::size_t width = 0;
  for (const auto& c : kCommands) width = std::max(width, c.name.size() + 2);
  for (const auto& c : kCommands)
    s << "  " << c.name << std::string(width - c.name.size(), ' ') << c.summary << '\n';
  s << "\noptions:\n  " << std::left << std::setw(static_cast<int>(width)) << "--help"
    << "show this help\n  " << std::setw(static_cast<int>(width)) << "--version"
    << "print the version\n\n"
    << "Run '" << kProgram << " <command> --help' for the options of a command.\n";
  return s.str();
}

// The "server" section of the configuration file, or null. Every other top-level key
// is refused: it is an option put in the wrong place, which would be silently ignored.
nlohmann::json load_server_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read configuration file '" + path + "'");
  nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
  if (doc.is_discarded()) throw std::invalid_argument("configuration file '" + path + "' is not valid JSON");
  if (!doc.is_object())
    throw std::invalid_argument("configuration file '" + path + "' must hold a JSON object");
  for (const auto& [key, value] : doc.items())
    if (key != "server")
      throw std::invalid_argument("configuration '" + path + "': key \"" + key +
                                  "\" is not under \"server\" (the options go in {\"server\": {...}}; see "
                                  "'cocarry serve --help')");
  if (!doc.contains("server")) return nullptr;
  const nlohmann::json& section = doc["server"];
  if (!section.is_object())
    throw std::invalid_argument("configuration '" + path + "': \"server\" must be an object");
  return section;
}

// Where a configuration value goes, and how it is read.
struct ConfigTarget {
  const std::string& file;
  fs::path base;  // relative paths are relative to the configuration file
  server::ServerParams& params;
  std::string& token_file;
  std::string path_of(const std::string& s) const {
    return fs::path(s).is_absolute() ? s : (base / s).string();
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument("configuration '" + file + "': server." + key + " " + what);
  }
  std::string string(const std::string& key, const nlohmann::json& v) const {
    if (!v.is_string()) fail(key, "must be a string, got " + v.dump());
    return v.get<std::string>();
  }
  double number(const std::string& key, const nlohmann::json& v) const {
    if (!v.is_number()) fail(key, "must be a number, got " + v.dump());
    return v.get<double>();
  }
  std::size_t count(const std::string& key, const nlohmann::json& v) const {
    if (!v.is_number_unsigned()) fail(key, "must be a non-negative integer, got " + v.dump());
    return v.get<std::size_t>();
  }
  int small_count(const std::string& key, const nlohmann::json& v) const {
    return static_cast<int>(std::min<std::size_t>(count(key, v), 1 << 20));
  }
};

struct ConfigKey {
  std::string_view key;
  std::string_view value;  // what the value is, for the help
  std::string_view help;
  void (*apply)(const std::string& key, const nlohmann::json& v, const ConfigTarget& t);
};

// Every key of the configuration file's "server" section: what `serve --help` lists and
// deploy/cocarry.example.json shows (a test keeps the three in step).
const ConfigKey kServerConfigKeys[] = {
    {"listen", "\"HOST:PORT\"", "as --listen",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       if (auto e = parse_listen(t.string(k, v), t.params.host, t.params.port)) t.fail(k, *e);
     }},
    {"data_dir", "\"DIR\"", "as --data (relative to the configuration file)",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.data_dir = t.path_of(t.string(k, v));
     }},
    {"web_root", "\"DIR\"", "as --web",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.web_root = t.path_of(t.string(k, v));
     }},
    {"robot_dir", "\"DIR\"", "as --robot-dir",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.robot_dir = t.path_of(t.string(k, v));
     }},
    {"token_file", "\"FILE\"", "as --token-file",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.token_file = t.path_of(t.string(k, v));
     }},
    {"open_reads", "true|false", "as --open-reads",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       if (!v.is_boolean()) t.fail(k, "must be true or false");
       t.params.access.open_reads = v.get<bool>();
     }},
    {"cors_origins", "[\"ORIGIN\", ...]", "as --cors-origin",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       if (!v.is_array() || !std::all_of(v.begin(), v.end(), [](const auto& o) { return o.is_string(); }))
         t.fail(k, "must be an array of strings");
       t.params.access.cors_origins = v.get<std::vector<std::string>>();
     }},
    {"body_limit_bytes", "N", "as --body-limit",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.body_limit_bytes = t.count(k, v);
     }},
    {"json_max_depth", "N", "as --json-max-depth",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.json_max_depth = t.small_count(k, v);
     }},
    {"header_limit_bytes", "N", "largest request line plus header fields; larger get 431 (default 16384)",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.header_limit_bytes = t.count(k, v);
     }},
    {"threads", "N", "as --threads",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.threads = t.small_count(k, v);
     }},
    {"read_timeout_s", "SECONDS", "as --read-timeout",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.read_timeout_s = t.number(k, v);
     }},
    {"write_timeout_s", "SECONDS", "a response not taken by the client within this closes it (default 30)",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.write_timeout_s = t.number(k, v);
     }},
    {"heartbeat_hz", "HZ", "as --heartbeat-hz",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.heartbeat_hz = t.number(k, v);
     }},
    {"ws_queue_messages", "N",
     "messages queued per WebSocket client; when full the oldest is dropped (default 64)",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.ws_queue_messages = t.count(k, v);
     }},
    {"ws_send_buffer_bytes", "BYTES", "kernel send buffer of a WebSocket connection; 0 = the OS default",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.ws_send_buffer_bytes = t.count(k, v);
     }},
    {"max_queued_tasks", "N", "as --max-queued-tasks",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.max_queued_tasks = t.count(k, v);
     }},
    {"max_experiment_trials", "N",
     "experiment trials that may be queued or running; beyond, POST /api/experiments is 429 (default 1000)",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.max_experiment_trials = t.count(k, v);
     }},
    {"realtime_priority", "N",
     "SCHED_FIFO priority 1..99 of the live robot's thread during a carry; 0: normal scheduling (default 50)",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.realtime_priority =
           static_cast<int>(std::min<std::size_t>(t.count(k, v), kMaxRealtimePriority + 1));
     }},
    {"shutdown_grace_s", "SECONDS", "on shutdown, connections still open after this are cut (default 1)",
     [](const std::string& k, const nlohmann::json& v, const ConfigTarget& t) {
       t.params.shutdown_grace_s = t.number(k, v);
     }},
};

void apply_server_config(const nlohmann::json& section, const std::string& file, server::ServerParams& p,
                         std::string& token_file) {
  const ConfigTarget target{file, fs::path(file).parent_path(), p, token_file};
  for (const auto& [key, value] : section.items()) {
    const auto spec = std::find_if(std::begin(kServerConfigKeys), std::end(kServerConfigKeys),
                                   [&](const ConfigKey& c) { return c.key == key; });
    if (spec == std::end(kServerConfigKeys))
      throw std::invalid_argument("configuration '" + file + "': unknown key server." + key +
                                  " (see 'cocarry serve --help')");
    spec->apply(key, value, target);
  }
}

// The configuration keys, after serve's options in its help.
std::string server_config_help() {
  std::ostringstream s;
  s << "\nconfiguration file (--config FILE): a JSON object {\"server\": {...}} with these keys, each\n"
       "optional; options given on the command line win (deploy/cocarry.example.json has them all):\n";
  std::size_t width = 0;
  for (const ConfigKey& c : kServerConfigKeys) width = std::max(width, c.key.size() + 1 + c.value.size());
  for (const ConfigKey& c : kServerConfigKeys) {
    const std::string left = std::string(c.key) + " " + std::string(c.value);
    s << "  " << left << std::string(width + 2 - left.size(), ' ') << c.help << '\n';
  }
  return s.str();
}

// The token file's content without surrounding whitespace (a trailing newline).
std::string read_token(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("cannot read token file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  std::string token = text.str();
  const auto first = token.find_first_not_of(" \t\r\n");
  const auto last = token.find_last_not_of(" \t\r\n");
  token = first == std::string::npos ? std::string() : token.substr(first, last - first + 1);
  if (const std::string problem = server::token_problem(token); !problem.empty())
    throw std::invalid_argument("token file '" + path + "': the token " + problem);
  return token;
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

template <class T>
void check_range(const char* name, T value, T min, T max) {
  if (!(value >= min && value <= max)) {
    std::ostringstream s;
    s << name << " must be in [" << min << ", " << max << "], got " << value;
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

std::optional<std::string> parse_listen(std::string_view text, std::string& host, std::uint16_t& port) {
  const std::string quoted = "'" + std::string(text) + "'";
  const auto colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) return "expected HOST:PORT, got " + quoted;
  std::string_view h = text.substr(0, colon);
  std::string_view port_text = text.substr(colon + 1);
  std::string candidate;
  if (h.front() == '[') {
    if (h.size() < 3 || h.back() != ']') return "expected [IPv6]:PORT, got " + quoted;
    candidate = std::string(h.substr(1, h.size() - 2));
    in6_addr a6{};
    if (inet_pton(AF_INET6, candidate.c_str(), &a6) != 1) return "not an IPv6 address in " + quoted;
  } else if (h == "localhost") {
    candidate = "127.0.0.1";
  } else {
    candidate = std::string(h);
    in_addr a4{};
    if (inet_pton(AF_INET, candidate.c_str(), &a4) != 1) return "not an IPv4 address in " + quoted;
  }
  std::uint16_t p = 0;
  if (auto e = parse_integer<std::uint16_t>(port_text, 0, 65535, p)) return "bad port: " + *e;
  host = candidate;
  port = p;
  return std::nullopt;
}

std::vector<std::string> server_config_keys() {
  std::vector<std::string> keys;
  for (const ConfigKey& c : kServerConfigKeys) keys.emplace_back(c.key);
  return keys;
}

ParsedCommandLine parse_command_line(const std::vector<std::string>& args) {
  if (args.empty()) return error("missing command (try '" + std::string(kProgram) + " --help')");
  const std::string& first = args.front();
  if (first == "--help" || first == "-h" || first == "help") return {ParseOutcome::kHelp, program_help(), {}};
  if (first == "--version") return {ParseOutcome::kHelp, std::string(kProgram) + " " + kVersion + "\n", {}};
  for (const auto& c : kCommands) {
    if (c.name == first) return c.parse(args);
  }
  if (first.starts_with("-"))
    return error("unknown option '" + first + "' (try '" + std::string(kProgram) + " --help')");
  return error("unknown command '" + first + "' (try '" + std::string(kProgram) + " --help')");
}

server::ServerParams resolve_server_params(const ServeOptions& o) {
  server::ServerParams p;
  std::string token_file;
  p.web_root = default_web_root().string();
  p.robot_dir = default_robot_dir().string();
  if (o.config_file) {
    nlohmann::json section = load_server_config(*o.config_file);
    if (!section.is_null()) apply_server_config(section, *o.config_file, p, token_file);
  }
  if (o.host) p.host = *o.host;
  if (o.port) p.port = *o.port;
  if (o.data_dir) p.data_dir = *o.data_dir;
  if (o.web_root) p.web_root = *o.web_root;
  if (o.robot_dir) p.robot_dir = *o.robot_dir;
  if (o.body_limit_bytes) p.body_limit_bytes = *o.body_limit_bytes;
  if (o.threads) p.threads = *o.threads;
  if (o.json_max_depth) p.json_max_depth = *o.json_max_depth;
  if (o.max_queued_tasks) p.max_queued_tasks = *o.max_queued_tasks;
  if (o.realtime_priority) p.realtime_priority = *o.realtime_priority;
  if (o.token_file) token_file = *o.token_file;
  if (o.open_reads) p.access.open_reads = true;
  if (o.cors_origins) p.access.cors_origins = split_list(*o.cors_origins);
  if (!token_file.empty()) p.access.token = read_token(token_file);
  if (p.access.token.empty() && !server::is_loopback_host(p.host))
    throw std::invalid_argument("listening on " + p.host +
                                " reaches beyond this machine: give --token-file FILE (a bearer token) "
                                "or listen on 127.0.0.1");
  if (o.read_timeout_s) p.read_timeout_s = *o.read_timeout_s;
  if (o.heartbeat_hz) p.heartbeat_hz = *o.heartbeat_hz;

  check_range<std::size_t>("body_limit_bytes", p.body_limit_bytes, 1, kMaxBodyLimitBytes);
  check_range<std::size_t>("header_limit_bytes", p.header_limit_bytes, 256, 1 << 20);
  check_range<int>("json_max_depth", p.json_max_depth, 1, kMaxJsonDepth);
  check_range<int>("threads", p.threads, 1, kMaxThreads);
  check_range<std::size_t>("ws_queue_messages", p.ws_queue_messages, 1, 1 << 16);
  check_range<double>("read_timeout_s", p.read_timeout_s, 1e-3, 3600.0);
  check_range<std::size_t>("ws_send_buffer_bytes", p.ws_send_buffer_bytes, 0, 1 << 26);
  check_range<double>("write_timeout_s", p.write_timeout_s, 1e-3, 3600.0);
  check_range<double>("heartbeat_hz", p.heartbeat_hz, 1e-3, 1000.0);
  check_range<double>("shutdown_grace_s", p.shutdown_grace_s, 0.0, 60.0);
  check_range<std::size_t>("max_queued_tasks", p.max_queued_tasks, 1, 1 << 20);
  check_range<std::size_t>("max_experiment_trials", p.max_experiment_trials, 1, 1 << 20);
  check_range<int>("realtime_priority", p.realtime_priority, 0, kMaxRealtimePriority);

  std::error_code ec;
  if (!fs::is_directory(p.web_root, ec))
    throw std::invalid_argument("web root '" + p.web_root + "' is not a directory");
  if (!fs::is_directory(p.robot_dir, ec))
    throw std::invalid_argument("robot folder '" + p.robot_dir + "' is not a directory");
  fs::create_directories(p.data_dir, ec);
  if (ec || !fs::is_directory(p.data_dir)) {
    throw std::invalid_argument("cannot create data directory '" + p.data_dir + "': " + ec.message());
  }
  return p;
}

}  // namespace cocarry::cli
