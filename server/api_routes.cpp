#include "server/api_routes.hpp"

#include "core/version.hpp"
#include "server/hub.hpp"
#include "server/router.hpp"

namespace cocarry::server {

void add_core_routes(Router& router, const Hub& hub, std::chrono::steady_clock::time_point started) {
  const nlohmann::json string = {{"type", "string"}}, number = {{"type", "number"}},
                       count = {{"type", "integer"}, {"minimum", 0}};
  router.add_schema("Health",
                    {{"type", "object"},
                     {"required", {"status", "version", "uptime_s", "ws_clients", "ws_dropped_messages"}},
                     {"properties",
                      {{"status", {{"type", "string"}, {"enum", {"ok"}}}},
                       {"version", string},
                       {"uptime_s", number},
                       {"ws_clients", count},
                       {"ws_dropped_messages", count}}}});
  router.add_schema("Version", {{"type", "object"},
                                {"required", {"name", "version"}},
                                {"properties", {{"name", string}, {"version", string}}}});
  router.add_schema("OpenApi", {{"type", "object"},
                                {"required", {"openapi", "info", "paths", "components"}},
                                {"properties", {{"openapi", string}}}});
  router.add("GET", "/api/health",
             {"Liveness: status, version, uptime and WebSocket client count",
              {{200, "the server is up"}},
              BodyKind::kNone,
              {},
              nullptr,
              {{200, schema_ref("Health")}}},
             [started, &hub](const ApiRequest&) {
               const double uptime_s =
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
               return ApiResponse::json(200, {{"status", "ok"},
                                              {"version", kVersion},
                                              {"uptime_s", uptime_s},
                                              {"ws_clients", hub.client_count()},
                                              {"ws_dropped_messages", hub.dropped_messages()}});
             });
  router.add("GET", "/api/version",
             {"Program name and version",
              {{200, "the version"}},
              BodyKind::kNone,
              {},
              nullptr,
              {{200, schema_ref("Version")}}},
             [](const ApiRequest&) {
               return ApiResponse::json(200, {{"name", "cocarry"}, {"version", kVersion}});
             });
  // Reads the router when called, so routes registered after this one are listed too.
  router.add(
      "GET", "/api/openapi.json",
      {"This API as an OpenAPI 3.0 document",
       {{200, "the OpenAPI document"}},
       BodyKind::kNone,
       {},
       nullptr,
       {{200, schema_ref("OpenApi")}}},
      [&router](const ApiRequest&) { return ApiResponse::json(200, router.openapi("cocarry", kVersion)); });
  router.add("POST", "/api/echo",
             {"Returns the JSON request body unchanged (checks a client's JSON round trip)",
              {{200, "the request body"}},
              BodyKind::kJson,
              {},
              {{"description", "any JSON value"}},
              {{200, {{"description", "the request body"}}}}},
             [](const ApiRequest& request) { return ApiResponse::json(200, request.body); });
}

}  // namespace cocarry::server
