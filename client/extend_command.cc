// chute extend ID --sample-tau T: a SUCCEEDED job on the daemon samples T
// tau more from its exact final state (ExtendJob); it queues again and its
// results then equal those of a job that had asked for the whole sampling.
#include <charconv>
#include <cmath>
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/usage_error.h"

namespace chute::cli {

namespace {

// The ID and T out of what the remote flags left.
struct ExtendArgs {
  std::string id;
  double sample_tau = 0.0;
};

ExtendArgs parse_extend_args(const std::vector<std::string>& rest) {
  ExtendArgs a;
  bool have_tau = false;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    std::string value;
    if (rest[i] == "--sample-tau") {
      if (i + 1 >= rest.size()) throw UsageError("--sample-tau needs a value");
      value = rest[++i];
    } else if (rest[i].starts_with("--sample-tau=")) {
      value = rest[i].substr(13);
    } else if (rest[i].starts_with("-")) {
      throw UsageError("unknown option " + rest[i] + " (see chute extend --help)");
    } else if (a.id.empty()) {
      a.id = rest[i];
      continue;
    } else {
      throw UsageError("extend: one job id only");
    }
    const char* end = value.data() + value.size();
    const auto [ptr, ec] = std::from_chars(value.data(), end, a.sample_tau);
    if (ec != std::errc() || ptr != end || !std::isfinite(a.sample_tau) || !(a.sample_tau > 0.0))
      throw UsageError("--sample-tau " + value + ": expected a time in tau > 0");
    have_tau = true;
  }
  if (a.id.empty()) throw UsageError("extend: no job id given");
  if (!have_tau) throw UsageError("extend " + a.id + ": needs --sample-tau T (tau of sampling to add)");
  return a;
}

const char* const kUsage =
    "usage: chute extend ID --sample-tau T [REMOTE FLAGS]\n"
    "A SUCCEEDED job samples T tau more from its exact final state, adding to its\n"
    "statistics: it queues again, and its results then equal those of a job whose\n"
    "run.sample_tau had been T longer (as chute run --extend does locally).\n";

}  // namespace

int extend_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  ExtendArgs ea;
  const auto parsed = parse_remote_command(args, kUsage, ro, [&] {
    if (!ro.help) ea = parse_extend_args(ro.rest);
  });
  if (parsed) return *parsed;
  Remote remote(ro);
  v1::ExtendJobRequest req;
  req.set_job_id(ea.id);
  req.set_sample_tau(ea.sample_tau);
  v1::Job job;
  auto ctx = remote.context();
  const auto status = remote.stub().ExtendJob(ctx.get(), req, &job);
  if (!status.ok()) return remote.fail(status, "extend " + ea.id);
  if (ro.json) std::printf("%s\n", to_json(job).c_str());
  else std::printf("%s %s\n", ea.id.c_str(), state_text(job.state()).c_str());
  return kExitOk;
}

}  // namespace chute::cli
