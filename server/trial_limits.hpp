#pragma once
// The ranges a trial's numbers may take, the same on the command line (cocarry run,
// experiment, record, generate-parcours) and over the API (POST /api/tasks,
// POST /api/experiments), so that a script can move between the two.

#include <cstdint>

namespace cocarry::server {

// Seeds are 32-bit unsigned: 0..4294967295 (an experiment's last seed, seed + trials - 1, too).
inline constexpr std::int64_t kMaxSeed = 4294967295;
// Trials of one experiment: 1..1000.
inline constexpr int kMaxTrials = 1000;

}  // namespace cocarry::server
