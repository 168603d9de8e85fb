#pragma once
// The option-table parser shared by the subcommands. A subcommand declares a table of
// OptionSpec<ItsOptions> and calls parse_options(); see kServeOptions in cli.cpp.

#include <algorithm>
#include <charconv>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace cocarry::cli {

inline constexpr std::string_view kProgram = "cocarry";

/// A reason for refusing a value, or nothing.
using OptionError = std::optional<std::string>;

template <class Options>
struct OptionSpec {
  std::string_view name;     ///< "--listen"
  std::string_view metavar;  ///< "HOST:PORT"; empty for a flag, which takes no value
  std::string_view help;
  /// Stores the value (for a flag: "") into options, or says why it is not valid.
  OptionError (*apply)(std::string_view value, Options& options);
};

enum class ParseOutcome {
  kRun,    ///< options are complete: run the subcommand
  kHelp,   ///< text holds help to print on stdout, exit 0
  kError,  ///< text holds a one-line reason to print on stderr, exit 2
};

template <class Options>
struct ParsedOptions {
  ParseOutcome outcome = ParseOutcome::kError;
  std::string text;
  Options options{};
};

/// Parses an unsigned or signed integer in [min, max]; no sign for unsigned types, no
/// trailing characters.
template <class T>
OptionError parse_integer(std::string_view text, T min, T max, T& out) {
  T value{};
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || value < min || value > max) {
    return "expected an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "], got '" +
           std::string(text) + "'";
  }
  out = value;
  return std::nullopt;
}

/// Parses a finite number in (0, max].
inline OptionError parse_positive_double(std::string_view text, double max, double& out) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || !(value > 0.0) || !(value <= max)) {
    std::ostringstream s;
    s << "expected a number in (0, " << max << "], got '" << text << "'";
    return s.str();
  }
  out = value;
  return std::nullopt;
}

template <class Options>
std::string command_help(std::string_view command, std::string_view summary,
                         std::span<const OptionSpec<Options>> specs) {
  std::ostringstream s;
  s << "usage: " << kProgram << ' ' << command << " [options]\n\n" << summary << "\n\noptions:\n";
  auto left_of = [](const OptionSpec<Options>& spec) {
    return spec.metavar.empty() ? std::string(spec.name)
                                : std::string(spec.name) + " " + std::string(spec.metavar);
  };
  std::size_t width = std::string_view("--help").size();
  for (const auto& spec : specs) width = std::max(width, left_of(spec).size());
  auto line = [&](const std::string& left, std::string_view help) {
    s << "  " << left << std::string(width + 2 - left.size(), ' ') << help << '\n';
  };
  for (const auto& spec : specs) line(left_of(spec), spec.help);
  line("--help", "show this help");
  return s.str();
}

/// Parses the arguments after the subcommand name ("--name value", "--name=value",
/// flags); a repeated option keeps the last value. Errors are one line starting with
/// "cocarry: COMMAND: ".
template <class Options>
ParsedOptions<Options> parse_options(std::string_view command, std::string_view summary,
                                     std::span<const OptionSpec<Options>> specs,
                                     std::span<const std::string> args) {
  ParsedOptions<Options> result;
  const std::string where = std::string(kProgram) + ": " + std::string(command) + ": ";
  auto fail = [&](std::string reason) {
    result.outcome = ParseOutcome::kError;
    result.text = where + std::move(reason);
    return result;
  };
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view arg = args[i];
    if (arg == "--help" || arg == "-h") {
      result.outcome = ParseOutcome::kHelp;
      result.text = command_help(command, summary, specs);
      return result;
    }
    if (!arg.starts_with("--")) return fail("unexpected argument '" + std::string(arg) + "'");
    std::string_view name = arg;
    std::optional<std::string_view> value;
    if (auto eq = arg.find('='); eq != std::string_view::npos) {
      name = arg.substr(0, eq);
      value = arg.substr(eq + 1);
    }
    const auto spec = std::find_if(specs.begin(), specs.end(), [&](const auto& s) { return s.name == name; });
    if (spec == specs.end()) {
      return fail("unknown option '" + std::string(name) + "' (try '" + std::string(kProgram) + " " +
                  std::string(command) + " --help')");
    }
    if (spec->metavar.empty()) {
      if (value) return fail("option " + std::string(name) + " takes no value");
      value = std::string_view{};
    } else if (!value) {
      if (i + 1 >= args.size()) return fail("option " + std::string(name) + " needs a value");
      value = args[++i];
    }
    if (auto e = spec->apply(*value, result.options))
      return fail("bad value for " + std::string(name) + ": " + *e);
  }
  result.outcome = ParseOutcome::kRun;
  return result;
}

}  // namespace cocarry::cli
