#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include <sqlite3.h>

#include <chrono>
#include <thread>

#include "server/carry/progress_writer.hpp"
#include "server/carry/store.hpp"

namespace cocarry::server {
namespace {

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("cocarry_store_" + std::to_string(std::random_device{}()) + "_" + std::to_string(::getpid()));
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(StoreTest, TasksSurviveReopenAndInterruptedOnesFail) {
  std::int64_t queued_id = 0, running_id = 0, done_id = 0;
  {
    Store store(dir_);
    queued_id = store.create_task("carry", R"({"parcours":"parcours1"})").id;
    running_id = store.create_task("carry", R"({"parcours":"parcours2"})").id;
    done_id = store.create_task("carry", R"({"parcours":"parcours1","seed":3})").id;
    store.mark_running(running_id);
    store.mark_running(done_id);
    store.update_progress(running_id, "follow", 0.5);
    EXPECT_TRUE(store.finish_task(done_id, "succeeded", R"({"success":true})", ""));
  }
  Store store(dir_);
  EXPECT_EQ(store.fail_interrupted("server stopped while the task was running"), 1);
  const auto queued = store.task(queued_id);
  const auto running = store.task(running_id);
  const auto done = store.task(done_id);
  ASSERT_TRUE(queued && running && done);
  EXPECT_EQ(queued->state, "queued");
  EXPECT_EQ(queued->request_json, R"({"parcours":"parcours1"})");
  EXPECT_EQ(running->state, "failed");
  EXPECT_EQ(running->phase, "follow");
  EXPECT_EQ(running->error, "server stopped while the task was running");
  EXPECT_FALSE(running->finished_at.empty());
  EXPECT_EQ(done->state, "succeeded");
  EXPECT_EQ(done->result_json, R"({"success":true})");
  EXPECT_DOUBLE_EQ(done->progress, 1.0);
}

TEST_F(StoreTest, ListsNewestFirstWithFilterAndPaging) {
  Store store(dir_);
  for (int i = 0; i < 5; ++i) store.create_task("carry", "{\"seed\":" + std::to_string(i) + "}");
  store.mark_running(2);
  const auto all = store.tasks({});
  ASSERT_EQ(all.size(), 5u);
  EXPECT_EQ(all.front().id, 5);
  EXPECT_EQ(all.back().id, 1);
  const auto page = store.tasks({.state = std::nullopt, .limit = 2, .offset = 2});
  ASSERT_EQ(page.size(), 2u);
  EXPECT_EQ(page[0].id, 3);
  const auto running = store.tasks({.state = std::string("running")});
  ASSERT_EQ(running.size(), 1u);
  EXPECT_EQ(running[0].id, 2);
  EXPECT_EQ(store.count_tasks(std::string("queued")), 4);
  EXPECT_EQ(store.count_tasks(std::nullopt), 5);
}

TEST_F(StoreTest, FinishingTwiceIsRefused) {
  Store store(dir_);
  const auto id = store.create_task("carry", "{}").id;
  store.mark_running(id);
  EXPECT_TRUE(store.finish_task(id, "canceled", "", "canceled by the user"));
  EXPECT_FALSE(store.finish_task(id, "succeeded", "{}", ""));
  EXPECT_EQ(store.task(id)->state, "canceled");
}

TEST_F(StoreTest, ExperimentsOwnTheirTrials) {
  Store store(dir_);
  const auto experiment = store.create_experiment(R"({"trials":2})");
  store.create_task("carry", "{}", experiment.id);
  store.create_task("carry", "{}");
  store.create_task("carry", "{}", experiment.id);
  const auto trials = store.experiment_tasks(experiment.id);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_LT(trials[0].id, trials[1].id);
  store.finish_experiment(experiment.id, "succeeded", R"({"table":[]})");
  EXPECT_EQ(store.experiment(experiment.id)->result_json, R"({"table":[]})");
  EXPECT_FALSE(store.experiment(999).has_value());
}

TEST_F(StoreTest, MarkRunningOnlyFromQueuedAndQueuedListOldestFirst) {
  Store store(dir_);
  const auto a = store.create_task("carry", "{}").id;
  const auto b = store.create_task("carry", "{}").id;
  const auto c = store.create_task("carry", "{}").id;
  EXPECT_TRUE(store.finish_task(b, "canceled", "", "canceled by the user"));
  EXPECT_FALSE(store.mark_running(b));
  EXPECT_TRUE(store.mark_running(c));
  EXPECT_FALSE(store.mark_running(c));
  const auto queued = store.queued_tasks();
  ASSERT_EQ(queued.size(), 1u);
  EXPECT_EQ(queued[0].id, a);
}

TEST_F(StoreTest, ParcoursSurviveReopenAndReplace) {
  {
    Store store(dir_);
    store.put_parcours("hall", R"({"name":"hall","v":1})");
    store.put_parcours("corridor", R"({"name":"corridor"})");
    store.put_parcours("hall", R"({"name":"hall","v":2})");
  }
  Store store(dir_);
  EXPECT_EQ(store.parcours("hall").value_or(""), R"({"name":"hall","v":2})");
  EXPECT_FALSE(store.parcours("nowhere").has_value());
  EXPECT_EQ(store.parcours_names(), (std::vector<std::string>{"corridor", "hall"}));
}

TEST_F(StoreTest, ExperimentPartialResultKeepsState) {
  Store store(dir_);
  const auto id = store.create_experiment("{}").id;
  store.mark_experiment_running(id);
  store.update_experiment_result(id, R"({"successes":1})");
  const auto e = store.experiment(id);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->state, "running");
  EXPECT_EQ(e->result_json, R"({"successes":1})");
}

TEST_F(StoreTest, TracesSurviveReopenAreReplacedAndGoWhenTheTaskIsRequeued) {
  std::int64_t id = 0, other = 0;
  {
    Store store(dir_);
    id = store.create_task("carry", "{}").id;
    other = store.create_task("carry", "{}").id;
    EXPECT_FALSE(store.trace(id).has_value());
    store.put_trace(id, R"({"rows":1})");
    store.put_trace(id, R"({"rows":2})");
    store.put_trace(other, R"({"rows":3})");
    ASSERT_TRUE(store.mark_running(id));
    ASSERT_TRUE(store.finish_task(id, "failed", "{}", "x"));
  }
  Store store(dir_);
  EXPECT_EQ(store.trace(id).value_or(""), R"({"rows":2})");
  // A trial run again (resume) starts without its earlier trace.
  ASSERT_TRUE(store.requeue_task(id));
  EXPECT_FALSE(store.trace(id).has_value());
  EXPECT_EQ(store.trace(other).value_or(""), R"({"rows":3})");
}

TEST_F(StoreTest, UnopenableDatabaseNamesTheFile) {
  std::filesystem::create_directories(dir_ / "cocarry.sqlite3");  // a folder where the file should be
  try {
    Store store(dir_);
    FAIL() << "opened a directory as a database";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cocarry.sqlite3"), std::string::npos) << e.what();
  }
}

// A trial's thread posts its phase and goes on while the database is locked by another
// process (which makes a store write wait up to its busy timeout); the latest phase
// reaches the store once the lock is gone.
TEST_F(StoreTest, ProgressPostsNeverWaitForTheStoreAndTheLatestIsWritten) {
  Store store(dir_);
  const std::int64_t id = store.create_task("carry", R"({"parcours":"parcours1"})").id;
  store.mark_running(id);
  ProgressWriter writer(store);

  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "cocarry.sqlite3").string().c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const auto t0 = std::chrono::steady_clock::now();
  writer.post(id, "approach", 0.1);
  writer.post(id, "grasp", 0.2);  // the writer may be waiting on the lock with "approach"
  writer.post(id, "lift", 0.3);
  const double post_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);
  EXPECT_LT(post_s, 0.25) << "post() waited for the locked store";

  writer.flush();
  const auto task = store.task(id);
  ASSERT_TRUE(task);
  EXPECT_EQ(task->phase, "lift");
  EXPECT_DOUBLE_EQ(task->progress, 0.3);
  EXPECT_EQ(writer.dropped(), 0u);
}

// More tasks pending than the writer holds: the surplus is dropped and counted, never
// queued without bound.
TEST_F(StoreTest, ProgressOfTooManyTasksAtOnceIsDroppedAndCounted) {
  Store store(dir_);
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / "cocarry.sqlite3").string().c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  {
    ProgressWriter writer(store);
    writer.post(1, "approach", 0.1);  // may already be with the writer, waiting on the lock
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    for (std::int64_t id = 2; id < 2 + static_cast<std::int64_t>(ProgressWriter::kCapacity) + 5; ++id)
      writer.post(id, "approach", 0.1);
    EXPECT_GE(writer.dropped(), 4u);
    EXPECT_LE(writer.dropped(), 5u);
    ASSERT_EQ(sqlite3_exec(other, "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  }
  sqlite3_close(other);
}

}  // namespace
}  // namespace cocarry::server
