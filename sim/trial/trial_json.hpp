#pragma once
// JSON forms of trial results and experiment summaries: the `result` of a task over
// HTTP, `cocarry run --json` and `cocarry experiment --json`. Durations that were never
// reached are null.

#include <nlohmann/json_fwd.hpp>

#include "sim/trial/trial_result.hpp"

namespace cocarry::sim {

nlohmann::json to_json(const TrialResult& result);
nlohmann::json to_json(const ExperimentSummary& summary);

// The fields of a to_json(TrialResult) document that summarize_experiment reads (parcours,
// seed, success, failure and its cause, population, waypoints, goal and reference times,
// collisions, forces, sim and wall time), so that a
// stored result counts in Table I after a restart. Throws nlohmann::json::exception for a
// document of another shape.
TrialResult trial_result_from_json(const nlohmann::json& json);

// Table I of an experiment with `finished` of its `total` trials done: to_json(summary)
// with finished, total and complete; while incomplete, success_rate is null and the rate
// over the finished trials is success_rate_of_finished. The `table` of an experiment on
// the CLI and over REST.
nlohmann::json table_one_json(const ExperimentSummary& summary, int finished, int total);

// An experiment as `cocarry experiment --json` writes it: the shape of
// GET /api/experiments/{id} without what only the server has (id, times, request, the
// trials' task ids and phases):
//   {state, finished, interrupted, total, complete,
//    trials: [{seed, state, error, result}], table: table_one_json(...)}
// `results` are the finished trials (in seed order), `total` how many were asked for; the
// state is "succeeded" when all ran, else "canceled".
nlohmann::json experiment_json(const ExperimentSummary& summary, const std::vector<TrialResult>& results,
                               int total);

}  // namespace cocarry::sim
