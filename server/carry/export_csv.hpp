#pragma once
// What the API offers to take away as CSV: the task list, an experiment's trials with
// Table I, and a task's trace; and how a request asks for CSV (?format=csv, or an Accept
// header naming text/csv).

#include <string>
#include <vector>

#include "server/api.hpp"
#include "server/carry/store.hpp"

namespace cocarry::server {

enum class ResponseFormat { json, csv };

// ?format=json|csv wins; without it, CSV when the Accept header names text/csv. Throws
// FieldError("format", ...) for another format.
ResponseFormat response_format(const ApiRequest& request);

// 200 text/csv, with a Content-Disposition that names `filename` for a browser's download.
ApiResponse csv_response(std::string body, const std::string& filename);

// One line per task: id, type, state, phase, parcours, seed, pace, experiment, created_at,
// started_at, finished_at, success, failure_cause, goal_time_s, time_ratio, peak_force_n,
// mean_force_n, collisions, sim_time_s, wall_time_s, error. Result cells are empty while
// a task has no result.
std::string tasks_csv(const std::vector<TaskRecord>& tasks);

// Table I with every trial (sim::table_one_csv) from the trials' stored results, each
// line with its task's id; trials without a result yet are left out (Table I so far).
std::string experiment_csv(const ExperimentRecord& experiment, const std::vector<TaskRecord>& trials);

// The stored trace (JSON text of sim::TrialTrace) as CSV. Throws what the JSON parser
// throws for a stored text of another shape.
std::string trace_csv(const std::string& trace_json);

}  // namespace cocarry::server
