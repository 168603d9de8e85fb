// The cocarry executable: wires the command line to the subcommands (server/cli.hpp).
#include <string>
#include <vector>

#include "server/cli.hpp"

int main(int argc, char** argv) {
  return cocarry::cli::run_main(std::vector<std::string>(argv + 1, argv + argc));
}
