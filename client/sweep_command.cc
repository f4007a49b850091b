// chute sweep SPEC.json (--set FIELD=V1,V2,... ... | --points FILE.csv):
// one sweep, stored by chuted with its base spec and grid, one job per
// point, each named for its values. Every point is expanded and checked
// here first, and again by chuted, which creates all the jobs or none.
#include <cstdio>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote_commands.h"
#include "client/spec_file.h"
#include "client/submit_and_follow.h"
#include "client/sweep_view.h"
#include "client/terminal_text.h"
#include "client/usage_error.h"
#include "jobs/sweep_grid.h"

namespace chute::cli {

namespace {

const char* const kUsage =
    "usage: chute sweep SPEC.json --set FIELD=V1,V2,... [--set ...] [FLAGS] [REMOTE FLAGS]\n"
    "       chute sweep SPEC.json --points FILE.csv [FLAGS] [REMOTE FLAGS]\n"
    "Creates one sweep on chuted and prints its id (sw-...) first, then one job\n"
    "id per point. Each job is the spec with the point's values set, named\n"
    "NAME-FIELD=V-... after the spec's name and the last part of each field.\n"
    "  --set FIELD=V1,V2,...  an axis of the grid (the product of all --set, the\n"
    "                first slowest). FIELD is any single-valued spec field by its\n"
    "                path (angle_deg, contact.kn_mg_per_d, contact.model, run.sample_tau);\n"
    "                LO..HI is the integers LO to HI, for replicas: --set geometry.seed=1..4\n"
    "  --points FILE.csv  a list of points instead of a grid: the header names the\n"
    "                fields, each further row is one job ('#' lines are comments)\n"
    "  --dry-run     print the points' names and check them; submit nothing\n"
    "  --wait        wait for every job to end; exit 0 if all SUCCEEDED, else 1\n"
    "  --watch       one live line per job until all have ended (implies --wait)\n"
    "  --owner NAME  submit on behalf of NAME (admin tokens only)\n"
    "  --priority N  order within the owner's own queue, higher first (default 0)\n"
    "A sweep with one bad point (a field that does not exist, a value out of\n"
    "range) is refused whole, naming the file, the point and the field (exit 2).\n"
    "The same grid runs here with: chute run SPEC.json --set ... --out DIR.\n"
    "Then: chute status ID, chute watch ID, chute ls --sweep ID, chute cancel ID,\n"
    "chute fetch ID --into DIR (DIR/<job-name>/, resumable).\n";

}  // namespace

int sweep_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  SubmitFlags flags;
  std::string path, points_path;
  bool dry_run = false;
  job::SweepGrid grid;
  const auto parsed = parse_remote_command(args, kUsage, ro, [&] {
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      const std::string& a = ro.rest[i];
      const bool has_value = i + 1 < ro.rest.size();
      if (a == "--wait") flags.wait = true;
      else if (a == "--watch") flags.watch = true;
      else if (a == "--dry-run") dry_run = true;
      else if (a == "--owner" && has_value) flags.owner = ro.rest[++i];
      else if (a == "--priority" && has_value) flags.priority = parse_priority(ro.rest[++i]);
      else if (a == "--points" && has_value) {
        if (!points_path.empty()) throw UsageError("--points: one FILE.csv only");
        points_path = ro.rest[++i];
      } else if (a == "--set" && has_value) {
        try {
          grid.axes.push_back(job::parse_axis(ro.rest[++i]));
        } catch (const job::SweepGridError& e) {
          throw UsageError(std::string("--set ") + e.what());
        }
      } else if (a.rfind("--", 0) == 0) throw UsageError("sweep: unknown flag or missing value: " + a);
      else if (path.empty()) path = a;
      else throw UsageError("sweep: one SPEC.json only");
    }
    if (!ro.help) {
      if (path.empty()) throw UsageError("sweep: needs SPEC.json (see chute sweep --help)");
      if (grid.axes.empty() == points_path.empty())
        throw UsageError(grid.axes.empty() ? "sweep: needs --set FIELD=V1,V2,... or --points FILE.csv"
                                           : "sweep: --set and --points do not go together");
    }
  });
  if (parsed) return *parsed;
  SpecFile base;
  std::vector<job::SweepPointSpec> points;
  // The file a bad point is reported against: the CSV for a list.
  const std::string& where = points_path.empty() ? path : points_path;
  try {
    base = read_spec_file(path, true);
    grid.base = base.spec;
    if (!points_path.empty()) {
      try {
        job::parse_points_csv(read_bounded(points_path, kMaxSpecFileBytes), grid.point_fields, grid.points);
      } catch (const std::exception& e) {
        throw std::runtime_error(points_path + ": " + e.what());
      }
    }
    points = job::expand_sweep(grid);
    (void)job::filled_points(points);
  } catch (const job::SweepGridError& e) {
    print_error(where + ": " + e.what());
    return kExitUsage;
  } catch (const job::SweepPointError& e) {
    print_error(where + ": " + e.what() + "; nothing was submitted");
    return kExitUsage;
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (dry_run) {
    for (const auto& p : points) std::printf("%s\n", printable(p.name, 0).c_str());
    std::fprintf(stderr, "chute: %zu points, all valid; nothing submitted (--dry-run)\n", points.size());
    return kExitOk;
  }

  v1::CreateSweepRequest req;
  req.set_request_id(new_request_id());
  *req.mutable_base_spec() = base.spec;
  for (const auto& a : grid.axes) {
    auto& axis = *req.add_axes();
    axis.set_field(a.field);
    for (const auto& v : a.values) axis.add_values(v);
  }
  for (const auto& f : grid.point_fields) req.add_point_fields(f);
  for (const auto& row : grid.points) {
    auto& p = *req.add_points();
    for (const auto& v : row) p.add_values(v);
  }
  req.set_owner(flags.owner);
  req.set_priority(flags.priority);
  if (base.initial_state) *req.mutable_initial_state() = data_file(*base.initial_state);

  Remote remote(ro);
  v1::Sweep sweep;
  grpc::Status status;
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto ctx = remote.context(std::max(60.0, ro.timeout_seconds));
    status = remote.stub().CreateSweep(ctx.get(), req, &sweep);
    if (status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED) break;
  }
  if (!status.ok()) return remote.fail(status, "sweep " + where);
  if (ro.json) std::printf("%s\n", to_json(sweep).c_str());
  else {
    std::printf("%s\n", printable(sweep.id()).c_str());
    for (const auto& j : sweep.jobs()) std::printf("%s\n", printable(j.id()).c_str());
  }
  std::fflush(stdout);
  std::fprintf(stderr, "chute: sweep %s: %d jobs (%s)\n", printable(sweep.id()).c_str(), sweep.jobs_size(),
               sweep_grid_text(sweep).c_str());
  if (flags.watch) return sweep_watch(remote, sweep.id());
  std::vector<std::string> ids;
  for (const auto& j : sweep.jobs()) ids.push_back(j.id());
  return follow_jobs(remote, ids, flags);
}

}  // namespace chute::cli
