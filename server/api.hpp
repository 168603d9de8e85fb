#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace cocarry::server {

/// A request as a route handler sees it: path parameters are percent-decoded, the
/// body is already parsed when the route declares a JSON body.
struct ApiRequest {
  std::string method;                         ///< "GET", "POST", ...
  std::string path;                           ///< as sent, without the query ("/api/tasks/7")
  std::string base = "/api";                  ///< the prefix it came by: "/api" or "/api/v1"
  std::map<std::string, std::string> params;  ///< "{id}" segments of the route pattern
  std::map<std::string, std::string> query;   ///< decoded query parameters
  nlohmann::json body;                        ///< parsed JSON body (null when the route takes none)
  std::string accept;                         ///< the Accept header field, as sent ("" if none)
};

/// The versioned prefix of every API route; "/api/..." is kept as its alias.
inline constexpr std::string_view kApiV1Prefix = "/api/v1";

/// What a handler returns; the HTTP layer adds Content-Length, Server and keep-alive.
struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  ///< extra header fields

  static ApiResponse json(int status, const nlohmann::json& value);
};

/// Thrown by a handler to answer with a problem+json response instead of a result. The
/// problem's type follows from the status (problem_type); field, when given, is the full
/// JSON path of the offending value ("parcours.obstacles[2].radius") or the name of the
/// offending query parameter.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string detail, std::string field = {})
      : std::runtime_error(detail), status_(status), detail_(std::move(detail)), field_(std::move(field)) {}
  int status() const { return status_; }
  const std::string& detail() const { return detail_; }
  const std::string& field() const { return field_; }

 private:
  int status_;
  std::string detail_;
  std::string field_;
};

/// The API's problem types (RFC 9457 "type", relative URI references): one per status, so a
/// client can switch on either. Documented in the OpenAPI document and the README.
inline constexpr std::string_view kProblemValidation = "/problems/validation";                        // 400
inline constexpr std::string_view kProblemUnauthorized = "/problems/unauthorized";                    // 401
inline constexpr std::string_view kProblemForbidden = "/problems/forbidden";                          // 403
inline constexpr std::string_view kProblemNotFound = "/problems/not-found";                           // 404
inline constexpr std::string_view kProblemMethodNotAllowed = "/problems/method-not-allowed";          // 405
inline constexpr std::string_view kProblemConflict = "/problems/conflict";                            // 409
inline constexpr std::string_view kProblemPayloadTooLarge = "/problems/payload-too-large";            // 413
inline constexpr std::string_view kProblemUnsupportedMediaType = "/problems/unsupported-media-type";  // 415
inline constexpr std::string_view kProblemUpgradeRequired = "/problems/upgrade-required";             // 426
inline constexpr std::string_view kProblemTooManyRequests = "/problems/too-many-requests";            // 429
inline constexpr std::string_view kProblemHeadersTooLarge = "/problems/headers-too-large";            // 431
inline constexpr std::string_view kProblemInternal = "/problems/internal";                            // 500
inline constexpr std::string_view kProblemUnavailable = "/problems/unavailable";                      // 503
inline constexpr std::string_view kProblemInsufficientStorage = "/problems/insufficient-storage";     // 507

struct ProblemTypeDoc {
  int status;
  std::string_view type;
  std::string_view meaning;
};
/// Every problem type with its status and what it means (the OpenAPI document lists them).
const std::vector<ProblemTypeDoc>& problem_types();

/// The type of a problem with this status; an unlisted 4xx is "about:blank", an unlisted 5xx
/// kProblemInternal.
std::string_view problem_type(int status);

/// The standard reason phrase ("Not Found"), or "Unknown" for an unlisted status.
std::string_view status_reason(int status);

/// An RFC 9457 problem object: type (problem_type(status)), title (the reason phrase),
/// status, detail and, when not empty, instance and field.
nlohmann::json problem_json(int status, std::string_view detail, std::string_view instance = {},
                            std::string_view field = {});

/// problem_json() as a response with Content-Type application/problem+json.
ApiResponse problem_response(int status, std::string_view detail, std::string_view instance = {},
                             std::string_view field = {});

}  // namespace cocarry::server
