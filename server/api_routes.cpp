#include "server/api_routes.hpp"

#include "core/version.hpp"
#include "server/hub.hpp"
#include "server/router.hpp"

namespace cocarry::server {

void add_core_routes(Router& router, const Hub& hub, std::chrono::steady_clock::time_point started) {
  router.add("GET", "/api/health",
             {"Liveness: status, version, uptime and WebSocket client count",
              {{200, "the server is up"}},
              BodyKind::kNone},
             [started, &hub](const ApiRequest&) {
               const double uptime_s =
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
               return ApiResponse::json(200, {{"status", "ok"},
                                              {"version", kVersion},
                                              {"uptime_s", uptime_s},
                                              {"ws_clients", hub.client_count()},
                                              {"ws_dropped_messages", hub.dropped_messages()}});
             });
  router.add("GET", "/api/version", {"Program name and version", {{200, "the version"}}, BodyKind::kNone},
             [](const ApiRequest&) {
               return ApiResponse::json(200, {{"name", "cocarry"}, {"version", kVersion}});
             });
  // Reads the router when called, so routes registered after this one are listed too.
  router.add(
      "GET", "/api/openapi.json",
      {"This API as an OpenAPI 3.0 document", {{200, "the OpenAPI document"}}, BodyKind::kNone},
      [&router](const ApiRequest&) { return ApiResponse::json(200, router.openapi("cocarry", kVersion)); });
  router.add("POST", "/api/echo",
             {"Returns the JSON request body unchanged (checks a client's JSON round trip)",
              {{200, "the request body"}},
              BodyKind::kJson},
             [](const ApiRequest& request) { return ApiResponse::json(200, request.body); });
}

}  // namespace cocarry::server
