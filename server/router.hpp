#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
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

/// Documentation of a route, also the source of GET /api/openapi.json. Schemas are JSON
/// Schema in OpenAPI 3.0's dialect (nullable: true for null), often {"$ref":
/// "#/components/schemas/NAME"} of one added with Router::add_schema.
struct RouteDoc {
  std::string summary;
  std::map<int, std::string> responses;  ///< status -> description; empty means {200: "OK"}
  BodyKind body = BodyKind::kNone;
  std::vector<std::string> query = {};      ///< the query parameters the route takes; others get 400
  nlohmann::json request_schema = nullptr;  ///< of a JSON body; null: any JSON
  std::map<int, nlohmann::json> response_schemas = {};       ///< status (2xx) -> schema of the answer
  std::string response_type = "application/json";            ///< media type of the 2xx answers
  std::map<std::string, nlohmann::json> query_schemas = {};  ///< name -> schema; a string if absent
};

/// {"$ref": "#/components/schemas/<name>"}
nlohmann::json schema_ref(std::string_view name);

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

  /// Routes (a path under /api/v1 as the same path under /api), refuses query parameters
  /// the route does not declare, validates the body, calls the handler; every error is
  /// problem+json (404 no route, 405 with Allow, 400 unknown query parameter (named in
  /// field), malformed query or JSON, JSON nested too deep or with a number out of a
  /// double's range, 415, 500). Never throws (but std::bad_alloc
  /// from the allocator): anything else a handler throws is logged and becomes a 500.
  /// route, when given, is set to the matched route's pattern, or "unmatched".
  ApiResponse dispatch(const RawRequest& request, std::string* route = nullptr) const;

  /// A schema the routes' docs may refer to by schema_ref(name) (components.schemas).
  /// Throws std::invalid_argument for a name given twice.
  void add_schema(std::string name, nlohmann::json schema);

  /// An OpenAPI 3.0 document listing every registered route with its parameters, schemas
  /// and the problem types (components.schemas.Problem; x-problem-types).
  nlohmann::json openapi(std::string_view title, std::string_view version) const;

  const std::vector<Route>& routes() const { return routes_; }

 private:
  std::vector<Route> routes_;
  std::map<std::string, nlohmann::json> schemas_;
  int json_max_depth_;
};

/// "/api/v1/tasks" -> "/api/tasks" (the path routes are registered under); nullopt for a
/// path without the version prefix.
std::optional<std::string> unversioned_api_path(std::string_view path);

/// True for "application/json", "application/problem+json", "application/json; charset=utf-8".
bool is_json_media_type(std::string_view content_type);

}  // namespace cocarry::server
