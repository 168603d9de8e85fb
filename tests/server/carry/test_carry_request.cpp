#include <gtest/gtest.h>

#include <string>

#include "server/carry/carry_request.hpp"
#include "sim/trial/experiment.hpp"
#include "sim/world/parcours.hpp"

namespace cocarry::server {
namespace {

using nlohmann::json;

std::optional<std::string> builtins(const std::string& name) {
  for (const std::string& b : sim::builtin_parcours_names())
    if (b == name) return std::string(sim::builtin_parcours_json(name));
  return std::nullopt;
}

// The field a bad body is refused for ("" when accepted).
std::string refused_field(const json& body) {
  try {
    validate_carry_request(body, builtins);
    return "";
  } catch (const FieldError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(e.field() + ": ", 0), 0u) << e.what();
    return e.field();
  }
}

TEST(CarryRequest, DefaultsAreFilledIn) {
  const json v = validate_carry_request({{"parcours", "parcours1"}}, builtins);
  EXPECT_EQ(v.at("type"), "carry");
  EXPECT_EQ(v.at("seed"), 1);
  EXPECT_EQ(v.at("pace"), "fast");
  EXPECT_EQ(v.at("human"), json::object());
  EXPECT_DOUBLE_EQ(v.at("max_sim_time_s").get<double>(), kDefaultSimTimeS);
}

TEST(CarryRequest, BadBodiesNameTheField) {
  const json good = {{"type", "carry"}, {"parcours", "parcours2"}, {"seed", 7}, {"pace", "realtime"}};
  EXPECT_EQ(refused_field(good), "");
  struct Case {
    const char* field;
    json patch;
  };
  const Case cases[] = {
      {"type", {{"type", "dance"}}},
      {"parcours", {{"parcours", "nowhere"}}},
      {"parcours", {{"parcours", 3}}},
      {"seed", {{"seed", -1}}},
      {"seed", {{"seed", 1.5}}},
      {"seed", {{"seed", "1"}}},
      {"seed", {{"seed", 4294967296ll}}},
      {"seed", {{"seed", 18446744073709551615ull}}},
      {"pace", {{"pace", "slow"}}},
      {"pace", {{"pace", 1}}},
      {"human", {{"human", 5}}},
      {"human.speed_scale", {{"human", {{"speed_scale", "fast"}}}}},
      {"human.speed_scale", {{"human", {{"speed_scale", -1}}}}},
      {"human.wings", {{"human", {{"wings", 2}}}}},
      {"human.drag_too_hard", {{"human", {{"drag_too_hard", 1}}}}},
      {"human", {{"human", {{"stop_force_n", 10}, {"comfort_force_n", 20}}}}},
      {"max_sim_time_s", {{"max_sim_time_s", 0.5}}},
      {"max_sim_time_s", {{"max_sim_time_s", 1001}}},
      {"colour", {{"colour", "red"}}},
  };
  for (const Case& c : cases) {
    json body = good;
    body.merge_patch(c.patch);
    EXPECT_EQ(refused_field(body), c.field) << body.dump();
  }
  json missing = good;
  missing.erase("parcours");
  EXPECT_EQ(refused_field(missing), "parcours");
  EXPECT_EQ(refused_field(json::array()), "body");
}

TEST(CarryRequest, InlineParcoursErrorsNameTheInnerField) {
  json parcours = json::parse(sim::builtin_parcours_json("parcours1"));
  parcours["obstacles"][0]["radius"] = -1;
  try {
    validate_carry_request({{"parcours", parcours}}, builtins);
    FAIL() << "accepted a negative obstacle radius";
  } catch (const FieldError& e) {
    // The full JSON path, and a message that does not repeat it.
    EXPECT_EQ(e.field(), "parcours.obstacles[0].radius");
    EXPECT_EQ(e.message().find("parcours"), std::string::npos) << e.message();
    EXPECT_NE(e.message().find("-1"), std::string::npos) << e.message();
  }
}

TEST(CarryRequest, UnknownParcoursListsTheKnownOnes) {
  const ParcoursNames names = [] { return std::vector<std::string>{"parcours1", "parcours2", "mine"}; };
  try {
    validate_experiment_request({{"parcours", "parcours3"}}, builtins, names);
    FAIL() << "accepted an unknown parcours";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "parcours");
    EXPECT_EQ(
        e.message(),
        "unknown parcours 'parcours3'; available: parcours1, parcours2, mine, generated[:easy|paper|hard]");
  }
  EXPECT_EQ(unknown_parcours_message("x", {"a"}, false), "unknown parcours 'x'; available: a");
  EXPECT_EQ(unknown_parcours_message("x", {}), "unknown parcours 'x'");
}

TEST(CarryRequest, TrialConfigCarriesTheRequest) {
  const json v = validate_carry_request({{"parcours", "parcours2"},
                                         {"seed", 42},
                                         {"pace", "realtime"},
                                         {"human", {{"speed_scale", 0.8}, {"drag_too_hard", true}}},
                                         {"max_sim_time_s", 12.5}},
                                        builtins);
  const sim::ExperimentSpec spec = trial_spec(v, builtins);
  const sim::TrialConfig& c = spec.trial;
  EXPECT_EQ(spec.population, sim::Population::paper);
  EXPECT_FALSE(spec.generated);
  EXPECT_FALSE(spec.reference);
  EXPECT_EQ(c.parcours.name, "parcours2");
  EXPECT_EQ(c.seed, 42u);
  EXPECT_DOUBLE_EQ(c.pace, 1.0);
  EXPECT_DOUBLE_EQ(c.world.human.speed_scale, 0.8);
  EXPECT_TRUE(c.world.human.drag_too_hard);
  EXPECT_DOUBLE_EQ(c.max_sim_time_s, 12.5);
}

TEST(CarryRequest, PopulationsGeneratedParcoursAndTables) {
  auto field = [](const json& body) -> std::string {
    try {
      validate_carry_request(body, builtins);
    } catch (const FieldError& e) {
      return e.field();
    }
    return "";
  };
  EXPECT_EQ(field({{"parcours", "generated:medium"}}), "parcours");
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"population", "tall"}}), "population");
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"table", "random"}}), "table")
      << "random tables need a generated room";
  EXPECT_EQ(field({{"parcours", "generated"}, {"table", "round"}}), "table");
  EXPECT_EQ(field({{"parcours", "generated"}, {"reference", 1}}), "reference");
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"population", "varied"}, {"human", {{"speed_scale", 0.8}}}}),
            "human");
  const json v = validate_carry_request(
      {{"parcours", "generated:hard"}, {"seed", 9}, {"population", "varied"}, {"table", "random"}}, builtins);
  EXPECT_EQ(v.at("reference"), false);
  const sim::ExperimentSpec spec = trial_spec(v, builtins);
  ASSERT_TRUE(spec.generated);
  EXPECT_EQ(spec.generated->difficulty, sim::Difficulty::hard);
  EXPECT_TRUE(spec.generated->random_table);
  EXPECT_EQ(spec.population, sim::Population::varied);
  EXPECT_EQ(spec.trial.seed, 9u);
  // An experiment passes them on to every trial, and runs the reference by default.
  const json e = validate_experiment_request(
      {{"parcours", "generated"}, {"population", "varied"}, {"trials", 3}}, builtins);
  EXPECT_EQ(e.at("reference"), true);
  const json trial = experiment_trial_request(e, 2);
  EXPECT_EQ(trial.at("population"), "varied");
  EXPECT_EQ(trial.at("parcours"), "generated");
  EXPECT_EQ(trial.at("seed"), 3);
  EXPECT_TRUE(trial_spec(validate_carry_request(trial, builtins), builtins).reference);
}

TEST(ExperimentRequest, RangesAndTrialSeeds) {
  auto field = [](const json& body) -> std::string {
    try {
      validate_experiment_request(body, builtins);
      return "";
    } catch (const FieldError& e) {
      return e.field();
    }
  };
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"trials", 0}}), "trials");
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"trials", 1001}}), "trials");  // kMaxTrials, as the CLI
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"trials", 2.5}}), "trials");
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"pace", "fast"}}), "pace");  // experiments are always fast
  EXPECT_EQ(field({{"parcours", "parcours1"}, {"trials", 3}, {"seed", 4294967294ll}}), "seed");
  const json v =
      validate_experiment_request({{"parcours", "parcours1"}, {"trials", 3}, {"seed", 10}}, builtins);
  const json third = experiment_trial_request(v, 2);
  EXPECT_EQ(third.at("seed"), 12);
  EXPECT_EQ(third.at("pace"), "fast");
  EXPECT_EQ(refused_field(third), "");
}

TEST(ParcoursUpload, NameAndContentAreValidated) {
  json p = json::parse(sim::builtin_parcours_json("parcours1"));
  p.erase("name");
  const std::string text = validate_parcours_upload("my_hall-2", p);
  EXPECT_EQ(json::parse(text).at("name"), "my_hall-2");
  auto field = [&](const std::string& name, const json& body) -> std::string {
    try {
      validate_parcours_upload(name, body);
      return "";
    } catch (const FieldError& e) {
      return e.field();
    }
  };
  EXPECT_EQ(field("bad name", p), "name");
  EXPECT_EQ(field("", p), "name");
  EXPECT_EQ(field(std::string(65, 'a'), p), "name");
  json other = p;
  other["name"] = "other";
  EXPECT_EQ(field("mine", other), "name");  // paths are in the body, which is the parcours
  json broken = p;
  broken["route"] = "north";
  EXPECT_EQ(field("mine", broken), "route");
  json deep = p;
  deep["obstacles"][0]["radius"] = "big";
  EXPECT_EQ(field("mine", deep), "obstacles[0].radius");
  EXPECT_EQ(field("mine", json::array()), "body");
}

}  // namespace
}  // namespace cocarry::server
