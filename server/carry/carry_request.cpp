#include "server/carry/carry_request.hpp"

#include <cmath>
#include <initializer_list>
#include <string_view>
#include <utility>
#include <variant>

#include "sim/trial/experiment.hpp"
#include "sim/world/parcours.hpp"

namespace cocarry::server {
namespace {

using nlohmann::json;

// A value quoted in an error message, cut short: the client sent it and knows the rest.
std::string shown(const json& value) {
  constexpr std::size_t kShown = 60;
  std::string s = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > kShown) s = s.substr(0, kShown - 3) + "...";
  return s;
}

void refuse_unknown(const json& body, std::initializer_list<std::string_view> known,
                    const std::string& prefix) {
  for (const auto& [key, value] : body.items()) {
    bool ok = false;
    for (std::string_view k : known) ok = ok || key == k;
    if (!ok) throw FieldError(prefix + key, "unknown field");
  }
}

std::int64_t integer_field(const json& body, const std::string& name, std::int64_t fallback, std::int64_t min,
                           std::int64_t max) {
  if (!body.contains(name)) return fallback;
  const json& v = body.at(name);
  if (!v.is_number_integer()) throw FieldError(name, "must be an integer, got " + shown(v));
  // Unsigned values beyond int64 are out of range anyway.
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(max))
    throw FieldError(name, "must be at most " + std::to_string(max) + ", got " + shown(v));
  const std::int64_t value = v.get<std::int64_t>();
  if (value < min || value > max)
    throw FieldError(name,
                     "must be in " + std::to_string(min) + ".." + std::to_string(max) + ", got " + shown(v));
  return value;
}

double number_field(const json& body, const std::string& name, double fallback, double min, double max) {
  if (!body.contains(name)) return fallback;
  const json& v = body.at(name);
  if (!v.is_number()) throw FieldError(name, "must be a number, got " + shown(v));
  const double value = v.get<double>();
  if (!(value >= min && value <= max))
    throw FieldError(name,
                     "must be in " + std::to_string(min) + ".." + std::to_string(max) + ", got " + shown(v));
  return value;
}

// Names HumanParams fields for overrides over the API.
using HumanField = std::variant<double sim::HumanParams::*, bool sim::HumanParams::*>;
const std::vector<std::pair<std::string_view, HumanField>>& human_fields() {
  using H = sim::HumanParams;
  static const std::vector<std::pair<std::string_view, HumanField>> fields = {
      {"speed_scale", &H::speed_scale},
      {"ramp_s", &H::ramp_s},
      {"hand_stiffness_n_m", &H::hand_stiffness_n_m},
      {"hand_damping_n_s_m", &H::hand_damping_n_s_m},
      {"vertical_stiffness_n_m", &H::vertical_stiffness_n_m},
      {"vertical_damping_n_s_m", &H::vertical_damping_n_s_m},
      {"max_hand_force_n", &H::max_hand_force_n},
      {"lift_height_m", &H::lift_height_m},
      {"lift_delay_s", &H::lift_delay_s},
      {"lift_duration_s", &H::lift_duration_s},
      {"level_tolerance_rad", &H::level_tolerance_rad},
      {"partner_timeout_s", &H::partner_timeout_s},
      {"comfort_force_n", &H::comfort_force_n},
      {"stop_force_n", &H::stop_force_n},
      {"max_lag_m", &H::max_lag_m},
      {"max_yaw_lag_rad", &H::max_yaw_lag_rad},
      {"goal_wait_s", &H::goal_wait_s},
      {"lower_duration_s", &H::lower_duration_s},
      {"release_delay_s", &H::release_delay_s},
      {"hold_too_low_drop_m", &H::hold_too_low_drop_m},
      {"hold_too_low_at_s", &H::hold_too_low_at_s},
      {"hold_too_low_duration_s", &H::hold_too_low_duration_s},
      {"drag_too_hard", &H::drag_too_hard},
      {"drag_speed_factor", &H::drag_speed_factor},
      {"wait_for_regrasp", &H::wait_for_regrasp},
      {"walk_away_at_s", &H::walk_away_at_s},
      {"walk_away_speed_m_s", &H::walk_away_speed_m_s},
      {"walk_speed_m_s", &H::walk_speed_m_s},
      {"turn_rate_rad_s", &H::turn_rate_rad_s},
      {"hand_height_m", &H::hand_height_m},
      {"body_height_m", &H::body_height_m},
      {"sway_amplitude_m", &H::sway_amplitude_m},
      {"heading_noise_rad", &H::heading_noise_rad},
      {"heading_noise_time_s", &H::heading_noise_time_s},
      {"hesitation_stops", &H::hesitation_stops},
      {"hesitation_min_s", &H::hesitation_min_s},
      {"hesitation_max_s", &H::hesitation_max_s},
      {"stuck_s", &H::stuck_s},
      {"reanchor_blend_m", &H::reanchor_blend_m},
      {"give_up_reanchors", &H::give_up_reanchors},
  };
  return fields;
}

// Applies {"field": value} overrides; throws FieldError("human.<field>", ...).
void apply_human(const json& overrides, sim::HumanParams& human) {
  if (!overrides.is_object()) throw FieldError("human", "must be an object, got " + shown(overrides));
  for (const auto& [key, value] : overrides.items()) {
    const std::string field = "human." + key;
    const HumanField* target = nullptr;
    for (const auto& [name, member] : human_fields())
      if (name == key) target = &member;
    if (target == nullptr) throw FieldError(field, "unknown field");
    if (const auto* d = std::get_if<double sim::HumanParams::*>(target)) {
      if (!value.is_number()) throw FieldError(field, "must be a number, got " + shown(value));
      const double x = value.get<double>();
      if (!std::isfinite(x) || x < 0 || x > 1e6)
        throw FieldError(field, "must be in 0..1e6, got " + shown(value));
      human.*(*d) = x;
    } else {
      if (!value.is_boolean()) throw FieldError(field, "must be true or false, got " + shown(value));
      human.*std::get<bool sim::HumanParams::*>(*target) = value.get<bool>();
    }
  }
}

// "generated" or "generated:<difficulty>": a parcours drawn per trial from its seed.
std::optional<sim::Difficulty> generated_difficulty(const json& value) {
  if (!value.is_string()) return std::nullopt;
  const std::string& name = value.get_ref<const std::string&>();
  if (name == "generated") return sim::Difficulty::paper;
  if (!name.starts_with("generated:")) return std::nullopt;
  const std::optional<sim::Difficulty> d = sim::difficulty_from_string(std::string_view(name).substr(10));
  if (!d)
    throw FieldError("parcours",
                     "expected generated:easy, generated:paper or generated:hard, got " + shown(value));
  return d;
}

// A parcours error as a FieldError under `root` (the JSON path of the parcours in the
// request): the parser names fields from "parcours".
FieldError parcours_field_error(const sim::ParcoursError& e, const std::string& root,
                                const std::string& prefix = "") {
  std::string field = e.field();
  if (field.empty()) return FieldError(root, prefix + e.what());
  if (field == "parcours")
    field = root;
  else if (field.starts_with("parcours."))
    field = root.empty() ? field.substr(9) : root + field.substr(8);
  return FieldError(field.empty() ? "body" : field, prefix + e.reason());
}

sim::Parcours resolve_parcours(const json& value, const ParcoursSource& source, const ParcoursNames& names) {
  if (value.is_string()) {
    const std::string name = value.get<std::string>();
    const std::optional<std::string> text = source ? source(name) : std::nullopt;
    if (!text)
      throw FieldError("parcours",
                       unknown_parcours_message(name, names ? names() : std::vector<std::string>{}));
    try {
      return sim::parse_parcours(*text, name);
    } catch (const sim::ParcoursError& e) {
      throw FieldError("parcours", "stored parcours '" + name + "' is invalid: " + e.what());
    }
  }
  if (value.is_object()) {
    try {
      return sim::parse_parcours(value.dump(), "parcours");
    } catch (const sim::ParcoursError& e) {
      throw parcours_field_error(e, "parcours");
    }
  }
  throw FieldError("parcours", "must be a parcours name or a parcours object, got " + shown(value));
}

// Fields shared by tasks and experiments: parcours, seed, human, max_sim_time_s.
void validate_common(const json& body, const ParcoursSource& source, const ParcoursNames& names,
                     bool reference_default, json& out) {
  if (!body.contains("parcours")) throw FieldError("parcours", "required");
  const bool generated = generated_difficulty(body.at("parcours")).has_value();
  if (!generated) resolve_parcours(body.at("parcours"), source, names);
  out["parcours"] = body.at("parcours");
  out["seed"] = integer_field(body, "seed", 1, 0, kMaxSeed);
  const json population = body.contains("population") ? body.at("population") : json("paper");
  if (!population.is_string() || !sim::population_from_string(population.get<std::string>()))
    throw FieldError("population", "must be \"paper\" or \"varied\", got " + shown(population));
  out["population"] = population;
  const json table = body.contains("table") ? body.at("table") : json("paper");
  if (table != "paper" && table != "random")
    throw FieldError("table", "must be \"paper\" or \"random\", got " + shown(table));
  if (table == "random" && !generated)
    throw FieldError("table", "\"random\" needs a generated parcours (\"generated:<difficulty>\")");
  out["table"] = table;
  const json reference = body.contains("reference") ? body.at("reference") : json(reference_default);
  if (!reference.is_boolean())
    throw FieldError("reference", "must be true or false, got " + shown(reference));
  out["reference"] = reference;
  const json human = body.contains("human") ? body.at("human") : json::object();
  if (population == "varied" && !human.empty())
    throw FieldError("human", "the varied population draws each trial's human: give no human fields with it");
  sim::WorldParams world;
  apply_human(human, world.human);
  try {
    world.validate();
  } catch (const std::invalid_argument& e) {
    throw FieldError("human", e.what());
  }
  out["human"] = human;
  out["max_sim_time_s"] = number_field(body, "max_sim_time_s", kDefaultSimTimeS, kMinSimTimeS, kMaxSimTimeS);
}

}  // namespace

std::string unknown_parcours_message(const std::string& name, const std::vector<std::string>& known,
                                     bool generated_too) {
  std::string message = "unknown parcours '" + name + "'";
  if (known.empty()) return message;
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  if (generated_too) list += ", generated[:easy|paper|hard]";
  return message + "; available: " + list;
}

json validate_carry_request(const json& body, const ParcoursSource& parcours, const ParcoursNames& names) {
  if (!body.is_object()) throw FieldError("body", "must be a JSON object");
  refuse_unknown(
      body,
      {"type", "parcours", "seed", "pace", "human", "max_sim_time_s", "population", "table", "reference"},
      "");
  json out = json::object();
  if (body.contains("type") && body.at("type") != "carry")
    throw FieldError("type", "must be \"carry\", got " + shown(body.at("type")));
  out["type"] = "carry";
  validate_common(body, parcours, names, false, out);
  const json pace = body.contains("pace") ? body.at("pace") : json("fast");
  if (pace != "fast" && pace != "realtime")
    throw FieldError("pace", "must be \"realtime\" or \"fast\", got " + shown(pace));
  out["pace"] = pace;
  return out;
}

json validate_experiment_request(const json& body, const ParcoursSource& parcours,
                                 const ParcoursNames& names) {
  if (!body.is_object()) throw FieldError("body", "must be a JSON object");
  refuse_unknown(
      body, {"parcours", "trials", "seed", "human", "max_sim_time_s", "population", "table", "reference"},
      "");
  json out = json::object();
  validate_common(body, parcours, names, true, out);
  out["trials"] = integer_field(body, "trials", 10, 1, kMaxTrials);
  if (out["seed"].get<std::int64_t>() + out["trials"].get<std::int64_t>() - 1 > kMaxSeed)
    throw FieldError("seed", "seed + trials - 1 must be at most " + std::to_string(kMaxSeed));
  return out;
}

namespace {

// Properties shared by tasks and experiments (validate_common).
json common_request_properties() {
  json human = json::object();
  for (const auto& [name, member] : human_fields()) {
    human[std::string(name)] = std::holds_alternative<double sim::HumanParams::*>(member)
                                   ? json{{"type", "number"}, {"minimum", 0}, {"maximum", 1e6}}
                                   : json{{"type", "boolean"}};
  }
  return {
      {"parcours",
       {{"description",
         "a parcours name (built in or uploaded), generated[:easy|paper|hard], or a parcours object "
         "(sim/parcours/README.md)"},
        {"oneOf", json::array({{{"type", "string"}}, {{"type", "object"}}})}}},
      {"seed", {{"type", "integer"}, {"minimum", 0}, {"maximum", kMaxSeed}, {"default", 1}}},
      {"population", {{"type", "string"}, {"enum", {"paper", "varied"}}, {"default", "paper"}}},
      {"table", {{"type", "string"}, {"enum", {"paper", "random"}}, {"default", "paper"}}},
      {"reference", {{"type", "boolean"}}},
      {"human",
       {{"type", "object"},
        {"description", "HumanParams overrides (population paper only)"},
        {"properties", human},
        {"additionalProperties", false}}},
      {"max_sim_time_s",
       {{"type", "number"},
        {"minimum", kMinSimTimeS},
        {"maximum", kMaxSimTimeS},
        {"default", kDefaultSimTimeS}}},
  };
}

}  // namespace

json carry_request_schema() {
  json properties = common_request_properties();
  properties["type"] = {{"type", "string"}, {"enum", {"carry"}}, {"default", "carry"}};
  properties["pace"] = {{"type", "string"}, {"enum", {"fast", "realtime"}}, {"default", "fast"}};
  properties["reference"]["default"] = false;
  return {{"type", "object"},
          {"required", {"parcours"}},
          {"properties", properties},
          {"additionalProperties", false}};
}

json experiment_request_schema() {
  json properties = common_request_properties();
  properties["trials"] = {{"type", "integer"}, {"minimum", 1}, {"maximum", kMaxTrials}, {"default", 10}};
  properties["reference"]["default"] = true;
  return {{"type", "object"},
          {"required", {"parcours"}},
          {"properties", properties},
          {"additionalProperties", false}};
}

json experiment_trial_request(const json& experiment, int index) {
  json out = json::object();
  out["type"] = "carry";
  out["parcours"] = experiment.at("parcours");
  out["seed"] = experiment.at("seed").get<std::int64_t>() + index;
  out["pace"] = "fast";
  out["human"] = experiment.at("human");
  out["max_sim_time_s"] = experiment.at("max_sim_time_s");
  for (const char* key : {"population", "table", "reference"})
    if (experiment.contains(key)) out[key] = experiment.at(key);
  return out;
}

std::string validate_parcours_upload(const std::string& name, const json& body) {
  if (name.empty() || name.size() > 64) throw FieldError("name", "must be 1..64 characters");
  for (char c : name) {
    const bool ok =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) throw FieldError("name", "may contain only letters, digits, '_' and '-', got '" + name + "'");
  }
  if (!body.is_object()) throw FieldError("body", "must be a JSON object (a parcours)");
  json named = body;
  if (named.contains("name") && named.at("name") != name)
    throw FieldError("name", "must match the URL's name '" + name + "', got " + shown(named.at("name")));
  named["name"] = name;
  const std::string text = named.dump();
  try {
    sim::parse_parcours(text, "parcours");
  } catch (const sim::ParcoursError& e) {
    throw parcours_field_error(e, "");
  }
  return text;
}

sim::ExperimentSpec trial_spec(const json& request, const ParcoursSource& parcours) {
  sim::ExperimentSpec spec;
  spec.trials = 1;
  sim::TrialConfig& config = spec.trial;
  if (const std::optional<sim::Difficulty> d = generated_difficulty(request.at("parcours")))
    spec.generated = sim::GeneratedParcoursSpec{*d, request.value("table", "paper") == "random"};
  else
    config.parcours = resolve_parcours(request.at("parcours"), parcours, {});
  config.seed = request.at("seed").get<std::uint64_t>();
  apply_human(request.at("human"), config.world.human);
  config.max_sim_time_s = request.at("max_sim_time_s").get<double>();
  config.pace = request.at("pace") == "realtime" ? 1.0 : 0.0;
  // Requests stored before populations and reference runs existed lack these.
  spec.population = *sim::population_from_string(request.value("population", "paper"));
  spec.reference = request.value("reference", false);
  return spec;
}

}  // namespace cocarry::server
