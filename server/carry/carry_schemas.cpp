#include "server/carry/carry_schemas.hpp"

#include <nlohmann/json.hpp>

#include "server/carry/carry_request.hpp"
#include "server/carry/store.hpp"
#include "server/router.hpp"

namespace cocarry::server {
namespace {

using nlohmann::json;

json nullable(json schema) {
  schema["nullable"] = true;
  return schema;
}

json object(json properties, json required) {
  return {{"type", "object"}, {"required", std::move(required)}, {"properties", std::move(properties)}};
}

template <std::size_t N>
json names(const char* const (&values)[N]) {
  json out = json::array();
  for (const char* v : values) out.push_back(v);
  return out;
}

const json kString = {{"type", "string"}};
const json kInteger = {{"type", "integer"}};
const json kNumber = {{"type", "number"}};
const json kBoolean = {{"type", "boolean"}};
const json kObject = {{"type", "object"}};

json page_of(const std::string& member, const std::string& item) {
  return object({{member, {{"type", "array"}, {"items", schema_ref(item)}}},
                 {"total", {{"type", "integer"}, {"minimum", 0}}},
                 {"limit", {{"type", "integer"}, {"minimum", 1}}},
                 {"offset", {{"type", "integer"}, {"minimum", 0}}}},
                {member, "total", "limit", "offset"});
}

}  // namespace

void add_carry_schemas(Router& router) {
  const json task_state = {{"type", "string"}, {"enum", names(kTaskStates)}};
  const json trial_result = nullable(object(
      {{"seed", kInteger}, {"success", kBoolean}, {"goal_time_s", nullable(kNumber)}}, {"seed", "success"}));
  router.add_schema("Task", object({{"id", kInteger},
                                    {"type", kString},
                                    {"state", task_state},
                                    {"phase", kString},
                                    {"created_at", kString},
                                    {"started_at", nullable(kString)},
                                    {"finished_at", nullable(kString)},
                                    {"progress", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
                                    {"request", nullable(kObject)},
                                    {"result", trial_result},
                                    {"error", nullable(kString)},
                                    {"experiment", nullable(kInteger)},
                                    {"cancel_requested", kBoolean}},
                                   {"id", "type", "state", "phase", "created_at", "started_at", "finished_at",
                                    "progress", "request", "result", "error", "experiment"}));
  router.add_schema("TaskList", page_of("tasks", "Task"));
  // sim/trial/trial_trace.hpp: column-oriented; numbers, the phase's strings, null where a
  // column has no value.
  router.add_schema(
      "Trace",
      object(
          {{"rate_hz", {{"type", "number"}, {"exclusiveMinimum", 0}}},
           {"rows", {{"type", "integer"}, {"minimum", 0}}},
           {"names", {{"type", "array"}, {"items", kString}, {"minItems", 1}}},
           {"columns",
            {{"type", "object"}, {"additionalProperties", {{"type", "array"}, {"items", json::object()}}}}}},
          {"rate_hz", "rows", "names", "columns"}));

  const json trial = object({{"id", kInteger},
                             {"state", task_state},
                             {"phase", kString},
                             {"seed", nullable(kInteger)},
                             {"error", nullable(kString)}},
                            {"id", "state", "phase", "seed", "error"});
  const json table = nullable(object({{"trials", kInteger},
                                      {"successes", kInteger},
                                      {"success_rate", nullable(kNumber)},
                                      {"columns", {{"type", "array"}, {"items", kObject}}},
                                      {"complete", kBoolean}},
                                     {"trials", "successes", "columns"}));
  router.add_schema(
      "Experiment",
      object({{"id", kInteger},
              {"state", {{"type", "string"}, {"enum", names(kExperimentStates)}}},
              {"created_at", kString},
              {"finished_at", nullable(kString)},
              {"request", nullable(kObject)},
              {"finished", {{"type", "integer"}, {"minimum", 0}}},
              {"interrupted", {{"type", "integer"}, {"minimum", 0}}},
              {"total", {{"type", "integer"}, {"minimum", 0}}},
              {"complete", kBoolean},
              {"trials",
               nullable({{"type", "array"}, {"items", trial}, {"description", "null in a list's summary"}})},
              {"table", table},
              {"cancel_requested", kBoolean},
              {"requeued", kInteger}},
             {"id", "state", "created_at", "finished_at", "request", "finished", "interrupted", "total",
              "complete", "trials", "table"}));
  router.add_schema("ExperimentList", page_of("experiments", "Experiment"));

  router.add_schema("CarryRequest", carry_request_schema());
  router.add_schema("ExperimentRequest", experiment_request_schema());
  router.add_schema("Parcours", object({{"name", kString}, {"description", kString}}, {"name"}));
  // An upload's name comes from the URL (a name in the body must match it).
  router.add_schema(
      "ParcoursUpload",
      {{"type", "object"},
       {"description", "a parcours (sim/parcours/README.md); its name, if given, must match the URL's"},
       {"properties", {{"name", kString}, {"description", kString}}}});
  router.add_schema(
      "ParcoursList",
      object({{"parcours",
               {{"type", "array"},
                {"items", object({{"name", kString}, {"builtin", kBoolean}, {"description", kString}},
                                 {"name", "builtin", "description"})}}}},
             {"parcours"}));
  router.add_schema("ParcoursStored",
                    object({{"name", kString}, {"builtin", kBoolean}}, {"name", "builtin"}));
  router.add_schema("Telemetry", object({{"topic", {{"type", "string"}, {"enum", {"telemetry"}}}},
                                         {"phase", kString},
                                         {"idle", kBoolean},
                                         {"task", nullable(kInteger)}},
                                        {"topic", "phase"}));
  const json level = object({{"resolution_m", kNumber}}, {"resolution_m"});
  router.add_schema("Surfels", object({{"levels", {{"type", "array"}, {"items", level}}}}, {"levels"}));
  router.add_schema("SurfelAssociations",
                    object({{"tracked", kBoolean}, {"levels", {{"type", "array"}, {"items", level}}}},
                           {"tracked", "levels"}));
  const json name_list = {{"type", "array"}, {"items", kString}};
  router.add_schema(
      "ApiSchema",
      object(
          {{"carry_phases",
            {{"type", "array"},
             {"items", object({{"name", kString},
                               {"kind", {{"type", "string"}, {"enum", {"nominal", "recovery", "stop"}}}},
                               {"holds_table", kBoolean},
                               {"terminal", kBoolean}},
                              {"name", "kind", "holds_table", "terminal"})}}},
           {"grasp_stages", name_list},
           {"lift_levels", name_list},
           {"lift_events", name_list},
           {"control_statuses", name_list},
           {"task_states", name_list}},
          {"carry_phases", "grasp_stages", "lift_levels", "lift_events", "control_statuses", "task_states"}));
  router.add_schema("RobotDescription", object({{"base", kObject},
                                                {"arms", kObject},
                                                {"table", kObject},
                                                {"human", kObject},
                                                {"follower", kObject},
                                                {"lift", kObject}},
                                               {"base", "arms", "table", "human", "follower", "lift"}));
  router.add_schema("Png", {{"type", "string"}, {"format", "binary"}});
}

}  // namespace cocarry::server
