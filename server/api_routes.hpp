#pragma once

#include <chrono>

namespace cocarry::server {

class Router;
class Hub;

/// Registers the server's own routes: GET /api/health, GET /api/version,
/// GET /api/openapi.json (describing every route registered on router, including
/// ones added later) and POST /api/echo. started is the server's start time (uptime).
void add_core_routes(Router& router, const Hub& hub, std::chrono::steady_clock::time_point started);

}  // namespace cocarry::server
