#pragma once
// The "telemetry" hub message and GET /api/telemetry body: one snapshot of the live
// robot (what it decided and saw) beside the simulator's ground truth (for display
// and scoring only; it never flows back to the robot). Angles in radians, lengths in
// metres, forces in newtons; poses as {"x","y","z","roll","pitch","yaw"} (ZYX Euler).

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string_view>

namespace cocarry::sim {
struct TrialTelemetry;
}

namespace cocarry::server {

// {"topic":"telemetry","t":sim_s,"task":task_id,"phase":...,"base":...,"wheels":...,
// "hands":...,"arms":...,"table":...,"lift":...,"tracker":...,"human":...,"people":...,
// "score":...}; see the .cpp for the full layout. "tracker.cycle_ms" is the wall time of
// the last cycle that processed a camera frame, "camera.stamp_s" the latest frame's time
// (null before the first), "score.collision_events" the latest 20 collisions with where.
nlohmann::json telemetry_json(const sim::TrialTelemetry& telemetry, std::int64_t task_id);

// What the dashboard gets while the live robot has no task: {"topic":"telemetry",
// "idle":true,"task":null,"phase":"idle","queued":n}.
nlohmann::json idle_telemetry_json(std::int64_t queued_realtime_tasks);

// {"topic":"task","id","state","phase"}: published on every task state change.
nlohmann::json task_event_json(std::int64_t id, std::string_view state, std::string_view phase);

}  // namespace cocarry::server
