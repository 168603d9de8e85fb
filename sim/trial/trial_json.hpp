#pragma once
// JSON forms of trial results and experiment summaries: the `result` of a task over
// HTTP, `cocarry run --json` and `cocarry experiment --json`. Durations that were never
// reached are null.

#include <nlohmann/json_fwd.hpp>

#include "sim/trial/trial_result.hpp"

namespace cocarry::sim {

nlohmann::json to_json(const TrialResult& result);
nlohmann::json to_json(const ExperimentSummary& summary);

}  // namespace cocarry::sim
