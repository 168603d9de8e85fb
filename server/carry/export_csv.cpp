#include "server/carry/export_csv.hpp"

#include <nlohmann/json.hpp>

#include "server/carry/carry_request.hpp"
#include "sim/trial/trial_csv.hpp"
#include "sim/trial/trial_json.hpp"
#include "sim/trial/trial_trace.hpp"

namespace cocarry::server {
namespace {

using nlohmann::json;

std::string cell(const std::string& text) {
  std::string out;
  sim::append_csv_text(out, text);
  return out;
}

std::string number_cell(const json& value) {
  std::string out;
  if (value.is_number()) sim::append_csv_number(out, value.get<double>());
  return out;
}

std::string parcours_of(const json& request) {
  if (!request.is_object() || !request.contains("parcours")) return "";
  const json& p = request.at("parcours");
  if (p.is_string()) return p.get<std::string>();
  return p.is_object() ? p.value("name", std::string("inline")) : "";
}

}  // namespace

ResponseFormat response_format(const ApiRequest& request) {
  if (const auto it = request.query.find("format"); it != request.query.end()) {
    if (it->second == "csv") return ResponseFormat::csv;
    if (it->second == "json") return ResponseFormat::json;
    throw FieldError("format", "must be json or csv, got '" + it->second + "'");
  }
  return request.accept.find("text/csv") != std::string::npos ? ResponseFormat::csv : ResponseFormat::json;
}

ApiResponse csv_response(std::string body, const std::string& filename) {
  ApiResponse r;
  r.status = 200;
  r.content_type = "text/csv; charset=utf-8";
  r.body = std::move(body);
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + filename + "\"");
  return r;
}

std::string tasks_csv(const std::vector<TaskRecord>& tasks) {
  std::string out =
      "id,type,state,phase,parcours,seed,pace,experiment,created_at,started_at,finished_at,success,"
      "failure_cause,goal_time_s,time_ratio,peak_force_n,mean_force_n,collisions,sim_time_s,wall_time_s,"
      "error\n";
  for (const TaskRecord& t : tasks) {
    const json request = json::parse(t.request_json, nullptr, false);
    const json result = t.result_json.empty() ? json() : json::parse(t.result_json, nullptr, false);
    const bool has_result = result.is_object();
    auto field = [&](const char* name) {
      return has_result && result.contains(name) ? result[name] : json();
    };
    out += std::to_string(t.id) + ',' + cell(t.type) + ',' + cell(t.state) + ',' + cell(t.phase) + ',' +
           cell(parcours_of(request)) + ',';
    if (request.is_object() && request.contains("seed")) out += number_cell(request["seed"]);
    out += ',' + cell(request.is_object() ? request.value("pace", std::string()) : "") + ',';
    if (t.experiment_id != 0) out += std::to_string(t.experiment_id);
    out += ',' + cell(t.created_at) + ',' + cell(t.started_at) + ',' + cell(t.finished_at) + ',';
    if (has_result && result.contains("success")) out += result["success"].get<bool>() ? "true" : "false";
    out += ',';
    if (has_result) out += cell(result.value("failure_cause", std::string()));
    for (const char* name : {"goal_time_s", "time_ratio", "peak_force_n", "mean_force_n", "collision_count",
                             "sim_time_s", "wall_time_s"})
      out += ',' + number_cell(field(name));
    out += ',' + cell(t.error) + '\n';
  }
  return out;
}

std::string experiment_csv(const ExperimentRecord& experiment, const std::vector<TaskRecord>& trials) {
  std::vector<sim::TrialResult> results;
  std::vector<std::vector<std::string>> ids;
  for (const TaskRecord& t : trials) {
    if (t.result_json.empty()) continue;
    const json stored = json::parse(t.result_json, nullptr, false);
    if (!stored.is_object()) continue;
    results.push_back(sim::trial_result_from_json(stored));
    ids.push_back({std::to_string(t.id), cell(t.state)});
  }
  const json request = json::parse(experiment.request_json, nullptr, false);
  const sim::ExperimentSummary summary = sim::summarize_experiment(parcours_of(request), results);
  return sim::table_one_csv(summary, results, {"task", "state"}, ids);
}

std::string trace_csv(const std::string& trace_json) {
  return sim::to_csv(sim::trial_trace_from_json(json::parse(trace_json)));
}

}  // namespace cocarry::server
