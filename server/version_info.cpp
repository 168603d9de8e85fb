#include "core/version.hpp"
// Placeholder translation unit until the server sources land.
namespace cocarry { const char* server_version() { return kVersion; } }
