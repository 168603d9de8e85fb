#include "server/router.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <set>
#include <stdexcept>

#include "server/url.hpp"

namespace cocarry::server {
namespace {

std::vector<std::string_view> split_path(std::string_view path) {
  std::vector<std::string_view> parts;
  // The leading '/' yields no segment; "/a//b" yields an empty one, which never matches.
  std::size_t start = 1;
  while (start <= path.size()) {
    const auto slash = path.find('/', start);
    const auto end = slash == std::string_view::npos ? path.size() : slash;
    parts.push_back(path.substr(start, end - start));
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return parts;
}

bool is_param(std::string_view segment) {
  return segment.size() > 2 && segment.front() == '{' && segment.back() == '}';
}

bool valid_param_name(std::string_view name) {
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name.front()))) return false;
  return std::all_of(name.begin(), name.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}

}  // namespace

bool is_json_media_type(std::string_view content_type) {
  std::string type = lower(content_type.substr(0, content_type.find(';')));
  while (!type.empty() && (type.back() == ' ' || type.back() == '\t')) type.pop_back();
  while (!type.empty() && (type.front() == ' ' || type.front() == '\t')) type.erase(type.begin());
  return type == "application/json" || (type.starts_with("application/") && type.ends_with("+json"));
}

void Router::add(std::string method, std::string pattern, RouteDoc doc, Handler handler) {
  if (method.empty() ||
      !std::all_of(method.begin(), method.end(), [](char c) { return c >= 'A' && c <= 'Z'; })) {
    throw std::invalid_argument("route method must be upper-case letters, got '" + method + "'");
  }
  if (!pattern.starts_with("/") || pattern.size() < 2 || pattern.ends_with("/")) {
    throw std::invalid_argument("route pattern must start with '/' and not end with '/', got '" + pattern +
                                "'");
  }
  Route route{std::move(method), std::move(pattern), std::move(doc), std::move(handler), {}};
  std::set<std::string_view> names;
  for (std::string_view seg : split_path(route.pattern)) {
    if (seg.empty())
      throw std::invalid_argument("route pattern has an empty segment: '" + route.pattern + "'");
    const bool braces = seg.find_first_of("{}") != std::string_view::npos;
    if (braces && !(is_param(seg) && valid_param_name(seg.substr(1, seg.size() - 2)))) {
      throw std::invalid_argument("bad parameter segment '" + std::string(seg) + "' in route '" +
                                  route.pattern + "'");
    }
    if (braces && !names.insert(seg).second) {
      throw std::invalid_argument("repeated parameter '" + std::string(seg) + "' in route '" + route.pattern +
                                  "'");
    }
    route.segments.emplace_back(seg);
  }
  if (!route.handler)
    throw std::invalid_argument("route " + route.method + " " + route.pattern + " has no handler");
  for (const Route& r : routes_) {
    if (r.method == route.method && r.pattern == route.pattern) {
      throw std::invalid_argument("duplicate route " + route.method + " " + route.pattern);
    }
  }
  routes_.push_back(std::move(route));
}

Router::Match Router::match(std::string_view method, std::string_view path) const {
  Match result;
  if (!path.starts_with("/")) return result;
  const auto parts = split_path(path);
  int best_literals = -1;
  std::set<std::string> allowed;
  for (const Route& route : routes_) {
    if (route.segments.size() != parts.size()) continue;
    std::map<std::string, std::string> params;
    int literals = 0;
    bool ok = true;
    for (std::size_t i = 0; i < parts.size() && ok; ++i) {
      const std::string& seg = route.segments[i];
      if (is_param(seg)) {
        auto decoded = percent_decode(parts[i]);
        ok = !parts[i].empty() && decoded.has_value();
        if (ok) params[seg.substr(1, seg.size() - 2)] = std::move(*decoded);
      } else {
        ok = seg == parts[i];
        ++literals;
      }
    }
    if (!ok) continue;
    allowed.insert(route.method);
    if (route.method == method && literals > best_literals) {
      best_literals = literals;
      result.route = &route;
      result.params = std::move(params);
    }
  }
  result.allowed.assign(allowed.begin(), allowed.end());
  return result;
}

ApiResponse Router::dispatch(const RawRequest& request, std::string* route) const {
  const auto qmark = request.target.find('?');
  const std::string_view path = request.target.substr(0, qmark);
  const std::string_view query =
      qmark == std::string_view::npos ? std::string_view{} : request.target.substr(qmark + 1);

  Match m = match(request.method, path);
  if (route != nullptr) *route = m.route != nullptr ? m.route->pattern : "unmatched";
  if (m.route == nullptr) {
    if (m.allowed.empty()) {
      return problem_response(404, "no API route for " + std::string(path), kProblemNoRoute, path);
    }
    std::string allow;
    for (const auto& a : m.allowed) allow += (allow.empty() ? "" : ", ") + a;
    ApiResponse r = problem_response(405,
                                     "method " + std::string(request.method) + " is not allowed on " +
                                         std::string(path) + "; allowed: " + allow,
                                     kProblemMethodNotAllowed, path);
    r.headers.emplace_back("Allow", allow);
    return r;
  }

  ApiRequest api;
  api.method = std::string(request.method);
  api.path = std::string(path);
  api.params = std::move(m.params);
  auto q = parse_query(query);
  if (!q)
    return problem_response(400, "malformed percent-encoding in the query string", kProblemBadRequest, path);
  api.query = std::move(*q);
  api.accept = std::string(request.accept);

  if (m.route->doc.body == BodyKind::kJson) {
    if (!is_json_media_type(request.content_type)) {
      return problem_response(
          415, "expected Content-Type application/json, got '" + std::string(request.content_type) + "'",
          kProblemUnsupportedMediaType, path);
    }
    ClientJson parsed = parse_client_json(request.body, json_max_depth_);
    switch (parsed.error) {
      case ClientJsonError::kNone:
        break;
      case ClientJsonError::kSyntax:
        return problem_response(400, "request body is not valid JSON: " + parsed.detail,
                                kProblemMalformedJson, path);
      case ClientJsonError::kTooDeep:
        return problem_response(400, "request body is " + parsed.detail, kProblemJsonTooDeep, path);
      case ClientJsonError::kNumberRange:
        return problem_response(400, "request body has a " + parsed.detail, kProblemNumberOutOfRange, path);
    }
    api.body = std::move(parsed.value);
  }

  try {
    return m.route->handler(api);
  } catch (const ApiError& e) {
    return problem_response(e.status(), e.detail(), e.type(), path);
  } catch (const std::exception& e) {
    spdlog::error("route {} {} failed: {}", m.route->method, m.route->pattern, e.what());
    return problem_response(500, "the handler failed; see the server log", kProblemInternal, path);
  } catch (...) {
    spdlog::error("route {} {} failed with a non-standard exception", m.route->method, m.route->pattern);
    return problem_response(500, "the handler failed; see the server log", kProblemInternal, path);
  }
}

nlohmann::json Router::openapi(std::string_view title, std::string_view version) const {
  nlohmann::json paths = nlohmann::json::object();
  for (const Route& route : routes_) {
    nlohmann::json op;
    op["summary"] = route.doc.summary;
    nlohmann::json params = nlohmann::json::array();
    for (const std::string& seg : route.segments) {
      if (!is_param(seg)) continue;
      params.push_back({{"name", seg.substr(1, seg.size() - 2)},
                        {"in", "path"},
                        {"required", true},
                        {"schema", {{"type", "string"}}}});
    }
    for (const std::string& name : route.doc.query) {
      params.push_back(
          {{"name", name}, {"in", "query"}, {"required", false}, {"schema", {{"type", "string"}}}});
    }
    if (!params.empty()) op["parameters"] = params;
    if (route.doc.body == BodyKind::kJson) {
      op["requestBody"] = {{"required", true},
                           {"content", {{"application/json", {{"schema", {{"type", "object"}}}}}}}};
    }
    nlohmann::json responses = nlohmann::json::object();
    auto responses_doc = route.doc.responses;
    if (responses_doc.empty()) responses_doc[200] = "OK";
    for (const auto& [status, description] : responses_doc) {
      responses[std::to_string(status)] = {{"description", description}};
    }
    responses["default"] = {
        {"description", "an error, as RFC 9457 problem details"},
        {"content",
         {{"application/problem+json", {{"schema", {{"$ref", "#/components/schemas/Problem"}}}}}}}};
    op["responses"] = responses;
    paths[route.pattern][lower(route.method)] = op;
  }
  nlohmann::json problem = {{"type", "object"},
                            {"required", {"type", "title", "status", "detail"}},
                            {"properties",
                             {{"type", {{"type", "string"}}},
                              {"title", {{"type", "string"}}},
                              {"status", {{"type", "integer"}}},
                              {"detail", {{"type", "string"}}},
                              {"instance", {{"type", "string"}}}}}};
  return {{"openapi", "3.0.3"},
          {"info", {{"title", std::string(title)}, {"version", std::string(version)}}},
          {"paths", paths},
          {"components", {{"schemas", {{"Problem", problem}}}}}};
}

}  // namespace cocarry::server
