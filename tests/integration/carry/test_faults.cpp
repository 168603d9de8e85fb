// Faults through the real binary (issue 16): kill -9 during an experiment, then restart
// and resume (same seeds, same results); a full disk (a small tmpfs) makes writes 507
// while reads work, and nothing is corrupt once space returns; a database held by another
// process is waited for (busy_timeout), and past the wait is a 503, never a 500.
#include <gtest/gtest.h>
#include <sys/mount.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>

#include "tests/integration/carry/carry_http.hpp"

namespace cocarry::carry_it {
namespace {

using nlohmann::json;

bool terminal(const json& state) {
  return state == "succeeded" || state == "failed" || state == "canceled" || state == "interrupted";
}

json wait_experiment(const std::string& port, std::int64_t id, double timeout_s = 300) {
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  json e;
  do {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    e = request(port, "GET", "/api/experiments/" + std::to_string(id)).json();
  } while (!terminal(e.at("state")) && Clock::now() < until);
  return e;
}

// A small valid parcours for PUT /api/parcours/{name}.
std::string sim_parcours(const std::string& name = "kept") {
  return R"({"name":")" + name +
         R"(","waypoints":[],"goal":{"table":{"x":3,"y":0}},"table_start":{"x":0,"y":0},)"
         R"("robot_start":{"x":-2.75,"y":0},"human_start":{"x":0.8,"y":0,"yaw_deg":180}})";
}

// What a deterministic trial gives: everything but wall-clock figures.
json table_without_wall_times(json table) {
  table.erase("real_time_factor");
  return table;
}

TEST(Faults, KillDuringAnExperimentKeepsFinishedTrialsAndResumesWithTheSameResults) {
  const fs::path root = temp_dir("kill");
  const fs::path data = root / "data";
  const std::string body = R"({"parcours":"parcours1","trials":4,"seed":11,"max_sim_time_s":6})";
  std::int64_t id = 0;
  std::map<std::int64_t, json> finished_before;
  {
    ServerProcess server(data);
    const Reply r = request(server.port(), "POST", "/api/experiments", body);
    ASSERT_EQ(r.status, 201) << r.body;
    id = r.json().at("id");
    // Kill it once a trial has finished and another is running.
    const auto until = Clock::now() + std::chrono::seconds(300);
    json e;
    for (;;) {
      e = request(server.port(), "GET", "/api/experiments/" + std::to_string(id)).json();
      int done = 0, running = 0;
      for (const json& t : e.at("trials")) {
        done += t.at("state") == "succeeded" || t.at("state") == "failed";
        running += t.at("state") == "running";
      }
      if ((done >= 1 && running >= 1) || Clock::now() > until || terminal(e.at("state"))) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_EQ(e.at("state"), "running") << e.dump();
    for (const json& t : e.at("trials")) {
      if (t.at("state") != "succeeded" && t.at("state") != "failed") continue;
      finished_before[t.at("id")] =
          request(server.port(), "GET", "/api/tasks/" + std::to_string(t.at("id").get<int>())).json();
    }
    ASSERT_FALSE(finished_before.empty());
    EXPECT_EQ(server.stop(SIGKILL), -SIGKILL);
  }
  ServerProcess server(data);
  const std::string target = "/api/experiments/" + std::to_string(id);
  json e = request(server.port(), "GET", target).json();
  EXPECT_EQ(e.at("state"), "interrupted") << e.dump();
  EXPECT_FALSE(e.at("complete").get<bool>());
  EXPECT_GE(e.at("interrupted").get<int>(), 1);
  if (e.at("table").is_object()) {
    EXPECT_TRUE(e.at("table").at("success_rate").is_null()) << e.at("table").dump();
  }
  int interrupted = 0;
  for (const json& t : e.at("trials")) {
    const json task =
        request(server.port(), "GET", "/api/tasks/" + std::to_string(t.at("id").get<int>())).json();
    if (const auto it = finished_before.find(t.at("id")); it != finished_before.end()) {
      EXPECT_EQ(task.at("state"), it->second.at("state")) << "a finished trial was lost";
      EXPECT_EQ(task.at("result"), it->second.at("result"));
    } else if (task.at("state") == "failed" &&
               task.at("error").get<std::string>().find("server stopped") != std::string::npos) {
      ++interrupted;
    } else {
      // Finished between the look above and the kill: kept with its result.
      EXPECT_TRUE(task.at("state") == "succeeded" || task.at("state") == "failed") << task.dump();
      EXPECT_TRUE(task.at("result").is_object()) << task.dump();
    }
  }
  EXPECT_EQ(e.at("interrupted").get<int>(), interrupted);
  EXPECT_EQ(request(server.port(), "POST", "/api/experiments/999/resume").status, 404);
  const Reply resumed = request(server.port(), "POST", target + "/resume");
  ASSERT_EQ(resumed.status, 200) << resumed.body;
  EXPECT_EQ(resumed.json().at("requeued").get<int>(), interrupted);
  e = wait_experiment(server.port(), id);
  ASSERT_EQ(e.at("state"), "succeeded") << e.dump();
  EXPECT_TRUE(e.at("complete").get<bool>());
  EXPECT_EQ(e.at("table").at("trials"), 4);
  EXPECT_EQ(e.at("table").at("seeds"), json::array({11, 12, 13, 14}));
  EXPECT_FALSE(e.at("table").at("success_rate").is_null());
  EXPECT_EQ(request(server.port(), "POST", target + "/resume").status, 409);

  // The same experiment, uninterrupted, gives the same table.
  const Reply again = request(server.port(), "POST", "/api/experiments", body);
  ASSERT_EQ(again.status, 201);
  const json reference = wait_experiment(server.port(), again.json().at("id"));
  ASSERT_EQ(reference.at("state"), "succeeded");
  EXPECT_EQ(table_without_wall_times(e.at("table")), table_without_wall_times(reference.at("table")));
  fs::remove_all(root);
}

// A tmpfs of a few MB as the data directory, filled to the last byte.
class FullDiskTest : public ::testing::Test {
 public:
  void SetUp() override {
    fs::create_directories(mnt_);
    if (mount("tmpfs", mnt_.c_str(), "tmpfs", 0, "size=4m") != 0)
      GTEST_SKIP() << "cannot mount a tmpfs here (not root?): " << std::strerror(errno);
    mounted_ = true;
  }
  void TearDown() override {
    if (mounted_) umount2(mnt_.c_str(), MNT_DETACH);
    fs::remove_all(root_);
  }
  void fill() {
    std::ofstream f(mnt_ / "filler", std::ios::binary);
    const std::string block(64 * 1024, 'x');
    while (f.write(block.data(), block.size())) {
    }
  }
  void free_space() { fs::remove(mnt_ / "filler"); }

  fs::path root_ = temp_dir("full");
  fs::path mnt_ = root_ / "mnt";
  bool mounted_ = false;
};

TEST_F(FullDiskTest, WritesAre507ReadsWorkAndNothingIsCorruptAfterSpaceReturns) {
  const std::string task = R"({"parcours":"parcours1","pace":"fast","max_sim_time_s":1})";
  const std::vector<std::string> model = {"--model", (root_ / "table_model.bin").string(), "--learn"};
  std::int64_t before = 0;
  {
    ServerProcess server(mnt_ / "data", model);
    ASSERT_EQ(request(server.port(), "POST", "/api/tasks", task).status, 201);
    ASSERT_EQ(request(server.port(), "PUT", "/api/parcours/kept", std::string(sim_parcours())).status, 201);
    fill();
    for (int i = 0; i < 3; ++i) {
      const Reply r = request(server.port(), "POST", "/api/tasks", task);
      EXPECT_EQ(r.status, 507) << r.body;
      EXPECT_EQ(r.content_type, "application/problem+json");
      EXPECT_EQ(r.json().at("type"), "/problems/insufficient-storage");
      EXPECT_EQ(request(server.port(), "PUT", "/api/parcours/lost", std::string(sim_parcours("lost"))).status,
                507);
    }
    const Reply list = request(server.port(), "GET", "/api/tasks");
    EXPECT_EQ(list.status, 200);
    before = list.json().at("total");
    EXPECT_EQ(before, 1);
    EXPECT_EQ(request(server.port(), "GET", "/api/parcours/kept").status, 200);
    EXPECT_EQ(request(server.port(), "GET", "/api/health").status, 200);
    free_space();
    const Reply ok = request(server.port(), "POST", "/api/tasks", task);
    EXPECT_EQ(ok.status, 201) << ok.body;
    EXPECT_TRUE(server.alive());
  }
  const std::string check =
      "sqlite3 '" + (mnt_ / "data/cocarry.sqlite3").string() + "' 'PRAGMA integrity_check'";
  FILE* p = popen(check.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char line[256] = {};
  ASSERT_NE(fgets(line, sizeof line, p), nullptr);
  pclose(p);
  EXPECT_EQ(std::string(line), "ok\n");
  ServerProcess server(mnt_ / "data", model);
  EXPECT_EQ(request(server.port(), "GET", "/api/tasks").json().at("total"), before + 1);
  EXPECT_EQ(request(server.port(), "GET", "/api/parcours/lost").status, 404);
}

TEST(Faults, ABusyDatabaseIsWaitedForAndPastTheWaitIs503) {
  const fs::path root = temp_dir("busy");
  const fs::path data = root / "data";
  ServerProcess server(data);
  const std::string task = R"({"parcours":"parcours1","pace":"fast","max_sim_time_s":1})";
  ASSERT_EQ(request(server.port(), "POST", "/api/tasks", task).status, 201);
  const std::string db = (data / "cocarry.sqlite3").string();
  // Another process takes the write lock for `seconds`.
  auto hold = [&](double seconds) {
    const std::string cmd = "(echo 'BEGIN EXCLUSIVE;'; sleep " + std::to_string(seconds) +
                            "; echo 'COMMIT;') | sqlite3 '" + db + "' &";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  };
  hold(1.5);
  auto t0 = Clock::now();
  const Reply waited = request(server.port(), "POST", "/api/tasks", task);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_EQ(waited.status, 201) << waited.body;
  EXPECT_GT(s, 0.5) << "the write did not wait for the lock";
  std::printf("write behind a 1.5 s lock: %d after %.2f s\n", waited.status, s);
  hold(8);
  const Reply busy = request(server.port(), "POST", "/api/tasks", task);
  EXPECT_EQ(busy.status, 503) << busy.body;
  EXPECT_EQ(busy.content_type, "application/problem+json");
  EXPECT_EQ(busy.header("Retry-After"), "5");
  EXPECT_EQ(busy.json().at("type"), "/problems/unavailable");  // was /problems/busy
  EXPECT_EQ(busy.body.find("sqlite"), std::string::npos) << "internals leak: " << busy.body;
  std::this_thread::sleep_for(std::chrono::seconds(4));
  EXPECT_EQ(request(server.port(), "GET", "/api/tasks").json().at("total"), 2);
  EXPECT_TRUE(server.alive());
  fs::remove_all(root);
}

// Two servers on one data directory (issue 17): the second refuses before it touches the
// store (its start-up recovery would fail the first one's running task), and kill -9 of
// the first frees the directory.
TEST(Faults, ASecondServerOnTheSameDataDirectoryRefusesAndLeavesTheRunningTaskAlone) {
  const fs::path root = temp_dir("lock");
  const fs::path data = root / "data";
  std::int64_t id = 0;
  {
    ServerProcess first(data);
    const Reply r = request(first.port(), "POST", "/api/tasks",
                            R"({"parcours":"parcours1","pace":"realtime","max_sim_time_s":1000})");
    ASSERT_EQ(r.status, 201) << r.body;
    id = r.json().at("id");
    const std::string target = "/api/tasks/" + std::to_string(id);
    const auto until = Clock::now() + std::chrono::seconds(60);
    while (request(first.port(), "GET", target).json().at("state") != "running" && Clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_EQ(request(first.port(), "GET", target).json().at("state"), "running");

    const fs::path err = root / "second.err";
    it::ChildProcess second(serve_args(data, {}), err);
    EXPECT_FALSE(second.read_line(std::chrono::seconds(10)).has_value());  // no URL: it never served
    EXPECT_EQ(second.wait(std::chrono::seconds(10)), 2);
    std::ifstream in(err);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_TRUE(text.starts_with("cocarry: serve: data directory '" + data.string() + "' is in use")) << text;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;

    const json t = request(first.port(), "GET", target).json();
    EXPECT_EQ(t.at("state"), "running") << t.dump();
    EXPECT_TRUE(t.at("error").is_null() || t.at("error") == "") << t.dump();
    EXPECT_EQ(first.stop(SIGKILL), -SIGKILL);
  }
  // The kernel dropped the dead server's lock: a restart needs no clean-up.
  ServerProcess again(data);
  const json t = request(again.port(), "GET", "/api/tasks/" + std::to_string(id)).json();
  EXPECT_EQ(t.at("state"), "failed");
  EXPECT_EQ(t.at("error"), "server stopped while the task was running");
  fs::remove_all(root);
}

}  // namespace
}  // namespace cocarry::carry_it
