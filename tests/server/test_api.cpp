#include <gtest/gtest.h>

#include "server/api.hpp"
#include "server/url.hpp"

using namespace cocarry::server;

TEST(Problem, HasTheRfc9457Members) {
  const auto j = problem_json(404, "no such task 7", kProblemNotFound, "/api/tasks/7");
  EXPECT_EQ(j.at("type"), "/problems/not-found");
  EXPECT_EQ(j.at("title"), "Not Found");
  EXPECT_EQ(j.at("status"), 404);
  EXPECT_EQ(j.at("detail"), "no such task 7");
  EXPECT_EQ(j.at("instance"), "/api/tasks/7");
}

TEST(Problem, DefaultTypeFollowsStatusAndInstanceIsOptional) {
  EXPECT_EQ(problem_json(413, "x").at("type"), kProblemBodyTooLarge);
  EXPECT_EQ(problem_json(415, "x").at("type"), kProblemUnsupportedMediaType);
  EXPECT_EQ(problem_json(503, "x").at("type"), kProblemInternal);
  EXPECT_EQ(problem_json(418, "x").at("type"), "about:blank");
  EXPECT_EQ(problem_json(418, "x").at("title"), "Unknown");
  EXPECT_FALSE(problem_json(400, "x").contains("instance"));
}

TEST(Problem, ResponseIsProblemJsonAndSurvivesInvalidUtf8) {
  const ApiResponse r = problem_response(400, "bad \xff byte", {}, "/a\xfe");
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
