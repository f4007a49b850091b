// `chute`: the command-line front end. main only dispatches to a command.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote_commands.h"
#include "client/report_command.h"
#include "client/run_command.h"
#include "client/terminal_text.h"

namespace {

using Command = int (*)(const std::vector<std::string>&);

// Every command, in the order `chute --help` lists them: the one list a new
// command is added to (its name, what it does, its function).
struct CommandEntry {
  const char* name;
  const char* summary;
  Command run;
};
const CommandEntry kCommands[] = {
    {"run", "run one job here: chute run SPEC.json --out DIR", chute::cli::run_command},
    {"submit", "send jobs to chuted: chute submit SPEC.json... [--wait | --watch]", chute::cli::submit_command},
    {"sweep", "submit a grid of jobs varying spec fields: chute sweep SPEC.json --set F=A,B", chute::cli::sweep_command},
    {"status", "a job's state, queue place, progress and statistics (no ID: how busy chuted is)",
     chute::cli::status_command},
    {"ls", "your jobs, with how busy chuted is", chute::cli::ls_command},
    {"watch", "follow one job live until it ends", chute::cli::watch_command},
    {"cancel", "cancel queued or running jobs", chute::cli::cancel_command},
    {"extend", "sample a finished job on for longer: chute extend ID --sample-tau T", chute::cli::extend_command},
    {"fetch", "download a finished job's files", chute::cli::fetch_command},
    {"report", "the paper's figures, summary.csv and index.html from result directories",
     chute::cli::report_command},
};

void print_usage(std::FILE* out) {
  std::fputs("usage: chute COMMAND [ARGS]\n"
             "\n"
             "DEM simulation of dense granular flow down a rough inclined chute: run a job\n"
             "here, or send jobs to the chuted daemon and follow them.\n"
             "\n"
             "commands:\n",
             out);
  for (const auto& c : kCommands) std::fprintf(out, "  %-8s %s\n", c.name, c.summary);
  std::fputs("\n"
             "  chute help COMMAND     help on one command (as chute COMMAND --help)\n"
             "  chute --version        the version\n",
             out);
}

const CommandEntry* find_command(const std::string& name) {
  for (const auto& c : kCommands)
    if (name == c.name) return &c;
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace chute::cli;
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    print_usage(stderr);
    return kExitUsage;
  }
  const std::string& command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  try {
    if (command == "-h" || command == "--help") {
      print_usage(stdout);
      return kExitOk;
    }
    if (command == "help") {
      if (rest.empty()) {
        print_usage(stdout);
        return kExitOk;
      }
      const CommandEntry* c = find_command(rest[0]);
      if (!c || rest.size() > 1) {
        print_error(!c ? "help: unknown command '" + printable(rest[0]) + "' (see chute --help)"
                       : "help: expected one command");
        return kExitUsage;
      }
      return c->run({"--help"});
    }
    if (command == "--version") {
      std::printf("chute %s\n", CHUTE_VERSION);
      return kExitOk;
    }
    if (const CommandEntry* c = find_command(command)) return c->run(rest);
    print_error("unknown command '" + printable(command) + "' (see chute --help)");
    return kExitUsage;
  } catch (const std::exception& e) {
    // Commands report their own errors; this is the last line of defence.
    print_error(e.what());
    return kExitFailure;
  }
}
