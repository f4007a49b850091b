// chute submit SPEC.json|DIR|-... [--wait] [--watch] [--owner NAME] [--priority N]
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote_commands.h"
#include "client/spec_file.h"
#include "client/submit_and_follow.h"
#include "client/usage_error.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {
const char* const kUsage =
    "usage: chute submit SPEC... [--wait] [--watch] [--owner NAME] [--priority N] [REMOTE FLAGS]\n"
    "Submits the specs to chuted, all or none, and prints one job id per line.\n"
    "SPEC is a spec file, '-' (standard input, once), or a directory: every\n"
    "*.json directly in it, in name order. Every spec is read and checked by\n"
    "chuted before any job is made; one bad spec submits nothing and names its\n"
    "file (exit 2). A spec file may be at most 1 MiB; a\n"
    "geometry.initial_state_lammps_data file (relative to the spec's directory)\n"
    "is read here, at most 64 MiB, and sent with the job with its SHA-256.\n"
    "  --wait   wait for the jobs to end; exit 0 if all SUCCEEDED, else 1\n"
    "  --watch  show each job live until it ends (implies --wait)\n"
    "  --owner  submit on behalf of NAME (admin tokens only; default: you, the\n"
    "           user chuted knows your token as)\n"
    "  --priority N  order within the owner's own queue, higher first (default 0)\n";

// The spec files an argument names. Throws std::runtime_error.
std::vector<std::string> spec_paths(const std::string& arg) {
  std::error_code ec;
  if (arg == "-" || !fs::is_directory(arg, ec)) return {arg};
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(arg))
    if (entry.path().extension() == ".json" && !entry.is_directory()) out.push_back(entry.path().string());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw std::runtime_error(arg + ": a directory with no *.json spec in it");
  return out;
}
}  // namespace

int submit_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  SubmitFlags flags;
  std::vector<std::string> args_paths;
  const auto parsed = parse_remote_command(args, kUsage, ro, [&] {
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      const std::string& a = ro.rest[i];
      if (a == "--wait") flags.wait = true;
      else if (a == "--watch") flags.watch = true;
      else if (a == "--owner" && i + 1 < ro.rest.size()) flags.owner = ro.rest[++i];
      else if (a == "--priority" && i + 1 < ro.rest.size()) flags.priority = parse_priority(ro.rest[++i]);
      else if (a.rfind("--", 0) == 0) throw UsageError("submit: unknown flag " + a);
      else args_paths.push_back(a);
    }
    if (!ro.help && args_paths.empty()) throw UsageError("submit: no SPEC.json given");
    if (std::count(args_paths.begin(), args_paths.end(), "-") > 1)
      throw UsageError("submit: '-' (standard input) given twice");
  });
  if (parsed) return *parsed;
  // Every file read and parsed before anything is sent; every bad one
  // reported, each on its line.
  std::vector<SpecFile> specs;
  bool bad = false;
  for (const auto& arg : args_paths) {
    try {
      for (const auto& p : spec_paths(arg)) {
        try {
          specs.push_back(read_spec_file(p, true));
        } catch (const std::exception& e) {
          print_error(e.what());
          bad = true;
        }
      }
    } catch (const std::exception& e) {
      print_error(e.what());
      bad = true;
    }
  }
  if (bad) {
    if (specs.size() > 0) std::fprintf(stderr, "chute: nothing was submitted\n");
    return kExitUsage;
  }
  Remote remote(ro);
  return submit_and_follow(remote, specs, flags);
}

}  // namespace chute::cli
