#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "server/api.hpp"
#include "server/client_json.hpp"

namespace cocarry::server {

enum class BodyKind {
  kNone,  ///< any body is ignored
  kJson,  ///< Content-Type must be application/json (or */*+json) and the body valid JSON
};

/// Documentation of a route, also the source of GET /api/openapi.json.
struct RouteDoc {
  std::string summary;
  std::map<int, std::string> responses;  ///< status -> description; empty means {200: "OK"}
  BodyKind body = BodyKind::kNone;
  std::vector<std::string> query = {};  ///< names of the query parameters the route reads
};

/// Handlers run on a network thread: they must return quickly (no long computations,
/// no waiting for the robot loop) and may throw ApiError.
using Handler = std::function<ApiResponse(const ApiRequest&)>;

struct Route {
  std::string method;
  std::string pattern;  ///< "/api/tasks/{id}/cancel"
  RouteDoc doc;
  Handler handler;
  std::vector<std::string> segments;  ///< pattern split at '/', "{id}" kept as is
};

/// The request as it came off the wire, before routing.
struct RawRequest {
  std::string_view method;
  std::string_view target;  ///< path plus optional "?query"
  std::string_view content_type;
  std::string_view body;
  std::string_view accept = {};  ///< the Accept header field (routes that offer CSV read it)
};

/// Maps method + path pattern to handlers. Register every route before the server
/// starts; afterwards the router is only read (from several threads).
class Router {
 public:
  /// json_max_depth bounds the nesting of JSON bodies (deeper ones get 400).
  explicit Router(int json_max_depth = kDefaultJsonMaxDepth) : json_max_depth_(json_max_depth) {}

  /// Throws std::invalid_argument for a malformed pattern or a duplicate method+pattern.
  void add(std::string method, std::string pattern, RouteDoc doc, Handler handler);

  struct Match {
    const Route* route = nullptr;               ///< null when nothing matched method+path
    std::map<std::string, std::string> params;  ///< decoded "{param}" values
    std::vector<std::string> allowed;           ///< methods of routes matching the path alone
  };
  /// path excludes the query. A literal segment beats a parameter when both match.
  Match match(std::string_view method, std::string_view path) const;

  /// Routes, validates the body, calls the handler; every error is problem+json
  /// (404 no route, 405 with Allow, 400 malformed query or JSON, JSON nested too deep or
  /// with a number out of a double's range, 415, 500). Never throws (but std::bad_alloc
  /// from the allocator): anything else a handler throws is logged and becomes a 500.
  /// route, when given, is set to the matched route's pattern, or "unmatched".
  ApiResponse dispatch(const RawRequest& request, std::string* route = nullptr) const;

  /// An OpenAPI 3.0 document listing every registered route.
  nlohmann::json openapi(std::string_view title, std::string_view version) const;

  const std::vector<Route>& routes() const { return routes_; }

 private:
  std::vector<Route> routes_;
  int json_max_depth_;
};

/// True for "application/json", "application/problem+json", "application/json; charset=utf-8".
bool is_json_media_type(std::string_view content_type);

}  // namespace cocarry::server
