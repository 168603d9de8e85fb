#include "sim/trial/trial_trace.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "sim/trial/trial_csv.hpp"

namespace cocarry::sim {
namespace {

// Divides by the whole number of steps per unit so that the result is the double nearest
// to the decimal (0.123, not 0.12300000000000001), which prints short.
double rounded(double value, double resolution) {
  if (!std::isfinite(value)) return value;
  const double steps = std::round(1.0 / resolution);
  const double r = std::round(value * steps) / steps;
  return r == 0 ? 0.0 : r;  // no "-0" for a small negative value
}

}  // namespace

int TrialTrace::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

TrialTrace make_trial_trace(double rate_hz, std::size_t rows) {
  TrialTrace trace;
  trace.rate_hz = rate_hz;
  for (const TraceColumnInfo& c : kTraceColumns) trace.columns.emplace_back(c.name);
  trace.values.reserve(rows * kTraceColumnCount);
  trace.phases.reserve(rows);
  trace.phase_names.reserve(32);  // more than the carry has phases: a new one does not reallocate
  return trace;
}

void append_trace_row(TrialTrace& trace, const std::array<double, kTraceColumnCount>& row,
                      const char* phase) {
  std::size_t index = 0;
  while (index < trace.phase_names.size() && trace.phase_names[index] != phase) ++index;
  if (index == trace.phase_names.size()) trace.phase_names.emplace_back(phase);
  trace.phases.push_back(static_cast<std::uint8_t>(index));
  for (std::size_t c = 0; c < kTraceColumnCount; ++c)
    trace.values.push_back(rounded(row[c], kTraceColumns[c].resolution));
}

nlohmann::json to_json(const TrialTrace& trace) {
  using nlohmann::json;
  const std::size_t n = trace.rows(), width = trace.columns.size();
  json names = json::array();
  json columns = json::object();
  for (std::size_t c = 0; c < width; ++c) {
    names.push_back(trace.columns[c]);
    if (c == 0) names.push_back(kTracePhaseColumn);
    json values = json::array();
    for (std::size_t r = 0; r < n; ++r) {
      const double v = trace.values[r * width + c];
      values.push_back(std::isfinite(v) ? json(v) : json(nullptr));
    }
    columns[trace.columns[c]] = std::move(values);
  }
  json phases = json::array();
  for (std::uint8_t p : trace.phases) phases.push_back(trace.phase_names.at(p));
  columns[kTracePhaseColumn] = std::move(phases);
  return {
      {"rate_hz", trace.rate_hz}, {"rows", n}, {"names", std::move(names)}, {"columns", std::move(columns)}};
}

TrialTrace trial_trace_from_json(const nlohmann::json& j) {
  TrialTrace trace;
  trace.rate_hz = j.at("rate_hz").get<double>();
  const std::size_t n = j.at("rows").get<std::size_t>();
  const nlohmann::json& columns = j.at("columns");
  for (const nlohmann::json& name : j.at("names")) {
    const std::string text = name.get<std::string>();
    if (text != kTracePhaseColumn) trace.columns.push_back(text);
  }
  if (trace.columns.empty() || trace.columns.front() != "t_s")
    throw std::invalid_argument("trace: the first column must be t_s");
  auto column = [&](const std::string& name) -> const nlohmann::json& {
    const nlohmann::json& values = columns.at(name);
    if (!values.is_array() || values.size() != n)
      throw std::invalid_argument("trace: column " + name + " must be an array of " + std::to_string(n));
    return values;
  };
  const std::size_t width = trace.columns.size();
  trace.values.assign(n * width, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t c = 0; c < width; ++c) {
    const nlohmann::json& values = column(trace.columns[c]);
    for (std::size_t r = 0; r < n; ++r)
      if (!values[r].is_null()) trace.values[r * width + c] = values[r].get<double>();
  }
  trace.phases.reserve(n);
  for (const nlohmann::json& p : column(kTracePhaseColumn)) {
    const std::string phase = p.get<std::string>();
    std::size_t index = 0;
    while (index < trace.phase_names.size() && trace.phase_names[index] != phase) ++index;
    if (index == trace.phase_names.size()) trace.phase_names.push_back(phase);
    if (index > 255) throw std::invalid_argument("trace: more than 256 phases");
    trace.phases.push_back(static_cast<std::uint8_t>(index));
  }
  return trace;
}

std::string to_csv(const TrialTrace& trace) {
  const std::size_t n = trace.rows(), width = trace.columns.size();
  std::string out;
  out.reserve((n + 1) * width * 8);
  for (std::size_t c = 0; c < width; ++c) {
    if (c > 0) out += ',';
    append_csv_text(out, trace.columns[c]);
    if (c == 0) (out += ',') += kTracePhaseColumn;
  }
  out += '\n';
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < width; ++c) {
      if (c > 0) out += ',';
      append_csv_number(out, trace.values[r * width + c]);
      if (c == 0) {
        out += ',';
        append_csv_text(out, trace.phase_names.at(trace.phases[r]));
      }
    }
    out += '\n';
  }
  return out;
}

}  // namespace cocarry::sim
