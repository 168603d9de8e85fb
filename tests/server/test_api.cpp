#include <gtest/gtest.h>

#include <set>

#include "server/api.hpp"
#include "server/url.hpp"

using namespace cocarry::server;

TEST(Problem, HasTheRfc9457Members) {
  const auto j = problem_json(404, "no such task 7", "/api/tasks/7");
  EXPECT_EQ(j.at("type"), "/problems/not-found");
  EXPECT_EQ(j.at("title"), "Not Found");
  EXPECT_EQ(j.at("status"), 404);
  EXPECT_EQ(j.at("detail"), "no such task 7");
  EXPECT_EQ(j.at("instance"), "/api/tasks/7");
}

TEST(Problem, TypeFollowsStatusAndInstanceAndFieldAreOptional) {
  EXPECT_EQ(problem_json(400, "x").at("type"), "/problems/validation");
  EXPECT_EQ(problem_json(404, "x").at("type"), "/problems/not-found");
  EXPECT_EQ(problem_json(409, "x").at("type"), "/problems/conflict");
  EXPECT_EQ(problem_json(413, "x").at("type"), "/problems/payload-too-large");
  EXPECT_EQ(problem_json(415, "x").at("type"), kProblemUnsupportedMediaType);
  EXPECT_EQ(problem_json(429, "x").at("type"), "/problems/too-many-requests");
  EXPECT_EQ(problem_json(500, "x").at("type"), "/problems/internal");
  EXPECT_EQ(problem_json(503, "x").at("type"), "/problems/unavailable");
  EXPECT_EQ(problem_json(507, "x").at("type"), "/problems/insufficient-storage");
  EXPECT_EQ(problem_json(502, "x").at("type"), "/problems/internal");
  EXPECT_EQ(problem_json(418, "x").at("type"), "about:blank");
  EXPECT_EQ(problem_json(418, "x").at("title"), "Unknown");
  EXPECT_FALSE(problem_json(400, "x").contains("instance"));
  EXPECT_FALSE(problem_json(400, "x").contains("field"));
  EXPECT_EQ(problem_json(400, "x", "/api/tasks", "seed").at("field"), "seed");
}

TEST(Problem, EveryTypeHasOneStatusAndADescription) {
  std::set<std::string_view> types;
  std::set<int> statuses;
  for (const ProblemTypeDoc& t : problem_types()) {
    EXPECT_TRUE(types.insert(t.type).second) << t.type;
    EXPECT_TRUE(statuses.insert(t.status).second) << t.status;
    EXPECT_TRUE(t.type.starts_with("/problems/")) << t.type;
    EXPECT_FALSE(t.meaning.empty()) << t.type;
    EXPECT_EQ(problem_type(t.status), t.type);
    EXPECT_NE(status_reason(t.status), "Unknown") << t.status;
  }
}

TEST(Problem, ResponseIsProblemJsonAndSurvivesInvalidUtf8) {
  const ApiResponse r = problem_response(400, "bad \xff byte", "/a\xfe");
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(r.content_type, "application/problem+json");
  const auto j = nlohmann::json::parse(r.body);
  EXPECT_EQ(j.at("status"), 400);
  EXPECT_EQ(j.at("title"), "Bad Request");
}

TEST(StatusReason, KnownStatuses) {
  EXPECT_EQ(status_reason(200), "OK");
  EXPECT_EQ(status_reason(405), "Method Not Allowed");
  EXPECT_EQ(status_reason(431), "Request Header Fields Too Large");
}

TEST(Url, PercentDecode) {
  EXPECT_EQ(percent_decode("a%20b%2Fc"), "a b/c");
  EXPECT_EQ(percent_decode("a+b"), "a+b");
  EXPECT_EQ(percent_decode("a+b", true), "a b");
  EXPECT_FALSE(percent_decode("%"));
  EXPECT_FALSE(percent_decode("%4"));
  EXPECT_FALSE(percent_decode("ab%4"));
  EXPECT_FALSE(percent_decode("%g0"));
  EXPECT_EQ(percent_decode("%252e"), "%2e");  // decoded exactly once
}

TEST(Url, ParseQuery) {
  const auto q = parse_query("map=model&x=1%202&flag&&x=3");
  ASSERT_TRUE(q);
  EXPECT_EQ(q->at("map"), "model");
  EXPECT_EQ(q->at("x"), "3");
  EXPECT_EQ(q->at("flag"), "");
  EXPECT_EQ(q->size(), 3u);
  EXPECT_FALSE(parse_query("a=%zz"));
}
