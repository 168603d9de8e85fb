#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "server/cli_options.hpp"
#include "server/server_params.hpp"
#include "server/trial_commands.hpp"

namespace cocarry::cli {

/// `cocarry serve`: options as given on the command line. Unset optionals fall back to
/// the configuration file (--config), then to ServerParams' defaults.
struct ServeOptions {
  std::optional<std::string> host;
  std::optional<std::uint16_t> port;
  std::optional<std::string> data_dir;
  std::optional<std::string> web_root;
  std::optional<std::string> robot_dir;
  std::optional<std::string> model_file;
  bool learn = false;  // learn a missing model_file instead of refusing to start
  std::optional<std::string> config_file;
  std::optional<std::size_t> body_limit_bytes;
  std::optional<int> threads;
  std::optional<int> json_max_depth;
  std::optional<std::size_t> max_queued_tasks;
  std::optional<int> realtime_priority;
  std::optional<std::string> token_file;
  bool open_reads = false;
  std::optional<std::string> cors_origins;  // comma-separated
  std::optional<double> read_timeout_s;
  std::optional<double> heartbeat_hz;
};

/// One alternative per subcommand.
using CommandOptions = std::variant<ServeOptions, RunOptions, ExperimentOptions, RecordOptions,
                                    LearnModelOptions, GenerateParcoursOptions>;

struct ParsedCommandLine {
  ParseOutcome outcome = ParseOutcome::kError;
  std::string text;
  CommandOptions options;
};

/// Parses the arguments after the program name. Never throws and never exits.
ParsedCommandLine parse_command_line(const std::vector<std::string>& args);

/// Parses "HOST:PORT" ("127.0.0.1:8080", "[::1]:0", "localhost:80"). Returns the reason
/// on failure, nothing on success.
std::optional<std::string> parse_listen(std::string_view text, std::string& host, std::uint16_t& port);

/// The keys of the configuration file's "server" section, in the order `serve --help`
/// lists them.
std::vector<std::string> server_config_keys();

/// Combines command-line options, the configuration file's "server" section and the
/// defaults into validated parameters; creates the data directory. Throws
/// std::invalid_argument with the offending value in the message.
server::ServerParams resolve_server_params(const ServeOptions& options);

/// The whole program: parse, then run the subcommand. Returns the process exit code.
int run_main(const std::vector<std::string>& args);

}  // namespace cocarry::cli
