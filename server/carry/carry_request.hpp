#pragma once
// Validation of the carry API's request bodies (POST /api/tasks, POST /api/experiments,
// PUT /api/parcours/{name}) and their translation into a trial configuration. Every
// rejection names the offending field, so the API can answer 400 with it.

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/trial_limits.hpp"

namespace cocarry::sim {
struct ExperimentSpec;
}

namespace cocarry::server {

// A request field that is missing, of the wrong type or out of range. field is the full
// JSON path of the offending value ("parcours.obstacles[2].radius_m", "human.speed_scale")
// or a query parameter's name; what() is "field: message", for logs and task errors.
class FieldError : public std::runtime_error {
 public:
  FieldError(std::string field, std::string message)
      : std::runtime_error(field + ": " + message), field_(std::move(field)), message_(std::move(message)) {}
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }  // without the field

 private:
  std::string field_;
  std::string message_;
};

inline constexpr double kMinSimTimeS = 1.0, kMaxSimTimeS = 1000.0;
inline constexpr double kDefaultSimTimeS = 400.0;  // TrialConfig's default

// The JSON text of a parcours by name (built-in or stored by the user), or nullopt.
using ParcoursSource = std::function<std::optional<std::string>(const std::string& name)>;
// The names a ParcoursSource knows (built-in first), for an unknown name's error.
using ParcoursNames = std::function<std::vector<std::string>()>;

// "unknown parcours 'x'; available: parcours1, parcours2, generated[:easy|paper|hard]"
// (without the list when `known` is empty; generated only with generated_too): the same
// words on the command line and over HTTP.
std::string unknown_parcours_message(const std::string& name, const std::vector<std::string>& known,
                                     bool generated_too = true);

// POST /api/tasks: {"type":"carry","parcours":name|{object}|"generated:<difficulty>","seed":1,
// "pace":"realtime"|"fast","population":"paper"|"varied","table":"paper"|"random",
// "reference":false,"human":{HumanParams field: value},"max_sim_time_s":400}. A generated
// parcours (difficulty easy, paper or hard; "generated" alone is paper) and, with
// population varied, the human are drawn from the seed; table random (generated parcours
// only) draws the room's table too; reference also runs the ideal passive partner for the
// time ratio. Human fields only with population paper. Returns the request with defaults
// filled in (type carry, seed 1, pace fast, population paper, table paper, reference
// false, human {}, max_sim_time_s 400). Unknown fields are refused. Throws FieldError.
// `names`, when given, lists the known parcours in an unknown name's error.
nlohmann::json validate_carry_request(const nlohmann::json& body, const ParcoursSource& parcours,
                                      const ParcoursNames& names = {});

// POST /api/experiments: {"parcours":...,"trials":1..1000,"seed":S,"population":...,
// "table":...,"reference":true,"human":{},"max_sim_time_s":400}, the fields as for a task;
// defaults seed 1, trials 10, reference true. Throws FieldError.
nlohmann::json validate_experiment_request(const nlohmann::json& body, const ParcoursSource& parcours,
                                           const ParcoursNames& names = {});

// JSON Schemas (OpenAPI 3.0 dialect) of the bodies the two functions above accept, made
// from the same tables and limits (HumanParams fields, seed and trial ranges).
nlohmann::json carry_request_schema();
nlohmann::json experiment_request_schema();

// The carry request of trial `index` (seed + index, pace fast) of a validated experiment.
nlohmann::json experiment_trial_request(const nlohmann::json& experiment, int index);

// PUT /api/parcours/{name}: the name must be 1..64 of [A-Za-z0-9_-]; the body must parse
// as a parcours. Returns the JSON text to store (its "name" set to `name`). Throws FieldError
// whose field is the path in the body ("obstacles[2].radius_m"; "name" for the URL's name).
std::string validate_parcours_upload(const std::string& name, const nlohmann::json& body);

// The one-trial experiment of a validated carry request (its trial's configuration, its
// population, generated parcours and reference run); the caller adds the robot, the table
// models and the pace's details. Throws FieldError (e.g. when a stored parcours it names
// has become invalid).
sim::ExperimentSpec trial_spec(const nlohmann::json& request, const ParcoursSource& parcours);

}  // namespace cocarry::server
