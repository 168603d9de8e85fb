#pragma once
// CSV (RFC 4180) forms of trial results: the cells, and Table I with every trial's figures
// (`cocarry experiment --csv FILE`, GET /api/experiments/{id}?format=csv). Numbers in their
// shortest exact form, NaN (never reached) as an empty cell, lines ending in "\n".

#include <string>
#include <string_view>
#include <vector>

#include "sim/trial/trial_result.hpp"

namespace cocarry::sim {

// Appends `value` as a cell: the shortest text that reads back to the same double; NaN
// and infinities as an empty cell.
void append_csv_number(std::string& out, double value);
// Appends `text` as a cell, quoted (with doubled quotes) when it holds a comma, a quote or
// a line break.
void append_csv_text(std::string& out, std::string_view text);

// Table I as CSV. Header: row, seed, success, failure_cause, one "<column>_s" per duration
// column (waypoints, then goal; spaces as underscores), time_ratio, peak_force_n,
// mean_force_n, collisions, sim_time_s, then `extra_names`. One line per trial (row = its
// 1-based number, in the summary's order, which is `results`' order), then the lines
// "mean" and "std" and, for the paper's parcours, "paper_mean" and "paper_std", with only
// the duration cells filled. `extra` (if not empty) has one vector of ready-made cells
// per trial, appended after the fixed ones (e.g. a task id).
std::string table_one_csv(const ExperimentSummary& summary, const std::vector<TrialResult>& results,
                          const std::vector<std::string>& extra_names = {},
                          const std::vector<std::vector<std::string>>& extra = {});

}  // namespace cocarry::sim
