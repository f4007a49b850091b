#include "client/run_options.h"

#include <charconv>
#include <limits>
#include <string>

namespace chute::cli {

const char* const kRunUsage =
    "usage: chute run SPEC.json --out DIR [--threads N] [--force]\n"
    "                 [--checkpoint-wall-minutes M]\n"
    "       chute run SPEC.json (--set FIELD=V1,V2,... ... | --points FILE.csv) --out DIR\n"
    "                 [--threads N] [--force] [--checkpoint-wall-minutes M]\n"
    "       chute run --resume DIR [--checkpoint-wall-minutes M]\n"
    "       chute run --extend DIR --sample-tau T [--checkpoint-wall-minutes M]\n"
    "\n"
    "Runs the chute job described by SPEC.json and writes DIR/spec.json (the\n"
    "spec with every default and derived value filled in) and DIR/results.h5.\n"
    "The spec is validated before DIR is created.\n"
    "\n"
    "  --out DIR     results directory; created if missing, must be empty\n"
    "  --threads N   worker threads, overriding run.threads (N >= 1)\n"
    "  --force       reuse a DIR that holds an earlier run's results,\n"
    "                replacing them (refused if DIR holds anything else)\n"
    "  --resume DIR  continue the stopped run in DIR from DIR/checkpoint.h5,\n"
    "                exactly as if it had never stopped\n"
    "  --extend DIR  sample the finished run in DIR for --sample-tau T more\n"
    "                (tau), from its exact final state DIR/final_state.h5,\n"
    "                adding to its statistics: the results are those of a run\n"
    "                whose run.sample_tau had been that much longer\n"
    "  --checkpoint-wall-minutes M\n"
    "                write DIR/checkpoint.h5 every M minutes of wall time\n"
    "                (default 15; 0: never), so that a crash or a kill loses\n"
    "                at most that much; it does not change the results\n"
    "  --set FIELD=V1,V2,...  run a sweep here: the grid of every --set (as\n"
    "                `chute sweep`; LO..HI for replicas), one point after another,\n"
    "                each in DIR/<job-name>/ with its spec.json and results.h5;\n"
    "                every point is checked first. Run again, the same command\n"
    "                skips finished points and resumes a stopped one\n"
    "  --points FILE.csv  the sweep's points as a list (header: field paths)\n"
    "  -h, --help    this text\n"
    "\n"
    "Ctrl-C (SIGINT) or SIGTERM stops the run after the current step; the\n"
    "results so far are written with interrupted = 1, with DIR/checkpoint.h5 to\n"
    "resume from, and the exit status is 130. run.checkpoint_interval_tau\n"
    "also writes checkpoints while the run goes on. A finished run removes\n"
    "its checkpoint and keeps its final state in DIR/final_state.h5.\n";

namespace {

// FLAG's value TEXT, a whole T in [lo, hi], or a UsageError saying what
// was expected.
template <class T>
T parse_value(const char* flag, const std::string& text, T lo, T hi, const char* expected) {
  T value{};
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !(value >= lo) || !(value <= hi))
    throw UsageError(std::string(flag) + " " + text + ": expected " + expected);
  return value;
}

}  // namespace

RunOptions parse_run_options(const std::vector<std::string>& args) {
  RunOptions opt;
  bool have_out = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    // Both "--out DIR" and "--out=DIR".
    auto value_of = [&](const std::string& flag) -> std::optional<std::string> {
      if (arg == flag) {
        if (i + 1 >= args.size()) throw UsageError(flag + " needs a value");
        return args[++i];
      }
      if (arg.starts_with(flag + "=")) return arg.substr(flag.size() + 1);
      return std::nullopt;
    };
    if (arg == "-h" || arg == "--help") {
      opt.help = true;
    } else if (arg == "--force") {
      opt.force = true;
    } else if (auto out = value_of("--out")) {
      if (out->empty()) throw UsageError("--out needs a directory");
      opt.out_dir = *out;
      have_out = true;
    } else if (auto resume = value_of("--resume")) {
      if (resume->empty()) throw UsageError("--resume needs a directory");
      opt.resume_dir = *resume;
    } else if (auto extend = value_of("--extend")) {
      if (extend->empty()) throw UsageError("--extend needs a directory");
      opt.extend_dir = *extend;
    } else if (auto more = value_of("--sample-tau")) {
      opt.extend_sample_tau = parse_value("--sample-tau", *more, std::numeric_limits<double>::min(),
                                          std::numeric_limits<double>::max(), "a time in tau > 0");
    } else if (auto minutes = value_of("--checkpoint-wall-minutes")) {
      opt.checkpoint_wall_minutes = parse_value("--checkpoint-wall-minutes", *minutes, 0.0, 1e9, "a number of minutes >= 0");
    } else if (auto set = value_of("--set")) {
      opt.sets.push_back(*set);
    } else if (auto points = value_of("--points")) {
      if (points->empty() || !opt.points_path.empty()) throw UsageError("--points needs one FILE.csv");
      opt.points_path = *points;
    } else if (auto threads = value_of("--threads")) {
      opt.threads = parse_value("--threads", *threads, 1, std::numeric_limits<int>::max(), "an integer >= 1");
    } else if (arg.starts_with("-") && arg != "-") {
      throw UsageError("unknown option " + arg + " (see chute run --help)");
    } else if (opt.spec_path.empty()) {
      opt.spec_path = arg;
    } else {
      throw UsageError("unexpected argument " + arg + " (one SPEC.json only)");
    }
  }
  if (opt.help) return opt;
  if (!opt.extend_dir.empty() || opt.extend_sample_tau) {
    if (opt.extend_dir.empty()) throw UsageError("--sample-tau goes with --extend DIR");
    if (!opt.extend_sample_tau) throw UsageError("--extend DIR needs --sample-tau T (tau of sampling to add)");
    // As for --resume: the thread count is the finished run's.
    if (!opt.spec_path.empty() || have_out || opt.threads || opt.force || !opt.resume_dir.empty())
      throw UsageError("--extend DIR takes no SPEC.json, --out, --threads, --force or --resume");
    return opt;
  }
  if (!opt.resume_dir.empty()) {
    // The spec, the directory and the thread count are the stopped run's:
    // another thread count would sum forces in another order.
    if (!opt.spec_path.empty() || have_out || opt.threads || opt.force || !opt.sets.empty() ||
        !opt.points_path.empty())
      throw UsageError("--resume DIR takes no SPEC.json, --out, --threads, --force, --set or --points");
    return opt;
  }
  if (opt.spec_path.empty()) throw UsageError("missing SPEC.json (usage: chute run SPEC.json --out DIR)");
  if (!have_out) throw UsageError("missing --out DIR (usage: chute run SPEC.json --out DIR)");
  if (!opt.sets.empty() && !opt.points_path.empty()) throw UsageError("--set and --points do not go together");
  return opt;
}

}  // namespace chute::cli
