// chute submit SPEC.json... [--wait] [--watch] [--owner NAME] [--priority N]
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote_commands.h"
#include "client/run_options.h"
#include "client/submit_jobs.h"

namespace chute::cli {

namespace {
const char* const kUsage =
    "usage: chute submit SPEC.json... [--wait] [--watch] [--owner NAME] [--priority N] [REMOTE FLAGS]\n"
    "Submits each spec to chuted and prints one job id per line.\n"
    "  --wait   wait for the jobs to end; exit 0 if all SUCCEEDED, else 1\n"
    "  --watch  show each job live until it ends (implies --wait)\n"
    "  --owner  submit on behalf of NAME (admin tokens only; default: you, the\n"
    "           user chuted knows your token as)\n"
    "  --priority N  order within the owner's own queue, higher first (default 0)\n";
}

int submit_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  SubmitFlags flags;
  std::vector<std::string> paths;
  try {
    ro = parse_remote_options(args);
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      const std::string& a = ro.rest[i];
      if (a == "--wait") flags.wait = true;
      else if (a == "--watch") flags.watch = true;
      else if (a == "--owner" && i + 1 < ro.rest.size()) flags.owner = ro.rest[++i];
      else if (a == "--priority" && i + 1 < ro.rest.size()) flags.priority = parse_priority(ro.rest[++i]);
      else if (a.rfind("--", 0) == 0) throw UsageError("submit: unknown flag " + a);
      else paths.push_back(a);
    }
    if (!ro.help && paths.empty()) throw UsageError("submit: no SPEC.json given");
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (ro.help) {
    std::fputs(kUsage, stdout);
    std::fputs(kRemoteFlagsUsage, stdout);
    return kExitOk;
  }
  std::vector<v1::JobSpec> specs;
  try {
    for (const auto& p : paths) specs.push_back(read_spec_file(p));
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitUsage;
  }
  Remote remote(ro);
  return submit_and_follow(remote, specs, flags);
}

}  // namespace chute::cli
