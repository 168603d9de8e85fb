#pragma once

#include "server/cli.hpp"

namespace cocarry::cli {

/// `cocarry serve`: runs the server until SIGINT or SIGTERM. Returns the exit code.
int run_serve(const ServeOptions& options);

}  // namespace cocarry::cli
