// The carry succeeds end to end over HTTP, on each parcours (CTest label carry_success).
#include <gtest/gtest.h>

#include "tests/integration/carry/carry_http.hpp"

namespace cocarry::carry_it {
namespace {

using nlohmann::json;

TEST(CarrySuccess, FastCarrySucceedsOnEachParcours) {
  const fs::path root = temp_dir("success");
  {
    ServerProcess server(root / "data");
    std::vector<std::int64_t> ids;
    for (const char* parcours : {"parcours1", "parcours2"}) {
      const Reply r =
          request(server.port(), "POST", "/api/tasks", json{{"parcours", parcours}, {"seed", 1}}.dump());
      ASSERT_EQ(r.status, 201) << r.body;
      ids.push_back(r.json().at("id"));
    }
    for (std::int64_t id : ids) {
      json t;
      const auto until = Clock::now() + std::chrono::seconds(300);
      do {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        t = request(server.port(), "GET", "/api/tasks/" + std::to_string(id)).json();
      } while ((t.at("state") == "queued" || t.at("state") == "running") && Clock::now() < until);
      EXPECT_EQ(t.at("state"), "succeeded") << t.dump();
      EXPECT_TRUE(t.at("result").at("success").get<bool>());
    }
  }
  fs::remove_all(root);
}

}  // namespace
}  // namespace cocarry::carry_it
