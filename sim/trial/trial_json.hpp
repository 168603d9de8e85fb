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

}  // namespace cocarry::sim
