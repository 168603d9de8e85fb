#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "server/cli.hpp"

namespace fs = std::filesystem;
using namespace cocarry::cli;

namespace {

ParsedCommandLine parse(std::vector<std::string> args) { return parse_command_line(args); }

const ServeOptions& serve_of(const ParsedCommandLine& p) { return std::get<ServeOptions>(p.options); }

TEST(Cli, ServeWithoutOptionsLeavesEverythingToDefaults) {
  const auto p = parse({"serve"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  const auto& o = serve_of(p);
  EXPECT_FALSE(o.host || o.port || o.data_dir || o.web_root || o.config_file || o.body_limit_bytes ||
               o.threads || o.read_timeout_s || o.heartbeat_hz);
}

TEST(Cli, ServeParsesEveryOptionInBothSpellings) {
  const auto p =
      parse({"serve", "--listen", "127.0.0.1:0", "--data=/tmp/d", "--web", "/w", "--config", "c.json",
             "--body-limit=2048", "--threads", "3", "--read-timeout", "0.5", "--heartbeat-hz=20"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  const auto& o = serve_of(p);
  EXPECT_EQ(*o.host, "127.0.0.1");
  EXPECT_EQ(*o.port, 0);
  EXPECT_EQ(*o.data_dir, "/tmp/d");
  EXPECT_EQ(*o.web_root, "/w");
  EXPECT_EQ(*o.config_file, "c.json");
  EXPECT_EQ(*o.body_limit_bytes, 2048u);
  EXPECT_EQ(*o.threads, 3);
  EXPECT_DOUBLE_EQ(*o.read_timeout_s, 0.5);
  EXPECT_DOUBLE_EQ(*o.heartbeat_hz, 20.0);
}

TEST(Cli, ListenForms) {
  std::string host;
  std::uint16_t port = 1;
  EXPECT_FALSE(parse_listen("0.0.0.0:8080", host, port));
  EXPECT_EQ(host, "0.0.0.0");
  EXPECT_EQ(port, 8080);
  EXPECT_FALSE(parse_listen("[::1]:0", host, port));
  EXPECT_EQ(host, "::1");
  EXPECT_EQ(port, 0);
  EXPECT_FALSE(parse_listen("localhost:65535", host, port));
  EXPECT_EQ(host, "127.0.0.1");
  EXPECT_EQ(port, 65535);
  for (const char* bad :
       {"", "8080", ":8080", "127.0.0.1", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1", "127.0.0.1:80x",
        "256.0.0.1:80", "example.com:80", "[::1:80", "::1:80", "[]:80", "[1.2.3.4]:80"}) {
    SCOPED_TRACE(bad);
    host = "unchanged";
    EXPECT_TRUE(parse_listen(bad, host, port).has_value());
    EXPECT_EQ(host, "unchanged");
  }
}

TEST(Cli, ErrorsAreOneLineWithTheReason) {
  struct Case {
    std::vector<std::string> args;
    std::string contains;
  };
  const Case cases[] = {
      {{}, "missing command"},
      {{"frobnicate"}, "unknown command 'frobnicate'"},
      {{"--frob"}, "unknown option '--frob'"},
      {{"serve", "--frob"}, "unknown option '--frob'"},
      {{"serve", "--frob=1"}, "unknown option '--frob'"},
      {{"serve", "extra"}, "unexpected argument 'extra'"},
      {{"serve", "--listen"}, "--listen needs a value"},
      {{"serve", "--listen", "nowhere"}, "bad value for --listen"},
      {{"serve", "--threads", "0"}, "got '0'"},
      {{"serve", "--threads", "-1"}, "got '-1'"},
      {{"serve", "--threads", "2x"}, "got '2x'"},
      {{"serve", "--threads", "99999999999999999999"}, "bad value for --threads"},
      {{"serve", "--body-limit", "1e6"}, "got '1e6'"},
      {{"serve", "--body-limit", ""}, "bad value for --body-limit"},
      {{"serve", "--read-timeout", "0"}, "got '0'"},
      {{"serve", "--read-timeout", "nan"}, "got 'nan'"},
      {{"serve", "--heartbeat-hz", "-5"}, "got '-5'"},
      {{"serve", "--data", ""}, "bad value for --data"},
      {{"serve", "--model", ""}, "bad value for --model"},
      {{"run", "--parcours", "parcours1", "--model="}, "bad value for --model"},
      {{"experiment", "--parcours", "parcours1", "--data", ""}, "bad value for --data"},
      {{"experiment", "--parcours", "parcours1", "--csv", ""}, "bad value for --csv"},
      {{"experiment", "--parcours", "parcours1", "--csv"}, "--csv needs a value"},
      {{"run", "--parcours", "parcours1", "--trace="}, "bad value for --trace"},
      {{"learn-model", "--views", "2"}, "got '2'"},
      {{"learn-model", "--views", "65"}, "got '65'"},
      {{"learn-model", "--out"}, "--out needs a value"},
      {{"learn-model", "--out", ""}, "bad value for --out"},
      {{"learn-model", "extra"}, "unexpected argument 'extra'"},
      {{"generate-parcours"}, "--seed is required"},
      {{"generate-parcours", "--seed", "x"}, "bad value for --seed"},
      {{"generate-parcours", "--seed", "1", "--difficulty", "extreme"}, "expected easy, paper or hard"},
      {{"generate-parcours", "--seed", "1", "--table", "huge"}, "expected paper or random"},
      {{"generate-parcours", "--seed", "1", "--out", ""}, "bad value for --out"},
      // The API's ranges (server/trial_limits.hpp): seeds 0..4294967295, trials 1..1000.
      {{"run", "--parcours", "parcours1", "--seed", "4294967296"}, "[0, 4294967295]"},
      {{"generate-parcours", "--seed", "4294967296"}, "[0, 4294967295]"},
      {{"experiment", "--parcours", "parcours1", "--trials", "1001"}, "[1, 1000]"},
      {{"experiment", "--parcours", "parcours1", "--trials", "3", "--seed", "4294967294"},
       "--seed + --trials - 1 must be at most 4294967295"},
  };
  for (const auto& c : cases) {
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    SCOPED_TRACE(joined);
    const auto p = parse(c.args);
    EXPECT_EQ(p.outcome, ParseOutcome::kError);
    EXPECT_NE(p.text.find(c.contains), std::string::npos) << p.text;
    EXPECT_EQ(p.text.find('\n'), std::string::npos) << p.text;
    EXPECT_TRUE(p.text.starts_with("cocarry: ")) << p.text;
  }
}

TEST(Cli, HelpForProgramAndSubcommand) {
  for (const char* h : {"--help", "-h", "help"}) {
    const auto p = parse({h});
    EXPECT_EQ(p.outcome, ParseOutcome::kHelp);
    EXPECT_NE(p.text.find("serve"), std::string::npos);
  }
  const auto p = parse({"serve", "--threads", "3", "--help"});
  EXPECT_EQ(p.outcome, ParseOutcome::kHelp);
  for (const char* option :
       {"--listen", "--data", "--web", "--config", "--body-limit", "--threads", "--read-timeout"}) {
    EXPECT_NE(p.text.find(option), std::string::npos) << option;
  }
  EXPECT_EQ(parse({"--version"}).outcome, ParseOutcome::kHelp);
}

// The API's names: --population as the request field population (--human its old name),
// the same largest seed and trial count.
TEST(Cli, ExperimentTakesTheApisNamesAndRanges) {
  for (const char* option : {"--population", "--human"}) {
    const auto p = parse({"experiment", "--parcours", "generated", option, "varied", "--trials", "1000",
                          "--seed", "4294966296"});
    ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
    const auto& e = std::get<ExperimentOptions>(p.options);
    EXPECT_EQ(e.population, "varied");
    EXPECT_EQ(e.trials, 1000);
    EXPECT_EQ(e.seed, 4294966296u);
  }
  EXPECT_EQ(parse({"run", "--parcours", "parcours1", "--seed", "4294967295"}).outcome, ParseOutcome::kRun);
  // run takes an experiment's trial selection, so one trial of it can be re-run and traced.
  const auto r = parse(
      {"run", "--parcours", "generated:hard", "--human", "varied", "--table", "random", "--seed", "17"});
  ASSERT_EQ(r.outcome, ParseOutcome::kRun) << r.text;
  const auto& run = std::get<RunOptions>(r.options);
  EXPECT_EQ(run.generated_difficulty, "hard");
  EXPECT_EQ(run.population, "varied");
  EXPECT_TRUE(run.random_table);
  EXPECT_EQ(run.seed, 17u);
  EXPECT_EQ(parse({"run", "--parcours", "generated:odd"}).outcome, ParseOutcome::kError);
  EXPECT_EQ(parse({"experiment", "--parcours", "parcours1", "--population", "odd"}).outcome,
            ParseOutcome::kError);
}

TEST(Cli, TableModelStoreOptions) {
  // Default: the data directory's table_model.bin; --model overrides it.
  auto p = parse({"run", "--parcours", "parcours1"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_EQ(std::get<RunOptions>(p.options).store.path(), "data/table_model.bin");
  p = parse({"experiment", "--parcours", "parcours2", "--data", "/d", "--csv", "t1.csv"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_EQ(std::get<ExperimentOptions>(p.options).store.path(), "/d/table_model.bin");
  EXPECT_EQ(std::get<ExperimentOptions>(p.options).csv_file, "t1.csv");
  p = parse({"run", "--parcours", "parcours1", "--trace=run.csv"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_EQ(std::get<RunOptions>(p.options).trace_file, "run.csv");
  p = parse({"record", "--parcours", "parcours1", "--out", "o", "--data", "/d", "--model=/m.bin"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_EQ(std::get<RecordOptions>(p.options).store.path(), "/m.bin");
  EXPECT_FALSE(std::get<RecordOptions>(p.options).store.learn);
  EXPECT_FALSE(std::get<RecordOptions>(p.options).force);
  p = parse({"record", "--parcours", "parcours1", "--out", "o", "--model=/m.bin", "--learn", "--force"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_TRUE(std::get<RecordOptions>(p.options).store.learn);
  EXPECT_TRUE(std::get<RecordOptions>(p.options).force);
  p = parse({"run", "--parcours", "parcours1", "--learn"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_TRUE(std::get<RunOptions>(p.options).store.learn);
  p = parse({"experiment", "--parcours", "parcours1", "--learn"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_TRUE(std::get<ExperimentOptions>(p.options).store.learn);
  p = parse({"serve", "--model", "/m.bin"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_EQ(*serve_of(p).model_file, "/m.bin");
  EXPECT_FALSE(serve_of(p).learn);
  EXPECT_TRUE(serve_of(parse({"serve", "--model", "/m.bin", "--learn"})).learn);
  p = parse({"learn-model", "--out", "/x/t.bin", "--views=12", "--json"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  const auto& l = std::get<LearnModelOptions>(p.options);
  EXPECT_EQ(l.store.path(), "/x/t.bin");
  EXPECT_EQ(l.views, 12);
  EXPECT_TRUE(l.json);
  p = parse({"learn-model"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_EQ(std::get<LearnModelOptions>(p.options).store.path(), "data/table_model.bin");
  EXPECT_EQ(std::get<LearnModelOptions>(p.options).views, 24);
  EXPECT_NE(parse({"--help"}).text.find("learn-model"), std::string::npos);
}

TEST(Cli, GenerateParcoursOptions) {
  auto p = parse({"generate-parcours", "--seed", "7"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  const auto& d = std::get<GenerateParcoursOptions>(p.options);
  EXPECT_EQ(d.seed, 7u);
  EXPECT_EQ(d.difficulty, "paper");
  EXPECT_FALSE(d.random_table);
  EXPECT_TRUE(d.out_file.empty());
  p = parse(
      {"generate-parcours", "--seed=3", "--difficulty", "hard", "--table", "random", "--out", "g.json"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  const auto& h = std::get<GenerateParcoursOptions>(p.options);
  EXPECT_EQ(h.seed, 3u);
  EXPECT_EQ(h.difficulty, "hard");
  EXPECT_TRUE(h.random_table);
  EXPECT_EQ(h.out_file, "g.json");
  EXPECT_NE(parse({"--help"}).text.find("generate-parcours"), std::string::npos);
}

class ResolveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("cocarry_cli_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_ / "web");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string config(const std::string& text) {
    const auto p = dir_ / "config.json";
    std::ofstream(p) << text;
    return p.string();
  }
  ServeOptions base() {
    ServeOptions o;
    o.web_root = (dir_ / "web").string();
    o.data_dir = (dir_ / "data/nested").string();
    return o;
  }
  fs::path dir_;
};

TEST_F(ResolveTest, DefaultsAndDataDirectoryIsCreated) {
  const auto p = resolve_server_params(base());
  EXPECT_EQ(p.host, "127.0.0.1");
  EXPECT_EQ(p.port, 8080);
  EXPECT_EQ(p.body_limit_bytes, 1024u * 1024u);
  EXPECT_EQ(p.threads, 2);
  EXPECT_DOUBLE_EQ(p.read_timeout_s, 15.0);
  EXPECT_TRUE(fs::is_directory(dir_ / "data/nested"));
}

TEST_F(ResolveTest, CommandLineOverridesConfigOverridesDefaults) {
  ServeOptions o = base();
  o.data_dir.reset();
  o.web_root.reset();
  o.config_file = config(R"({
    "server": {"listen": "127.0.0.1:9000", "threads": 4, "read_timeout_s": 2.5, "body_limit_bytes": 100,
               "web_root": "web", "data_dir": "store"}})");
  o.threads = 1;
  const auto p = resolve_server_params(o);
  EXPECT_EQ(p.port, 9000);
  EXPECT_EQ(p.threads, 1);  // command line wins
  EXPECT_DOUBLE_EQ(p.read_timeout_s, 2.5);
  EXPECT_EQ(p.body_limit_bytes, 100u);
  EXPECT_EQ(fs::path(p.web_root), dir_ / "web");  // relative to the configuration file
  EXPECT_TRUE(fs::is_directory(dir_ / "store"));
}

TEST_F(ResolveTest, BadConfigurationThrowsWithTheOffendingValue) {
  struct Case {
    std::string json, contains;
  };
  const Case cases[] = {
      {"{", "not valid JSON"},
      {"[]", "must hold a JSON object"},
      {R"({"server": 3})", "must be an object"},
      {R"({"server": {"threds": 2}})", "unknown key server.threds"},
      {R"({"listen": "127.0.0.1:9000"})", "key \"listen\" is not under \"server\""},
      {R"({"server": {}, "world": {}})", "key \"world\" is not under \"server\""},
      {R"({"server": {"threads": "two"}})", "\"two\""},
      {R"({"server": {"threads": 0}})", "got 0"},
      {R"({"server": {"threads": -3}})", "-3"},
      {R"({"server": {"read_timeout_s": 0}})", "read_timeout_s"},
      {R"({"server": {"listen": "nowhere"}})", "nowhere"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.json);
    ServeOptions o = base();
    o.config_file = config(c.json);
    try {
      resolve_server_params(o);
      ADD_FAILURE() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.contains), std::string::npos) << e.what();
    }
  }
}

// deploy/cocarry.example.json shows every key, `serve --help` documents every key, and
// the example loads: neither can drift from what the parser takes.
TEST_F(ResolveTest, TheExampleConfigurationLoadsAndHoldsEveryDocumentedKey) {
  std::ifstream in(fs::path(COCARRY_SOURCE_DIR) / "deploy/cocarry.example.json");
  ASSERT_TRUE(in);
  const nlohmann::json example = nlohmann::json::parse(in);
  std::set<std::string> shown;
  for (const auto& [key, value] : example.at("server").items()) shown.insert(key);
  const std::vector<std::string> keys = server_config_keys();
  EXPECT_EQ(shown, std::set<std::string>(keys.begin(), keys.end()));
  const std::string help = parse({"serve", "--help"}).text;
  for (const std::string& key : keys) EXPECT_NE(help.find("\n  " + key + " "), std::string::npos) << key;

  fs::create_directories(dir_ / "robot");
  std::ofstream(dir_ / "token.txt") << "0123456789abcdef0123\n";
  ServeOptions o;
  o.config_file = config(example.dump());
  const auto p = resolve_server_params(o);
  const nlohmann::json& e = example.at("server");
  EXPECT_EQ(fs::path(p.data_dir), dir_ / e.at("data_dir").get<std::string>());
  EXPECT_EQ(fs::path(p.web_root), dir_ / "web");
  EXPECT_EQ(p.access.token, "0123456789abcdef0123");
  EXPECT_EQ(p.access.cors_origins, e.at("cors_origins").get<std::vector<std::string>>());
  EXPECT_EQ(p.threads, e.at("threads").get<int>());
  EXPECT_EQ(p.json_max_depth, e.at("json_max_depth").get<int>());
  EXPECT_EQ(p.max_experiment_trials, e.at("max_experiment_trials").get<std::size_t>());
  EXPECT_DOUBLE_EQ(p.write_timeout_s, e.at("write_timeout_s").get<double>());
}

TEST_F(ResolveTest, MissingWebRootOrConfigFileThrows) {
  ServeOptions o = base();
  o.web_root = (dir_ / "nope").string();
  EXPECT_THROW(resolve_server_params(o), std::invalid_argument);
  o = base();
  o.config_file = (dir_ / "missing.json").string();
  EXPECT_THROW(resolve_server_params(o), std::invalid_argument);
}

}  // namespace

namespace {

// The generic table parser, with a flag, as the later subcommands (run --json) need.
struct TrialOptions {
  std::string parcours;
  bool json = false;
  int seed = 1;
};

const OptionSpec<TrialOptions> kTrialSpecs[] = {
    {"--parcours", "NAME", "parcours",
     [](std::string_view v, TrialOptions& o) -> OptionError {
       o.parcours = std::string(v);
       return std::nullopt;
     }},
    {"--seed", "N", "seed",
     [](std::string_view v, TrialOptions& o) { return parse_integer<int>(v, 0, 100, o.seed); }},
    {"--json", "", "print JSON",
     [](std::string_view, TrialOptions& o) -> OptionError {
       o.json = true;
       return std::nullopt;
     }},
};

ParsedOptions<TrialOptions> parse_trial(std::vector<std::string> args) {
  return parse_options<TrialOptions>("run", "One trial.", kTrialSpecs, args);
}

TEST(CliOptions, FlagsAndValues) {
  auto p = parse_trial({"--parcours", "p1", "--json", "--seed=7"});
  ASSERT_EQ(p.outcome, ParseOutcome::kRun) << p.text;
  EXPECT_EQ(p.options.parcours, "p1");
  EXPECT_TRUE(p.options.json);
  EXPECT_EQ(p.options.seed, 7);
  p = parse_trial({"--parcours", "p1"});
  EXPECT_FALSE(p.options.json);
}

TEST(CliOptions, FlagWithValueAndBadValuesAreErrors) {
  auto p = parse_trial({"--json=yes"});
  EXPECT_EQ(p.outcome, ParseOutcome::kError);
  EXPECT_EQ(p.text, "cocarry: run: option --json takes no value");
  p = parse_trial({"--seed", "101"});
  EXPECT_EQ(p.outcome, ParseOutcome::kError);
  EXPECT_EQ(p.text, "cocarry: run: bad value for --seed: expected an integer in [0, 100], got '101'");
}

TEST(CliOptions, HelpListsFlagsWithoutMetavar) {
  const auto p = parse_trial({"--help"});
  ASSERT_EQ(p.outcome, ParseOutcome::kHelp);
  EXPECT_NE(p.text.find("usage: cocarry run [options]"), std::string::npos);
  EXPECT_NE(p.text.find("  --json "), std::string::npos);
  EXPECT_NE(p.text.find("--seed N"), std::string::npos);
}

}  // namespace
