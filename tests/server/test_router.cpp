#include <gtest/gtest.h>

#include "server/router.hpp"

using namespace cocarry::server;

namespace {

RouteDoc doc(std::string summary) {
  RouteDoc d;
  d.summary = std::move(summary);
  return d;
}

Handler reply(std::string tag) {
  return [tag](const ApiRequest& r) {
    nlohmann::json j = {{"tag", tag}, {"params", r.params}, {"query", r.query}, {"body", r.body}};
    return ApiResponse::json(200, j);
  };
}

class RouterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    router_.add("GET", "/api/tasks", {"list", {}, BodyKind::kNone, {"state"}}, reply("list"));
    router_.add("POST", "/api/tasks", {"create", {{201, "created"}}, BodyKind::kJson}, reply("create"));
    router_.add("GET", "/api/tasks/{id}", {"get", {}, BodyKind::kNone, {"verbose", "name"}}, reply("get"));
    router_.add("GET", "/api/tasks/stats", doc("%s"), reply("stats"));
    router_.add("POST", "/api/tasks/{id}/cancel", doc("%s"), reply("cancel"));
    router_.add("PUT", "/api/parcours/{name}", {"put", {}, BodyKind::kJson}, reply("put"));
    router_.add("GET", "/api/fail", doc("%s"),
                [](const ApiRequest&) -> ApiResponse { throw std::runtime_error("boom"); });
    router_.add("GET", "/api/missing/{id}", doc("%s"), [](const ApiRequest& r) -> ApiResponse {
      throw ApiError(404, "no thing " + r.params.at("id"));
    });
  }
  ApiResponse get(std::string_view target) const { return router_.dispatch({"GET", target, "", ""}); }
  static nlohmann::json json_of(const ApiResponse& r) { return nlohmann::json::parse(r.body); }
  Router router_;
};

TEST_F(RouterTest, MatchesLiteralsAndParameters) {
  auto m = router_.match("GET", "/api/tasks/42");
  ASSERT_NE(m.route, nullptr);
  EXPECT_EQ(m.route->pattern, "/api/tasks/{id}");
  EXPECT_EQ(m.params.at("id"), "42");

  m = router_.match("POST", "/api/tasks/a%2Fb/cancel");
  ASSERT_NE(m.route, nullptr);
  EXPECT_EQ(m.params.at("id"), "a/b");  // decoded after splitting: %2F stays inside the segment
}

TEST_F(RouterTest, LiteralSegmentBeatsParameter) {
  auto m = router_.match("GET", "/api/tasks/stats");
  ASSERT_NE(m.route, nullptr);
  EXPECT_EQ(m.route->pattern, "/api/tasks/stats");
}

TEST_F(RouterTest, NoMatchForOtherShapes) {
  for (const char* path :
       {"/api/tasks/", "/api/tasks//cancel", "/api/task", "/api/tasks/1/2", "api/tasks", "/api"}) {
    SCOPED_TRACE(path);
    auto m = router_.match("GET", path);
    EXPECT_EQ(m.route, nullptr);
    EXPECT_TRUE(m.allowed.empty());
  }
}

TEST_F(RouterTest, ReportsAllowedMethods) {
  auto m = router_.match("DELETE", "/api/tasks");
  EXPECT_EQ(m.route, nullptr);
  EXPECT_EQ(m.allowed, (std::vector<std::string>{"GET", "POST"}));
}

TEST_F(RouterTest, DispatchUnknownPathIs404Problem) {
  const ApiResponse r = get("/api/nothing?x=1");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(r.content_type, "application/problem+json");
  const auto j = json_of(r);
  EXPECT_EQ(j.at("type"), "/problems/not-found");
  EXPECT_EQ(j.at("status"), 404);
  EXPECT_EQ(j.at("instance"), "/api/nothing");
}

TEST_F(RouterTest, DispatchWrongMethodIs405WithAllow) {
  const ApiResponse r = router_.dispatch({"DELETE", "/api/tasks", "", ""});
  EXPECT_EQ(r.status, 405);
  EXPECT_EQ(r.content_type, "application/problem+json");
  ASSERT_EQ(r.headers.size(), 1u);
  EXPECT_EQ(r.headers[0].first, "Allow");
  EXPECT_EQ(r.headers[0].second, "GET, POST");
  EXPECT_EQ(json_of(r).at("status"), 405);
}

TEST_F(RouterTest, DispatchPassesParamsQueryAndBody) {
  auto r = get("/api/tasks/7?verbose=1&name=a%20b");
  ASSERT_EQ(r.status, 200);
  auto j = json_of(r);
  EXPECT_EQ(j.at("tag"), "get");
  EXPECT_EQ(j.at("params").at("id"), "7");
  EXPECT_EQ(j.at("query").at("name"), "a b");

  r = router_.dispatch({"POST", "/api/tasks", "application/json; charset=utf-8", R"({"parcours":"p1"})"});
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(json_of(r).at("body").at("parcours"), "p1");
  r = router_.dispatch({"PUT", "/api/parcours/x", "application/vnd.cocarry+json", "[1,2]"});
  EXPECT_EQ(r.status, 200);
}

TEST_F(RouterTest, DispatchRejectsWrongContentTypeWith415) {
  for (const char* type : {"", "text/plain", "application/x-www-form-urlencoded", "application/jsonx"}) {
    SCOPED_TRACE(type);
    const ApiResponse r = router_.dispatch({"POST", "/api/tasks", type, "{}"});
    EXPECT_EQ(r.status, 415);
    EXPECT_EQ(r.content_type, "application/problem+json");
    EXPECT_EQ(json_of(r).at("type"), kProblemUnsupportedMediaType);
  }
}

TEST_F(RouterTest, DispatchRejectsMalformedJsonWith400) {
  for (const char* body : {"", "{", "{\"a\":}", "nul", "{} {}"}) {
    SCOPED_TRACE(body);
    const ApiResponse r = router_.dispatch({"POST", "/api/tasks", "application/json", body});
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(json_of(r).at("type"), "/problems/validation");
  }
}

TEST_F(RouterTest, DispatchRefusesDeepNestingAndHugeNumbersWith400) {
  std::string deep(100000, '[');
  deep += std::string(100000, ']');
  ApiResponse r = router_.dispatch({"POST", "/api/tasks", "application/json", deep});
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(json_of(r).at("type"), kProblemValidation);
  EXPECT_NE(json_of(r).at("detail").get<std::string>().find("64"), std::string::npos);
  r = router_.dispatch({"POST", "/api/tasks", "application/json", R"({"seed":1e400})"});
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(json_of(r).at("type"), kProblemValidation);
  Router shallow(2);
  shallow.add("POST", "/api/x", {"x", {}, BodyKind::kJson}, reply("x"));
  EXPECT_EQ(shallow.dispatch({"POST", "/api/x", "application/json", "[[1]]"}).status, 200);
  EXPECT_EQ(shallow.dispatch({"POST", "/api/x", "application/json", "[[[1]]]"}).status, 400);
}

TEST_F(RouterTest, InvalidUtf8FromTheClientGivesValidJson) {
  // The handler echoes the decoded query and path parameter into its JSON answer.
  for (const char* target : {"/api/tasks?state=%ff%fe", "/api/tasks/%ff"}) {
    SCOPED_TRACE(target);
    const ApiResponse r = get(target);
    EXPECT_EQ(r.status, 200);
    EXPECT_NO_THROW(json_of(r));
  }
  const ApiResponse r = get("/api/missing/%ff%fe");
  EXPECT_EQ(r.status, 404);
  EXPECT_NO_THROW(json_of(r));
}

TEST_F(RouterTest, NonStandardExceptionsBecome500) {
  Router r;
  r.add("GET", "/api/odd", doc("odd"), [](const ApiRequest&) -> ApiResponse { throw 42; });
  const ApiResponse res = r.dispatch({"GET", "/api/odd", "", ""});
  EXPECT_EQ(res.status, 500);
  EXPECT_EQ(json_of(res).at("type"), "/problems/internal");
}

TEST_F(RouterTest, DispatchRejectsMalformedQueryWith400) {
  const ApiResponse r = get("/api/tasks?x=%zz");
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(json_of(r).at("type"), kProblemValidation);
}

TEST_F(RouterTest, UnknownQueryParametersAreRefusedNamingTheParameter) {
  for (const char* target : {"/api/tasks?stat=queued", "/api/tasks?state=queued&limt=5", "/api/tasks/7?x",
                             "/api/v1/tasks/stats?verbose=1"}) {
    SCOPED_TRACE(target);
    const ApiResponse r = get(target);
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(r.content_type, "application/problem+json");
    const auto j = json_of(r);
    EXPECT_EQ(j.at("type"), "/problems/validation");
    const std::string field = j.at("field");
    EXPECT_TRUE(field == "stat" || field == "limt" || field == "x" || field == "verbose") << field;
    EXPECT_NE(j.at("detail").get<std::string>().find("'" + field + "'"), std::string::npos) << j.dump();
  }
  // The detail says what the route takes.
  EXPECT_NE(json_of(get("/api/tasks?stat=1")).at("detail").get<std::string>().find("takes state"),
            std::string::npos);
  EXPECT_NE(json_of(get("/api/tasks/stats?a=1")).at("detail").get<std::string>().find("takes none"),
            std::string::npos);
  // Declared ones pass; the unknown check runs before the handler (which would answer 200).
  EXPECT_EQ(get("/api/tasks?state=queued").status, 200);
  EXPECT_EQ(get("/api/tasks/stats").status, 200);
}

TEST_F(RouterTest, VersionedPrefixRoutesLikeTheAlias) {
  auto r = get("/api/v1/tasks/7?verbose=1");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(json_of(r).at("tag"), "get");
  EXPECT_EQ(json_of(r).at("params").at("id"), "7");
  std::string route;
  r = router_.dispatch({"POST", "/api/v1/tasks/3/cancel", "", ""}, &route);
  EXPECT_EQ(json_of(r).at("tag"), "cancel");
  EXPECT_EQ(route, "/api/tasks/{id}/cancel");  // one route, one metrics label
  // The handler sees the prefix the request came by (for Location headers).
  Router base_router;
  base_router.add("GET", "/api/b", doc("b"), [](const ApiRequest& q) {
    return ApiResponse::json(200, {{"base", q.base}});
  });
  EXPECT_EQ(json_of(base_router.dispatch({"GET", "/api/v1/b", "", ""})).at("base"), "/api/v1");
  EXPECT_EQ(json_of(base_router.dispatch({"GET", "/api/b", "", ""})).at("base"), "/api");
  // Errors name the path as sent.
  r = get("/api/v1/nothing");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(json_of(r).at("instance"), "/api/v1/nothing");
  EXPECT_EQ(get("/api/v1").status, 404);
  EXPECT_EQ(get("/api/v1x/tasks").status, 404);
  EXPECT_EQ(get("/api/v2/tasks").status, 404);
  EXPECT_EQ(unversioned_api_path("/api/v1/tasks"), "/api/tasks");
  EXPECT_FALSE(unversioned_api_path("/api/tasks"));
  EXPECT_FALSE(unversioned_api_path("/api/v10/tasks"));
}

TEST_F(RouterTest, HandlerErrorsBecomeProblems) {
  ApiResponse r = get("/api/missing/9");
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(json_of(r).at("detail"), "no thing 9");
  EXPECT_EQ(json_of(r).at("type"), kProblemNotFound);
  EXPECT_FALSE(json_of(r).contains("field"));
  router_.add("GET", "/api/field", doc("f"),
              [](const ApiRequest&) -> ApiResponse { throw ApiError(400, "must be > 0", "a.b[2].c"); });
  r = get("/api/field");
  EXPECT_EQ(json_of(r).at("field"), "a.b[2].c");
  EXPECT_EQ(json_of(r).at("detail"), "must be > 0");
  r = get("/api/fail");
  EXPECT_EQ(r.status, 500);
  EXPECT_EQ(r.content_type, "application/problem+json");
  EXPECT_EQ(json_of(r).at("detail").get<std::string>().find("boom"),
            std::string::npos);  // internals stay in the log
}

TEST(Router, AddRejectsMalformedRoutes) {
  Router r;
  const auto h = reply("x");
  EXPECT_THROW(r.add("get", "/api/a", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "api/a", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "/api/a/", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "/api//a", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "/api/{}", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "/api/{1d}", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "/api/x{id}", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "/api/{id}/{id}", {}, h), std::invalid_argument);
  EXPECT_THROW(r.add("GET", "/api/a", {}, Handler{}), std::invalid_argument);
  r.add("GET", "/api/a", {}, h);
  EXPECT_THROW(r.add("GET", "/api/a", {}, h), std::invalid_argument);
  EXPECT_NO_THROW(r.add("POST", "/api/a", {}, h));
}

TEST_F(RouterTest, OpenApiListsEveryRoute) {
  const auto doc = router_.openapi("cocarry", "9.9");
  EXPECT_EQ(doc.at("openapi"), "3.0.3");
  EXPECT_EQ(doc.at("info").at("version"), "9.9");
  std::size_t operations = 0;
  for (const auto& [path, ops] : doc.at("paths").items()) operations += ops.size();
  EXPECT_EQ(operations, router_.routes().size());
  const auto& create = doc.at("paths").at("/api/tasks").at("post");
  EXPECT_EQ(create.at("summary"), "create");
  EXPECT_TRUE(create.at("responses").contains("201"));
  EXPECT_TRUE(create.contains("requestBody"));
  const auto& cancel = doc.at("paths").at("/api/tasks/{id}/cancel").at("post");
  ASSERT_EQ(cancel.at("parameters").size(), 1u);
  EXPECT_EQ(cancel.at("parameters")[0].at("name"), "id");
  EXPECT_EQ(cancel.at("parameters")[0].at("in"), "path");
  EXPECT_TRUE(doc.at("paths").at("/api/tasks").at("get").at("responses").contains("200"));
  const auto& list = doc.at("paths").at("/api/tasks").at("get");
  ASSERT_EQ(list.at("parameters").size(), 1u);
  EXPECT_EQ(list.at("parameters")[0].at("name"), "state");
  EXPECT_EQ(list.at("parameters")[0].at("in"), "query");
}

TEST(RouterOpenApi, CarriesSchemasOperationIdsAndProblemTypes) {
  Router r;
  r.add_schema("Thing", {{"type", "object"}, {"required", {"id"}}});
  EXPECT_THROW(r.add_schema("Thing", {}), std::invalid_argument);
  r.add("POST", "/api/things/{id}/poke",
        {"poke",
         {{201, "poked"}, {409, "busy"}},
         BodyKind::kJson,
         {},
         {{"type", "object"}},
         {{201, schema_ref("Thing")}}},
        reply("poke"));
  r.add("GET", "/api/things/{id}/image.png",
        {"image", {{200, "png"}}, BodyKind::kNone, {}, nullptr, {{200, schema_ref("Png")}}, "image/png"},
        reply("png"));
  const auto doc = r.openapi("t", "1");
  const auto& op = doc.at("paths").at("/api/things/{id}/poke").at("post");
  EXPECT_EQ(op.at("operationId"), "post_things_id_poke");
  EXPECT_EQ(op.at("requestBody").at("content").at("application/json").at("schema"),
            nlohmann::json({{"type", "object"}}));
  EXPECT_EQ(op.at("responses").at("201").at("content").at("application/json").at("schema").at("$ref"),
            "#/components/schemas/Thing");
  // A documented error without a schema of its own is a Problem.
  EXPECT_EQ(op.at("responses").at("409").at("content").at("application/problem+json").at("schema").at("$ref"),
            "#/components/schemas/Problem");
  EXPECT_TRUE(doc.at("paths")
                  .at("/api/things/{id}/image.png")
                  .at("get")
                  .at("responses")
                  .at("200")
                  .at("content")
                  .contains("image/png"));
  EXPECT_EQ(doc.at("components").at("schemas").at("Thing").at("required"), nlohmann::json({"id"}));
  const auto& types = doc.at("x-problem-types");
  ASSERT_EQ(types.size(), problem_types().size());
  EXPECT_EQ(doc.at("components").at("schemas").at("Problem").at("properties").at("type").at("enum").size(),
            types.size());
}

TEST(JsonMediaType, Recognises) {
  EXPECT_TRUE(is_json_media_type("application/json"));
  EXPECT_TRUE(is_json_media_type("Application/JSON ; charset=utf-8"));
  EXPECT_TRUE(is_json_media_type("application/problem+json"));
  EXPECT_FALSE(is_json_media_type("text/json"));
  EXPECT_FALSE(is_json_media_type("application/json5"));
  EXPECT_FALSE(is_json_media_type(""));
}

}  // namespace
