#include "sim/trial/trial_csv.hpp"

#include <charconv>
#include <cmath>

namespace cocarry::sim {
namespace {

std::string snake(std::string name) {
  for (char& c : name)
    if (c == ' ' || c == ',' || c == '"') c = '_';
  return name;
}

}  // namespace

void append_csv_number(std::string& out, double value) {
  if (!std::isfinite(value)) return;
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  if (ec == std::errc()) out.append(buffer, end);
}

void append_csv_text(std::string& out, std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
    out.append(text);
    return;
  }
  out.push_back('"');
  for (char c : text) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  out.push_back('"');
}

std::string table_one_csv(const ExperimentSummary& summary, const std::vector<TrialResult>& results,
                          const std::vector<std::string>& extra_names,
                          const std::vector<std::vector<std::string>>& extra) {
  std::string out = "row,seed,success,failure_cause";
  for (const DurationColumn& c : summary.columns) ((out += ',') += snake(c.name)) += "_s";
  out += ",time_ratio,peak_force_n,mean_force_n,collisions,sim_time_s";
  for (const std::string& name : extra_names) (out += ',') += name;
  out += '\n';
  for (std::size_t i = 0; i < results.size(); ++i) {
    const TrialResult& r = results[i];
    out += std::to_string(i + 1) + ',' + std::to_string(r.seed) + ',' + (r.success ? "true" : "false") + ',';
    append_csv_text(out, r.failure_cause);
    for (const DurationColumn& c : summary.columns) {
      out += ',';
      if (i < c.values_s.size()) append_csv_number(out, c.values_s[i]);
    }
    for (double v : {r.time_ratio, r.peak_force_n, r.mean_force_n, static_cast<double>(r.collisions.size()),
                     r.sim_time_s}) {
      out += ',';
      append_csv_number(out, v);
    }
    if (i < extra.size())
      for (const std::string& cell : extra[i]) (out += ',') += cell;
    out += '\n';
  }
  // The summary lines carry durations only; the other cells stay empty.
  const std::size_t trailing = 5 + extra_names.size();
  auto summary_line = [&](const char* label, auto value_of) {
    out += std::string(label) + ",,,";
    for (const DurationColumn& c : summary.columns) {
      out += ',';
      append_csv_number(out, value_of(c));
    }
    out.append(trailing, ',');
    out += '\n';
  };
  summary_line("mean", [](const DurationColumn& c) { return c.mean_s; });
  summary_line("std", [](const DurationColumn& c) { return c.std_s; });
  bool paper = false;
  for (const DurationColumn& c : summary.columns) paper = paper || !c.paper_values_s.empty();
  if (paper) {
    summary_line("paper_mean", [](const DurationColumn& c) { return c.paper_mean_s; });
    summary_line("paper_std", [](const DurationColumn& c) { return c.paper_std_s; });
  }
  return out;
}

}  // namespace cocarry::sim
