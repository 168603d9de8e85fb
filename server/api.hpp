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
  std::map<std::string, std::string> params;  ///< "{id}" segments of the route pattern
  std::map<std::string, std::string> query;   ///< decoded query parameters
  nlohmann::json body;                        ///< parsed JSON body (null when the route takes none)
  std::string accept;                         ///< the Accept header field, as sent ("" if none)
};

/// What a handler returns; the HTTP layer adds Content-Length, Server and keep-alive.
struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  ///< extra header fields

  static ApiResponse json(int status, const nlohmann::json& value);
};

/// Thrown by a handler to answer with a problem+json response instead of a result.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string detail, std::string type = {})
      : std::runtime_error(detail), status_(status), detail_(std::move(detail)), type_(std::move(type)) {}
  int status() const { return status_; }
  const std::string& detail() const { return detail_; }
  const std::string& type() const { return type_; }

 private:
  int status_;
  std::string detail_;
  std::string type_;
};

/// Problem types (RFC 9457 "type", relative URI references). Each names one cause.
inline constexpr std::string_view kProblemNoRoute = "/problems/no-route";
inline constexpr std::string_view kProblemNotFound = "/problems/not-found";
inline constexpr std::string_view kProblemMethodNotAllowed = "/problems/method-not-allowed";
inline constexpr std::string_view kProblemBadRequest = "/problems/bad-request";
inline constexpr std::string_view kProblemMalformedJson = "/problems/malformed-json";
inline constexpr std::string_view kProblemJsonTooDeep = "/problems/json-too-deep";
inline constexpr std::string_view kProblemNumberOutOfRange = "/problems/number-out-of-range";
inline constexpr std::string_view kProblemUnsupportedMediaType = "/problems/unsupported-media-type";
inline constexpr std::string_view kProblemBodyTooLarge = "/problems/body-too-large";
inline constexpr std::string_view kProblemHeadersTooLarge = "/problems/headers-too-large";
inline constexpr std::string_view kProblemUpgradeRequired = "/problems/upgrade-required";
inline constexpr std::string_view kProblemTooManyRequests = "/problems/too-many-requests";
inline constexpr std::string_view kProblemUnauthorized = "/problems/unauthorized";
inline constexpr std::string_view kProblemForbidden = "/problems/forbidden";
inline constexpr std::string_view kProblemInsufficientStorage = "/problems/insufficient-storage";
inline constexpr std::string_view kProblemBusy = "/problems/busy";
inline constexpr std::string_view kProblemInternal = "/problems/internal-error";

/// The standard reason phrase ("Not Found"), or "Unknown" for an unlisted status.
std::string_view status_reason(int status);

/// An RFC 9457 problem object: type, title (the reason phrase), status, detail and,
/// when not empty, instance. An empty type selects one from the status.
nlohmann::json problem_json(int status, std::string_view detail, std::string_view type = {},
                            std::string_view instance = {});

/// problem_json() as a response with Content-Type application/problem+json.
ApiResponse problem_response(int status, std::string_view detail, std::string_view type = {},
                             std::string_view instance = {});

}  // namespace cocarry::server
