// Validation of the carry API's bodies (server/carry/carry_request.cpp): a JSON document
// as POST /api/tasks, POST /api/experiments and PUT /api/parcours/{name} would pass it on
// gives a valid request or a FieldError, and a valid one becomes a trial configuration.
#include <cstdint>
#include <optional>
#include <string>

#include "server/carry/carry_request.hpp"
#include "server/client_json.hpp"
#include "sim/trial/experiment.hpp"
#include "sim/world/parcours.hpp"
#include "tests/fuzz/fuzz_util.hpp"

namespace {

using namespace cocarry;

std::optional<std::string> source(const std::string& name) {
  for (const std::string& b : sim::builtin_parcours_names())
    if (b == name) return std::string(sim::builtin_parcours_json(name));
  if (name == "stored") return std::string(sim::builtin_parcours_json("parcours1"));
  if (name == "broken") return std::string("{\"name\":\"broken\"}");  // a stored parcours gone bad
  return std::nullopt;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const server::ClientJson body = server::parse_client_json(fuzz::as_text(data, size));
  if (!body.ok()) return 0;
  try {
    const nlohmann::json valid = server::validate_carry_request(body.value, source);
    [[maybe_unused]] const sim::ExperimentSpec spec = server::trial_spec(valid, source);
  } catch (const server::FieldError&) {
  }
  try {
    const nlohmann::json valid = server::validate_experiment_request(body.value, source);
    const nlohmann::json last = server::experiment_trial_request(valid, valid.at("trials").get<int>() - 1);
    [[maybe_unused]] const sim::ExperimentSpec spec = server::trial_spec(last, source);
  } catch (const server::FieldError&) {
  }
  try {
    [[maybe_unused]] const std::string text = server::validate_parcours_upload("fuzzed", body.value);
  } catch (const server::FieldError&) {
  }
  return 0;
}
