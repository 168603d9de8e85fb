// Placeholder entry point; the server issue replaces it with the real CLI.
#include <cstdio>
#include "core/version.hpp"
int main() { std::printf("cocarry %s\n", cocarry::kVersion); return 0; }
