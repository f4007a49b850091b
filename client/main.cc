// `chute`: the command-line front end. main only dispatches to a command.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote_commands.h"
#include "client/run_command.h"

namespace {

const char* const kUsage =
    "usage: chute COMMAND [ARGS]\n"
    "\n"
    "DEM simulation of dense granular flow down a rough inclined chute.\n"
    "\n"
    "commands:\n"
    "  run SPEC.json --out DIR [--threads N] [--force]\n"
    "                 run one job here and write DIR/spec.json, DIR/results.h5\n"
    "\n"
    "  chute COMMAND --help   help on one command\n"
    "  chute --version        the version\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace chute::cli;
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::fputs(kUsage, stderr);
    return kExitUsage;
  }
  const std::string& command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  try {
    if (command == "-h" || command == "--help" || command == "help") {
      std::fputs(kUsage, stdout);
      return kExitOk;
    }
    if (command == "--version") {
      std::printf("chute %s\n", CHUTE_VERSION);
      return kExitOk;
    }
    if (command == "run") return run_command(rest);
    if (command == "submit") return submit_command(rest);
    if (command == "sweep") return sweep_command(rest);
    if (command == "status") return status_command(rest);
    if (command == "ls") return ls_command(rest);
    if (command == "cancel") return cancel_command(rest);
    if (command == "extend") return extend_command(rest);
    if (command == "watch") return watch_command(rest);
    if (command == "fetch") return fetch_command(rest);
    print_error("unknown command '" + command + "' (see chute --help)");
    return kExitUsage;
  } catch (const std::exception& e) {
    // Commands report their own errors; this is the last line of defence.
    print_error(e.what());
    return kExitFailure;
  }
}
