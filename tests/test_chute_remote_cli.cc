// The `chute` commands that talk to chuted, run as programs against a real
// daemon.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/sha256.h"
#include "core/results_file.h"
#include "jobs/job_spec_json.h"
#include "tests/chuted_harness.h"
#include "tests/same_results.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"
#include "tests/test_files.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

TEST(ChuteRemoteCli, SubmitWaitStatusLsFetch) {
  TempDir dir;
  Chuted d(dir / "data");
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  auto r = chute(d.address(), {"submit", spec.string(), "--wait"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 1u);
  const std::string id = lines[0];

  r = chute(d.address(), {"status", id});
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("SUCCEEDED"), std::string::npos) << r.out;

  r = chute(d.address(), {"ls", "--json"});
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("\"id\":\"" + id + "\""), std::string::npos) << r.out;

  // Fetch twice: the second finds the first complete. --into is the
  // job's directory itself.
  for (int i = 0; i < 2; ++i) {
    r = chute(d.address(), {"fetch", id, "--into", (dir / "results").string()});
    ASSERT_EQ(r.exit_status, 0) << r.err;
  }
  EXPECT_NE(r.err.find("up to date"), std::string::npos) << r.err;
  const fs::path got = dir / "results";
  for (const char* name : {"spec.json", "results.h5", "events.jsonl", "final_state.h5"}) {
    ASSERT_TRUE(fs::exists(got / name)) << name;
    EXPECT_EQ(chute::sha256_file(got / name).sha256_hex,
              chute::sha256_file(dir / "data" / "jobs" / id / name).sha256_hex)
        << name;
  }
  EXPECT_TRUE(fs::is_empty(got) == false);
  for (const auto& entry : fs::directory_iterator(got)) EXPECT_NE(entry.path().extension(), ".part");
}

// A job fetched to another machine goes on there as it would on the
// daemon: fetch brings its final state, and `chute run --extend` on the
// fetched directory gives, bit for bit, what ExtendJob gives the job.
TEST(ChuteRemoteCli, AFetchedJobExtendsLocallyAsTheDaemonExtendsIt) {
  TempDir dir;
  Chuted d(dir / "data");
  auto spec = settled_spec();  // it samples contacts
  spec.set_name("fetched");
  spec.mutable_run()->set_equilibrate_tau(0.5);
  spec.mutable_run()->set_sample_tau(0.5);
  spec.mutable_output()->set_dump_interval_tau(0.05);
  spec.mutable_output()->set_write_final_lammps_data(true);
  auto r = chute(d.address(), {"submit", write_spec(dir / "job.json", spec).string(), "--wait"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::string id = lines_of(r.out).at(0);
  const fs::path local = dir / "local", remote = dir / "remote";
  r = chute(d.address(), {"fetch", id, "--into", local.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ASSERT_TRUE(fs::exists(local / "final_state.h5")) << r.err;
  EXPECT_EQ(chute::sha256_file(local / "final_state.h5").sha256_hex,
            chute::sha256_file(dir / "data" / "jobs" / id / "final_state.h5").sha256_hex);

  // A directory fetched in full before fetches sent the final state (its
  // record lists no final_state.h5) is not up to date: the final state
  // alone is fetched into it.
  fs::remove(local / "final_state.h5");
  std::istringstream record(read_text(local / ".fetched"));
  std::string older, line;
  while (std::getline(record, line))
    if (!contains(line, " final_state.h5")) older += line + "\n";
  std::ofstream(local / ".fetched", std::ios::trunc) << older;
  r = chute(d.address(), {"fetch", id, "--into", local.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, " 1 written")) << r.err;
  ASSERT_TRUE(fs::exists(local / "final_state.h5"));

  // The same extension here and on the daemon.
  r = run_process({CHUTE_BIN, "run", "--extend", local.string(), "--sample-tau", "0.25"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  r = chute(d.address(), {"extend", id, "--sample-tau", "0.25"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  ASSERT_EQ(wait_terminal(d.stub(), id).state(), v1::Job::SUCCEEDED);
  r = chute(d.address(), {"fetch", id, "--into", remote.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;

  EXPECT_EQ(read_text(local / "spec.json"), read_text(remote / "spec.json"));
  // (Not EXPECT_EQ: a failure would print megabytes.)
  EXPECT_TRUE(read_text(local / "final.data") == read_text(remote / "final.data"));
  EXPECT_TRUE(read_text(local / "trajectory.lammpstrj") == read_text(remote / "trajectory.lammpstrj"));
  const RunResults a = read_results_file((remote / "results.h5").string());
  const RunResults b = read_results_file((local / "results.h5").string());
  EXPECT_GT(a.contacts.bulk.count, 0);
  expect_same_results(a, b);
  EXPECT_TRUE(same(a.rheology.omega_mid_blocks, b.rheology.omega_mid_blocks));
}

TEST(ChuteRemoteCli, SweepSubmitsTheGridWithNamedJobs) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "2"});
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  auto r = chute(d.address(), {"sweep", spec.string(), "--set", "angle_deg=22,24", "--set",
                               "contact.kn_mg_per_d=1e5,2e5", "--wait"},
                 240);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), 5u);  // the sweep's id, then its jobs'
  EXPECT_EQ(lines_of(r.out).at(0).rfind("sw-", 0), 0u) << r.out;
  r = chute(d.address(), {"ls"});
  EXPECT_NE(r.out.find("quick-angle_deg=22-kn_mg_per_d=1e5"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("quick-angle_deg=24-kn_mg_per_d=2e5"), std::string::npos) << r.out;
}

TEST(ChuteRemoteCli, WatchJsonEndsWithTheTerminalEvent) {
  TempDir dir;
  Chuted d(dir / "data");
  const auto spec = write_spec(dir / "quick.json", quick_spec());
  auto r = chute(d.address(), {"submit", spec.string()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::string id = lines_of(r.out).at(0);
  r = chute(d.address(), {"watch", id, "--json"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_GE(lines.size(), 2u);
  EXPECT_NE(lines.front().find("\"snapshot\""), std::string::npos);
  EXPECT_NE(lines.back().find("SUCCEEDED"), std::string::npos);
}

// `chute watch` outlives a daemon restart: it reconnects with after_seq and
// prints every event exactly once.
TEST(ChuteRemoteCli, WatchReconnectsAcrossADaemonRestart) {
  TempDir dir;
  const std::string address = "127.0.0.1:" + std::to_string(free_port());
  const std::vector<std::string> flags = {"--listen", address, "--progress-interval", "0.05"};
  auto daemon = std::make_unique<Chuted>(dir / "data", flags);
  v1::Job job;
  ASSERT_TRUE(submit(daemon->stub(), slow_spec(20.0), &job).ok());
  ChildProcess watcher({CHUTE_BIN, "watch", job.id(), "--json", "--server", address});
  // Restart once the watcher is well into the job (on a loaded machine the
  // watcher can take longer to connect than the job to reach seq 5).
  ASSERT_TRUE(eventually([&] { return watcher.stdout_so_far().find("\"snapshot\"") != std::string::npos; }));
  ASSERT_TRUE(eventually([&] {
    v1::GetJobRequest req;
    req.set_job_id(job.id());
    auto ctx = deadline_context();
    return daemon->stub().GetJob(ctx.get(), req, &job).ok() && job.last_seq() > 5;
  }));
  EXPECT_EQ(daemon->terminate().exit_status, 0);
  daemon = std::make_unique<Chuted>(dir / "data", flags);
  const auto r = watcher.wait(240);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  std::vector<std::int64_t> seqs;
  int snapshots = 0;
  for (const auto& line : lines_of(r.out)) {
    if (line.find("\"snapshot\"") != std::string::npos) {
      ++snapshots;
      continue;
    }
    const auto at = line.find("\"seq\":\"");
    ASSERT_NE(at, std::string::npos) << line;
    seqs.push_back(std::stoll(line.substr(at + 7)));
  }
  EXPECT_GE(snapshots, 2) << "it reconnected";
  // What the protocol promises: increasing seqs, no duplicates, and every
  // event in full except progress samples, which a watcher that fell far
  // behind (as a loaded machine can make it) may skip. A watcher that
  // connects after the end gets every event, so it is the reference.
  for (std::size_t i = 1; i < seqs.size(); ++i) ASSERT_LT(seqs[i - 1], seqs[i]);
  const auto all = watch_all(daemon->stub(), job.id());
  std::size_t at = 0;
  for (std::size_t i = 1; i < all.size(); ++i) {
    const auto& e = all[i].event();
    if (at < seqs.size() && seqs[at] == e.seq()) {
      ++at;
      continue;
    }
    EXPECT_TRUE(e.has_progress()) << "event " << e.seq() << " missing, and it is not a progress sample";
  }
  EXPECT_EQ(at, seqs.size()) << "the watcher printed events the daemon does not have";
  EXPECT_NE(lines_of(r.out).back().find("SUCCEEDED"), std::string::npos);
}

TEST(ChuteRemoteCli, BadSpecAndUnknownIdAndNoDaemonAreOneLineErrors) {
  TempDir dir;
  Chuted d(dir / "data");
  auto bad = quick_spec();
  bad.mutable_contact()->set_restitution(1.5);
  // Written by hand: the local check in `chute submit` must not be the only one.
  auto r = chute(d.address(), {"submit", write_spec(dir / "bad.json", bad).string()});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("contact.restitution"), std::string::npos) << r.err;

  r = chute(d.address(), {"status", "jnope"});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;

  r = chute("127.0.0.1:1", {"ls", "--timeout", "3"});
  EXPECT_EQ(r.exit_status, 1);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("cannot reach chuted at 127.0.0.1:1"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace chute
