// Sweeps end to end, and the submit/fetch edges they share: the `chute`
// binary against a real chuted (a real SQLite store, real HDF5 results).
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "core/chute_builder.h"
#include "core/lammps_data.h"
#include "jobs/job_spec_json.h"
#include "common/sha256.h"
#include "tests/chuted_harness.h"
#include "tests/test_files.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

ProcessResult chute_here(std::vector<std::string> args, double timeout = 240) {
  args.insert(args.begin(), CHUTE_BIN);
  return run_process(args, timeout);
}

int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

v1::ListJobsResponse all_jobs(Chuted& d, const std::string& sweep_id = "") {
  v1::ListJobsRequest req;
  req.set_sweep_id(sweep_id);
  v1::ListJobsResponse resp;
  auto ctx = deadline_context();
  EXPECT_TRUE(d.stub().ListJobs(ctx.get(), req, &resp).ok());
  return resp;
}

struct FileId {
  ino_t inode = 0;
  std::int64_t mtime_ns = 0;
  bool operator==(const FileId&) const = default;
};
FileId file_id(const fs::path& p) {
  struct stat st {};
  EXPECT_EQ(::stat(p.c_str(), &st), 0) << p;
  return {st.st_ino, static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

const std::vector<std::string> kGrid = {"--set", "angle_deg=22,24", "--set", "contact.kn_mg_per_d=1e5,2e5",
                                        "--set", "geometry.seed=1..2"};

std::vector<std::string> grid_names() {
  std::vector<std::string> names;
  for (const char* a : {"22", "24"})
    for (const char* kn : {"1e5", "2e5"})
      for (const char* seed : {"1", "2"})
        names.push_back(std::string("quick-angle_deg=") + a + "-kn_mg_per_d=" + kn + "-seed=" + seed);
  return names;
}

// A 2x2 grid with 2 replicas: one sweep id, then every command by that id,
// and a fetch that, interrupted, resumes with only what is missing.
TEST(ChuteSweeps, AGridWithReplicasIsOneSweepThatEveryCommandTakes) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "2"});
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  std::vector<std::string> args = {"sweep", spec.string()};
  args.insert(args.end(), kGrid.begin(), kGrid.end());
  auto r = chute(d.address(), args);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 9u) << r.out;
  const std::string sweep = lines[0];
  ASSERT_EQ(sweep.rfind("sw-", 0), 0u) << sweep;

  // Every job belongs to it, in point order, named for its point.
  const auto listed = all_jobs(d, sweep);
  ASSERT_EQ(listed.jobs_size(), 8);
  const auto names = grid_names();
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(listed.jobs(i).id(), lines[static_cast<std::size_t>(i) + 1]);
    EXPECT_EQ(listed.jobs(i).sweep_id(), sweep);
    EXPECT_EQ(listed.jobs(i).name(), names[static_cast<std::size_t>(i)]);
  }
  const auto spec4 = get_job(d.stub(), lines[4]).spec();  // 22, 2e5, seed 2
  EXPECT_EQ(spec4.angle_deg(), 22.0);
  EXPECT_EQ(spec4.contact().kn_mg_per_d(), 2e5);
  EXPECT_EQ(spec4.geometry().seed(), 2u);

  // watch by sweep id: ends when all have, one line per job.
  r = chute(d.address(), {"watch", sweep});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  for (const auto& n : names) EXPECT_NE(r.err.find(n), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("8 jobs: 8 done, 0 running, 0 queued, 0 failed, 0 cancelled"), std::string::npos) << r.err;

  r = chute(d.address(), {"status", sweep});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(count_of(r.out, "SUCCEEDED"), 8) << r.out;
  EXPECT_NE(r.out.find("angle_deg=22,24 x contact.kn_mg_per_d=1e5,2e5 x geometry.seed=1..2"), std::string::npos)
      << r.out;
  EXPECT_EQ(lines_of(r.out).back(), "8 jobs: 8 done, 0 running, 0 queued, 0 failed, 0 cancelled") << r.out;

  r = chute(d.address(), {"ls", "--sweep", sweep});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  // The daemon's load and the column header, then a line a job.
  EXPECT_EQ(lines_of(r.out).size(), 2u + 8u) << r.out;
  EXPECT_EQ(count_of(r.out, "SUCCEEDED"), 8) << r.out;
  r = chute(d.address(), {"ls", "--sweeps"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find(sweep), std::string::npos) << r.out;

  // fetch: DIR/<job-name>/ with every file the daemon holds.
  const fs::path study = dir / "study";
  r = chute(d.address(), {"fetch", sweep, "--into", study.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  for (int i = 0; i < 8; ++i) {
    const fs::path got = study / names[static_cast<std::size_t>(i)];
    for (const char* f : {"spec.json", "results.h5", "events.jsonl", "final_state.h5"})
      EXPECT_EQ(chute::sha256_file(got / f).sha256_hex,
                chute::sha256_file(dir / "data" / "jobs" / listed.jobs(i).id() / f).sha256_hex)
          << got / f;
  }
  // Interrupted: one results.h5 corrupted, one events.jsonl gone, the rest
  // as it was. The rerun asks only for those two jobs and rewrites only
  // the two files.
  const fs::path hit = study / names[1], lost = study / names[6];
  std::map<fs::path, FileId> before;
  for (const auto& n : names)
    for (const char* f : {"spec.json", "results.h5", "events.jsonl", "final_state.h5"})
      before[study / n / f] = file_id(study / n / f);
  {
    std::fstream f(hit / "results.h5", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
  }
  fs::remove(lost / "events.jsonl");
  r = chute(d.address(), {"fetch", sweep, "--into", study.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(count_of(r.err, "up to date"), 6) << r.err;
  EXPECT_NE(r.err.find(hit.string() + ": 4 files, 1 written, 3 already there"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(lost.string() + ": 4 files, 1 written, 3 already there"), std::string::npos) << r.err;
  for (const auto& [path, id] : before) {
    const bool rewritten = path == hit / "results.h5" || path == lost / "events.jsonl";
    if (!rewritten) {
      EXPECT_EQ(file_id(path), id) << path << " was written again";
    }
  }
  EXPECT_EQ(chute::sha256_file(hit / "results.h5").sha256_hex,
            chute::sha256_file(dir / "data" / "jobs" / listed.jobs(1).id() / "results.h5").sha256_hex);
  EXPECT_TRUE(fs::exists(lost / "events.jsonl"));

  // The sweep outlives a restart of the daemon.
  EXPECT_EQ(d.terminate().exit_status, 0);
  Chuted again(dir / "data");
  r = chute(again.address(), {"status", sweep});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(count_of(r.out, "SUCCEEDED"), 8) << r.out;
}

TEST(ChuteSweeps, CancelBySweepIdEndsEveryUnfinishedJob) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "1"});
  const auto spec = write_spec(dir / "slow.json", slow_spec());
  auto r = chute(d.address(), {"sweep", spec.string(), "--set", "geometry.seed=1..3"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto ids = lines_of(r.out);
  ASSERT_EQ(ids.size(), 4u);
  const std::string sweep = ids[0];
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), ids[1]).state() == v1::Job::RUNNING; }));
  // The two waiting behind it show their places, as in ls and status.
  r = chute(d.address(), {"status", sweep});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("#1 in queue"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("#2 in queue"), std::string::npos) << r.out;
  r = chute(d.address(), {"cancel", sweep});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  for (std::size_t i = 1; i < ids.size(); ++i) EXPECT_EQ(wait_terminal(d.stub(), ids[i]).state(), v1::Job::CANCELLED);
  r = chute(d.address(), {"status", sweep});
  EXPECT_EQ(lines_of(r.out).back(), "3 jobs: 0 done, 0 running, 0 queued, 0 failed, 3 cancelled") << r.out;
  // Nothing to fetch: said so, exit 1.
  r = chute(d.address(), {"fetch", sweep, "--into", (dir / "none").string()});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("3 of 3 jobs of sweep " + sweep + " not fetched"), std::string::npos) << r.err;
}

// One bad point refuses the whole sweep, before any job exists: in the
// client (exit 2, naming the file, the point and the field) and, for a
// client that does not check, in the daemon.
TEST(ChuteSweeps, ABadPointSubmitsNothing) {
  TempDir dir;
  Chuted d(dir / "data");
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  auto r = chute(d.address(), {"sweep", spec.string(), "--set", "angle_deg=22,24", "--set",
                               "contact.restitution=0.5,1.5"});
  EXPECT_EQ(r.exit_status, 2) << r.err;
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find(spec.string() + ": point 2 of 4 (angle_deg=22, contact.restitution=1.5)"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("contact.restitution"), std::string::npos) << r.err;
  r = chute(d.address(), {"sweep", spec.string(), "--set", "contact.kn_per_d=1e5"});
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find("contact.kn_per_d: no such spec field"), std::string::npos) << r.err;
  // A list of points: the CSV file is named.
  std::ofstream(dir / "points.csv") << "angle_deg,run.sample_tau\n22,0.01\n24,-1\n";
  r = chute(d.address(), {"sweep", spec.string(), "--points", (dir / "points.csv").string()});
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find((dir / "points.csv").string() + ": point 2 of 2 (angle_deg=24, run.sample_tau=-1)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("run.sample_tau"), std::string::npos) << r.err;

  // The daemon's own check, straight through the RPC.
  v1::CreateSweepRequest req;
  req.set_request_id("bad-sweep");
  *req.mutable_base_spec() = quick_spec();
  auto& axis = *req.add_axes();
  axis.set_field("contact.restitution");
  axis.add_values("0.5");
  axis.add_values("1.5");
  v1::Sweep sweep;
  auto ctx = deadline_context();
  const auto status = d.stub().CreateSweep(ctx.get(), req, &sweep);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("point 2 of 2 (contact.restitution=1.5): spec.contact.restitution"),
            std::string::npos)
      << status.error_message();
  EXPECT_EQ(all_jobs(d).jobs_size(), 0);
  v1::ListSweepsResponse sweeps;
  auto ctx2 = deadline_context();
  ASSERT_TRUE(d.stub().ListSweeps(ctx2.get(), v1::ListSweepsRequest(), &sweeps).ok());
  EXPECT_EQ(sweeps.sweeps_size(), 0);
}

TEST(ChuteSweeps, PointsFromACsvFile) {
  TempDir dir;
  Chuted d(dir / "data");
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  std::ofstream(dir / "points.csv") << "# two systems\nangle_deg,contact.kn_mg_per_d\n22,1e5\n25,3e5\n";
  auto r = chute(d.address(), {"sweep", spec.string(), "--points", (dir / "points.csv").string(), "--wait"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto ids = lines_of(r.out);
  ASSERT_EQ(ids.size(), 3u);
  EXPECT_EQ(get_job(d.stub(), ids[2]).name(), "quick-angle_deg=25-kn_mg_per_d=3e5");
  EXPECT_EQ(get_job(d.stub(), ids[2]).spec().contact().kn_mg_per_d(), 3e5);
}

// chute run SPEC --set ... --out DIR: the same points, one after another,
// in the layout `chute fetch SWEEP --into DIR` writes; run again, it skips
// what is done.
TEST(ChuteSweeps, TheLocalSweepWritesTheSameLayout) {
  TempDir dir;
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  std::vector<std::string> args = {"run", spec.string(), "--out", (dir / "here").string()};
  args.insert(args.end(), kGrid.begin(), kGrid.end());
  auto r = chute_here(args);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  std::set<std::string> dirs;
  for (const auto& e : fs::directory_iterator(dir / "here")) dirs.insert(e.path().filename().string());
  const auto names = grid_names();
  EXPECT_EQ(dirs, std::set<std::string>(names.begin(), names.end()));
  for (const auto& n : names) {
    EXPECT_TRUE(fs::exists(dir / "here" / n / "results.h5")) << n;
    EXPECT_FALSE(fs::exists(dir / "here" / n / "checkpoint.h5")) << n;
    const auto stored = job::parse_job_spec_json(
        [&] { std::ifstream in(dir / "here" / n / "spec.json"); return std::string(std::istreambuf_iterator<char>(in), {}); }());
    EXPECT_EQ(stored.name(), n);
  }
  const auto id = file_id(dir / "here" / names[3] / "results.h5");
  // One point lost its results: only it runs again.
  fs::remove(dir / "here" / names[5] / "results.h5");
  r = chute_here(args);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(count_of(r.err, "done already, skipped"), 7) << r.err;
  EXPECT_EQ(file_id(dir / "here" / names[3] / "results.h5"), id);
  EXPECT_TRUE(fs::exists(dir / "here" / names[5] / "results.h5"));

  // And the daemon's sweep of the same grid fetches into the same names.
  Chuted d(dir / "data", {"--workers", "2"});
  args = {"sweep", spec.string(), "--wait"};
  args.insert(args.end(), kGrid.begin(), kGrid.end());
  r = chute(d.address(), args);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  r = chute(d.address(), {"fetch", lines_of(r.out).at(0), "--into", (dir / "there").string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  for (const auto& n : names) EXPECT_TRUE(fs::exists(dir / "there" / n / "results.h5")) << n;

  // A bad point runs nothing.
  r = chute_here({"run", spec.string(), "--out", (dir / "bad").string(), "--set", "contact.restitution=0.5,1.5"});
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find("point 2 of 2 (contact.restitution=1.5)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

// chute submit A B with B bad submits neither; DIR, '-' and unbounded
// files are read as `chute run` reads them.
TEST(ChuteSweeps, SubmitIsAllOrNone) {
  TempDir dir;
  Chuted d(dir / "data");
  const auto a = write_spec(dir / "a.json", quick_spec());
  auto bad = quick_spec();
  bad.mutable_contact()->set_restitution(1.5);
  const auto b = write_spec(dir / "b.json", bad);
  auto r = chute(d.address(), {"submit", a.string(), b.string()});
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find(b.string() + ": spec.contact.restitution"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("none of the 2 jobs was submitted"), std::string::npos) << r.err;
  EXPECT_EQ(all_jobs(d).jobs_size(), 0);

  // A file that does not parse is found before anything is sent.
  std::ofstream(dir / "c.json") << "{\"angle_deg\": ";
  r = chute(d.address(), {"submit", a.string(), (dir / "c.json").string()});
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find((dir / "c.json").string() + ":"), std::string::npos) << r.err;
  EXPECT_EQ(all_jobs(d).jobs_size(), 0);

  // Unbounded input: one line, at once, nothing read whole.
  r = chute(d.address(), {"submit", "/dev/zero"}, 30);
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find("/dev/zero: more than 1 MiB"), std::string::npos) << r.err;
  r = chute_here({"run", "/dev/zero", "--out", (dir / "z").string()}, 30);
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find("more than 1 MiB"), std::string::npos) << r.err;

  // Good ones: both, in one call.
  r = chute(d.address(), {"submit", a.string(), a.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), 2u);
  // A directory: every *.json in it, in name order.
  fs::create_directories(dir / "specs");
  write_spec(dir / "specs" / "2.json", quick_spec());
  write_spec(dir / "specs" / "1.json", tiny_spec());
  std::ofstream(dir / "specs" / "notes.txt") << "not a spec";
  r = chute(d.address(), {"submit", (dir / "specs").string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ASSERT_EQ(lines_of(r.out).size(), 2u);
  EXPECT_EQ(get_job(d.stub(), lines_of(r.out)[1]).name(), "quick");
  fs::create_directories(dir / "empty");
  r = chute(d.address(), {"submit", (dir / "empty").string()});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("no *.json spec in it"), std::string::npos) << r.err;
  // Standard input.
  r = run_process({"/bin/sh", "-c", std::string(CHUTE_BIN) + " submit - --server " + d.address() + " < " + a.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), 1u);
  EXPECT_EQ(all_jobs(d).jobs_size(), 5);
}

// The LAMMPS data file a spec starts from is read by `chute` (relative to
// the spec's directory, bounded) to be uploaded with the job, never left
// for the daemon to open.
TEST(ChuteSweeps, TheInitialStateIsReadByTheClient) {
  TempDir dir;
  Chuted d(dir / "data");
  auto spec = quick_spec();
  spec.mutable_geometry()->set_initial_state_lammps_data("state.data");
  const auto path = write_spec(dir / "s.json", spec);
  for (const char* command : {"submit", "sweep"}) {
    std::vector<std::string> args = {command, path.string()};
    if (std::string(command) == "sweep") args.insert(args.end(), {"--set", "angle_deg=22,24"});
    auto r = chute(d.address(), args);
    EXPECT_EQ(r.exit_status, 2) << r.err;
    EXPECT_NE(r.err.find(path.string() + ": geometry.initial_state_lammps_data " + (dir / "state.data").string() +
                         ": cannot read"),
              std::string::npos)
        << r.err;
  }
  std::ofstream(dir / "state.data").close();
  fs::resize_file(dir / "state.data", 65u << 20);  // sparse: read as zeros
  const auto r = chute(d.address(), {"submit", path.string()});
  EXPECT_EQ(r.exit_status, 2) << r.err;
  EXPECT_NE(r.err.find("more than 64 MiB"), std::string::npos) << r.err;
  EXPECT_EQ(all_jobs(d).jobs_size(), 0);
}

// Submitted and swept from another directory, a spec that starts from a
// LAMMPS data file next to it: the file goes with the jobs (one upload for
// the whole sweep), each job's directory holds it, and the jobs run.
TEST(ChuteSweeps, ASpecFromADataFileIsUploadedBySubmitAndSweep) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "2"});
  fs::create_directories(dir / "piles");
  ChuteGeometry g;
  g.base_length = 6.0;
  g.base_width = 5.0;
  g.flowing_particles = 150;
  const ChuteState state = build_chute(g);
  write_lammps_data((dir / "piles" / "start.data").string(), state.box, state.particles);
  auto spec = quick_spec();
  spec.mutable_geometry()->Clear();
  spec.mutable_geometry()->set_initial_state_lammps_data("start.data");
  spec.mutable_run()->set_sample_tau(0.05);
  write_spec(dir / "piles" / "s.json", spec);
  const std::string cd = "cd " + dir.path().string() + " && " + CHUTE_BIN;
  auto r = run_process({"/bin/sh", "-c", cd + " sweep piles/s.json --set geometry.seed=1..2 --wait --server " +
                                             d.address()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  auto ids = lines_of(r.out);
  ASSERT_EQ(ids.size(), 3u);
  r = run_process({"/bin/sh", "-c", cd + " submit piles/s.json --wait --server " + d.address()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ids.push_back(lines_of(r.out).at(0));
  for (std::size_t i = 1; i < ids.size(); ++i) {
    const fs::path stored = dir / "data" / "jobs" / ids[i] / "initial_state.data";
    ASSERT_TRUE(fs::exists(stored)) << ids[i];
    EXPECT_EQ(chute::sha256_file(stored).sha256_hex, chute::sha256_file(dir / "piles" / "start.data").sha256_hex);
    EXPECT_EQ(get_job(d.stub(), ids[i]).state(), v1::Job::SUCCEEDED);
  }
}

// Names nobody would pick for a directory: 250 characters, 90 CJK ones.
TEST(ChuteSweeps, LongAndCjkNamesFetch) {
  TempDir dir;
  Chuted d(dir / "data");
  std::string cjk;
  for (int i = 0; i < 90; ++i) cjk += "\xe9\x9b\xaa";  // 雪
  for (const std::string& name : {std::string(250, 'n'), cjk, std::string("a/../b\x1b[2Jc")}) {
    auto spec = quick_spec();
    spec.set_name(name);
    auto r = chute(d.address(), {"submit", write_spec(dir / "s.json", spec).string(), "--wait"});
    ASSERT_EQ(r.exit_status, 0) << r.err;
    const std::string id = lines_of(r.out).at(0);
    r = run_process({"/bin/sh", "-c", "cd " + dir.path().string() + " && " + CHUTE_BIN + " fetch " + id +
                                          " --server " + d.address()});
    ASSERT_EQ(r.exit_status, 0) << r.err;
    const fs::path got = dir / lines_of(r.out).at(0);
    EXPECT_TRUE(fs::exists(got / "results.h5")) << got;
    EXPECT_EQ(got.parent_path(), dir / "results");
    EXPECT_LT(got.filename().string().size(), 128u) << got;
    // --into: exactly there.
    r = chute(d.address(), {"fetch", id, "--into", (dir / ("exact-" + id)).string()});
    ASSERT_EQ(r.exit_status, 0) << r.err;
    EXPECT_TRUE(fs::exists(dir / ("exact-" + id) / "results.h5"));
  }
  bool found = false;
  for (const auto& e : fs::directory_iterator(dir / "results"))
    found |= e.path().filename().string().rfind(cjk.substr(0, 30), 0) == 0;
  EXPECT_TRUE(found) << "the CJK name is kept readable";
}

// A store written by the first chuted (no priority, fetch, removal,
// cancel or sweep columns, no sweeps table) opens with its jobs and takes
// sweeps.
TEST(ChuteSweeps, AStoreFromBeforeSweepsIsMigrated) {
  TempDir dir;
  fs::create_directories(dir / "data" / "jobs" / "jold0000001");
  const std::string spec_json = job::job_spec_to_json(quick_spec());
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir / "data" / "jobs.db").c_str(), &db), SQLITE_OK);
    const std::string sql =
        "CREATE TABLE jobs (id TEXT PRIMARY KEY, request_id TEXT NOT NULL UNIQUE, owner TEXT NOT NULL,"
        " name TEXT NOT NULL, spec_json TEXT NOT NULL, state INTEGER NOT NULL,"
        " reason TEXT NOT NULL DEFAULT '', create_ms INTEGER NOT NULL,"
        " start_ms INTEGER NOT NULL DEFAULT 0, end_ms INTEGER NOT NULL DEFAULT 0, live BLOB);"
        "CREATE INDEX jobs_state ON jobs(state);"
        "INSERT INTO jobs (id, request_id, owner, name, spec_json, state, reason, create_ms, end_ms)"
        " VALUES ('jold0000001', 'old-request', 'nobody', 'old', '" + spec_json + "', 4, 'it failed', 1000, 2000);";
    char* err = nullptr;
    ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
    sqlite3_close(db);
  }
  Chuted d(dir / "data");
  const auto old = get_job(d.stub(), "jold0000001");
  EXPECT_EQ(old.name(), "old");
  EXPECT_EQ(old.state(), v1::Job::FAILED);
  EXPECT_EQ(old.sweep_id(), "");
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  auto r = chute(d.address(), {"sweep", spec.string(), "--set", "angle_deg=22,24", "--wait"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::string sweep = lines_of(r.out).at(0);
  EXPECT_EQ(all_jobs(d, sweep).jobs_size(), 2);
  EXPECT_EQ(all_jobs(d).jobs_size(), 3);
}

}  // namespace
}  // namespace chute
