// What the `chute` CLI shows of what chuted sends, run as programs against
// a real daemon: daemon-supplied text escaped and cut everywhere (ls,
// status, watch, the error line), the queue position (owners taking turns)
// and ETA of queued jobs, how busy the server is (GetServerStatus, for
// every user), submit time and duration in ls, watch's header following
// the state to the end and a lost connection, --state in any case, and the
// help of both programs.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>

#include "jobs/job_spec_json.h"
#include "tests/chuted_harness.h"
#include "tests/test_files.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

// No byte a terminal acts on: C0 controls other than the newlines that end
// lines, DEL, and ESC above all.
void expect_inert(const std::string& text, const std::string& what) {
  for (unsigned char c : text)
    if ((c < 0x20 && c != '\n') || c == 0x7f) {
      ADD_FAILURE() << what << " holds control byte " << static_cast<int>(c);
      return;
    }
}

std::size_t longest_line(const std::string& text) {
  std::size_t n = 0;
  for (const auto& l : lines_of(text)) n = std::max(n, l.size());
  return n;
}

void cancel(v1::ChuteService::Stub& stub, const std::string& id) { ASSERT_TRUE(cancel_job(stub, id).ok()) << id; }

// A job named to clear the screen, move the cursor and start a line of its
// own, as long as chuted accepts (1024 bytes), shows escaped and cut in ls,
// status and watch; an id of 3 kB holding ESC that the daemon echoes in
// its NOT_FOUND message gives one short, inert error line.
TEST(ChuteViewCli, DaemonTextIsEscapedAndCutInLsStatusWatchAndErrors) {
  TempDir dir;
  Chuted d(dir / "data");
  auto spec = quick_spec();
  const std::string evil = "\x1b[2J\x1b[H\x1b]0;owned\x07line1\nline2\r" + std::string(990, 'x');
  spec.set_name(evil);
  v1::Job job;
  const auto submitted = submit(d.stub(), spec, &job);
  ASSERT_TRUE(submitted.ok()) << submitted.error_code() << " " << submitted.error_message();
  ASSERT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);

  auto r = chute(d.address(), {"ls"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  expect_inert(r.out, "ls");
  EXPECT_NE(r.out.find("\\x1b[2J\\x1b[H"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("line1\\nline2\\r"), std::string::npos) << r.out;
  EXPECT_EQ(lines_of(r.out).size(), 3u) << r.out;  // server line, titles, the job
  EXPECT_LT(longest_line(r.out), 400u);

  r = chute(d.address(), {"status", job.id()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  expect_inert(r.out, "status");
  EXPECT_NE(r.out.find("\\x1b]0;owned\\x07"), std::string::npos) << r.out;
  EXPECT_EQ(count_of(r.out, "line2"), 1u);
  EXPECT_EQ(r.out.find("\nline2"), std::string::npos);
  EXPECT_LT(longest_line(r.out), 400u);

  r = chute(d.address(), {"watch", job.id()});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  expect_inert(r.err, "watch");
  EXPECT_NE(r.err.find("\\x1b[2J"), std::string::npos) << r.err;
  EXPECT_LT(longest_line(r.err), 400u);

  const std::string bad_id = "j\x1b[2J" + std::string(3000, 'y');
  r = chute(d.address(), {"status", bad_id});
  EXPECT_EQ(r.exit_status, 1);
  expect_inert(r.err, "the error line");
  ASSERT_EQ(lines_of(r.err).size(), 1u);
  EXPECT_LT(r.err.size(), 4200u);
  EXPECT_NE(r.err.find("more bytes"), std::string::npos) << r.err.substr(0, 300);
}

// One worker, bob's job running; alice then bob queue jobs. Owners take
// turns, so the positions interleave them (bob was served last: alice
// first), each with an ETA that grows along the queue once the running
// job's rate is measured; the jobs then start in exactly that order.
TEST(ChuteViewCli, QueuedJobsShowTheirPlaceInTheOwnersTurnsAndAnEta) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "1", "--progress-interval", "0.1"});
  v1::Job running;
  ASSERT_TRUE(submit_as(d.stub(), slow_spec(), "bob", &running).ok());
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), running.id()).live().progress().steps_per_second() > 0; }));
  std::vector<v1::Job> a(3), b(2);
  for (auto& j : b) ASSERT_TRUE(submit_as(d.stub(), quick_spec(), "bob", &j).ok());
  for (auto& j : a) ASSERT_TRUE(submit_as(d.stub(), quick_spec(), "alice", &j).ok());
  // bob's turn was last: alice, bob, alice, bob, alice.
  const std::vector<std::string> expected = {a[0].id(), b[0].id(), a[1].id(), b[1].id(), a[2].id()};

  auto r = chute(d.address(), {"ls", "--json"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  double last_eta = 0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const v1::Job j = get_job(d.stub(), expected[i]);
    EXPECT_EQ(j.queue_position(), static_cast<int>(i + 1)) << "job " << i;
    EXPECT_GT(j.eta_seconds(), last_eta) << "job " << i;
    last_eta = j.eta_seconds();
    const std::string id_field = "\"id\":\"" + expected[i] + "\"";
    const auto at = r.out.find(id_field);
    ASSERT_NE(at, std::string::npos) << r.out;
    const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
    EXPECT_NE(line.find("\"queue_position\":" + std::to_string(i + 1)), std::string::npos) << line;
  }
  r = chute(d.address(), {"ls"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto at = r.out.find(expected[i]);
    ASSERT_NE(at, std::string::npos);
    const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
    EXPECT_TRUE(std::regex_search(line, std::regex("QUEUED +#" + std::to_string(i + 1) + " in ~[0-9]+:[0-9]{2}")))
        << line;
  }
  EXPECT_NE(lines_of(r.out).at(0).find("1 worker, 1 running, 5 queued (alice 0 running 3 queued; bob 1 running 2 queued)"),
            std::string::npos)
      << r.out;
  r = chute(d.address(), {"status", a[1].id()});
  EXPECT_NE(r.out.find("queue: position 3, starts in about "), std::string::npos) << r.out;
  ChildProcess watcher({CHUTE_BIN, "watch", a[1].id(), "--server", d.address()});
  ASSERT_TRUE(eventually([&] { return watcher.stderr_so_far().find('\n') != std::string::npos; }));
  EXPECT_NE(lines_of(watcher.stderr_so_far()).at(0).find("QUEUED  #3 in the queue, starts in ~"), std::string::npos)
      << watcher.stderr_so_far();

  // The forecast was the real order.
  cancel(d.stub(), running.id());
  std::vector<v1::Job> ended;
  for (const auto& id : expected) ended.push_back(wait_terminal(d.stub(), id));
  std::stable_sort(ended.begin(), ended.end(), [](const v1::Job& x, const v1::Job& y) {
    return x.start_time_unix_ms() < y.start_time_unix_ms();
  });
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(ended[i].id(), expected[i]) << "started " << i;
  const auto w = watcher.wait(120);
  EXPECT_EQ(w.exit_status, 0) << w.err;
  // The header follows the state to the end.
  EXPECT_NE(lines_of(w.err).back().find("): SUCCEEDED"), std::string::npos) << w.err;

  // Finished jobs: no queue place, no ETA, a duration in ls.
  r = chute(d.address(), {"status", running.id()});
  EXPECT_NE(r.out.find("state: CANCELLED"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("ETA"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("queue:"), std::string::npos) << r.out;
  r = chute(d.address(), {"ls"});
  const auto at = r.out.find(a[0].id());
  ASSERT_NE(at, std::string::npos);
  const std::string line = r.out.substr(at, r.out.find('\n', at) - at);
  EXPECT_TRUE(std::regex_search(line, std::regex("SUCCEEDED +- +[0-9]{4}-[0-9]{2}-[0-9]{2} [0-9]{2}:[0-9]{2} +[0-9]+:[0-9]{2} +quick")))
      << line;
  EXPECT_EQ(get_job(d.stub(), a[0].id()).queue_position(), 0);
}

// chute watch of a queued job follows its place as the jobs before it go.
TEST(ChuteViewCli, WatchFollowsTheQueuePlace) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "1"});
  v1::Job running, first, second;
  ASSERT_TRUE(submit(d.stub(), slow_spec(), &running).ok());
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &first).ok());
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &second).ok());
  ASSERT_TRUE(eventually([&] { return get_job(d.stub(), second.id()).queue_position() == 2; }));
  ChildProcess watcher({CHUTE_BIN, "watch", second.id(), "--server", d.address()});
  ASSERT_TRUE(eventually([&] { return watcher.stderr_so_far().find("#2 in the queue") != std::string::npos; }))
      << watcher.stderr_so_far();
  cancel(d.stub(), first.id());
  EXPECT_TRUE(eventually([&] { return watcher.stderr_so_far().find("\nqueue: #1") != std::string::npos; }, 20))
      << watcher.stderr_so_far();
  cancel(d.stub(), second.id());
  cancel(d.stub(), running.id());
  const auto r = watcher.wait(60);
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(lines_of(r.err).back().find("): CANCELLED (cancelled while queued)"), std::string::npos) << r.err;
}

// Any user, not only an admin, sees how busy the daemon is (jobs running
// and queued, per owner); without a token, nobody.
TEST(ChuteViewCli, EveryUserSeesHowBusyTheServerIs) {
  TempDir dir;
  const TestUser alice{"alice", "user", "alice-3be1c07a"};
  const TestUser bob{"bob", "user", "bob-a7d26f10"};
  const TestUser boss{"boss", "admin", "boss-51c0ffee"};
  Chuted d(dir / "data", {"--workers", "1"}, with_tokens({alice, bob, boss}));
  auto as_admin = d.stub_for(boss.token);
  v1::Job job;
  ASSERT_TRUE(submit_as(*as_admin, slow_spec(), "alice", &job).ok());
  ASSERT_TRUE(submit_as(*as_admin, quick_spec(), "alice", &job).ok());
  ASSERT_TRUE(eventually([&] { return get_job(*as_admin, job.id()).queue_position() == 1; }));

  auto r = chute(d.address(), {"status", "--token", bob.token});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(r.out, std::string("chuted ") + CHUTE_VERSION + ": 1 worker, 1 running, 1 queued (alice 1 running 1 queued)\n");
  r = chute(d.address(), {"status", "--json", "--token", bob.token});
  EXPECT_NE(r.out.find("\"owners\":[{\"owner\":\"alice\",\"running\":1,\"queued\":1}]"), std::string::npos) << r.out;
  // bob lists none of alice's jobs, but the header says what is going on.
  r = chute(d.address(), {"ls", "--token", bob.token});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), 1u) << r.out;
  EXPECT_NE(r.out.find("1 running, 1 queued"), std::string::npos) << r.out;

  v1::ServerStatus st;
  auto ctx = deadline_context();
  EXPECT_EQ(d.stub().GetServerStatus(ctx.get(), v1::GetServerStatusRequest(), &st).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

// A lost connection shows "reconnecting..." and, once back, the view goes
// on without printing the header or any event again; the last header says
// how the job ended.
TEST(ChuteViewCli, WatchShowsReconnectingAndPrintsNothingTwice) {
  TempDir dir;
  const std::string address = "127.0.0.1:" + std::to_string(free_port());
  const std::vector<std::string> flags = {"--listen", address, "--progress-interval", "0.05"};
  auto daemon = std::make_unique<Chuted>(dir / "data", flags);
  v1::Job job;
  ASSERT_TRUE(submit(daemon->stub(), slow_spec(20.0), &job).ok());
  ChildProcess watcher({CHUTE_BIN, "watch", job.id(), "--server", address});
  ASSERT_TRUE(eventually([&] { return watcher.stderr_so_far().find("RUNNING") != std::string::npos; }));
  EXPECT_EQ(daemon->terminate().exit_status, 0);
  ASSERT_TRUE(eventually([&] { return watcher.stderr_so_far().find("reconnecting") != std::string::npos; }));
  daemon = std::make_unique<Chuted>(dir / "data", flags);
  const auto r = watcher.wait(240);
  ASSERT_EQ(r.exit_status, 0) << r.err;
  expect_inert(r.err, "watch");
  EXPECT_EQ(count_of(r.err, "reconnecting"), 1u) << r.err;
  EXPECT_EQ(count_of(r.err, "\nreconnected\n"), 1u) << r.err;
  const std::string header = "job " + job.id() + " (slow): ";
  EXPECT_EQ(count_of(r.err, header), 2u) << r.err;  // the first line and the last
  EXPECT_EQ(lines_of(r.err).front().rfind(header, 0), 0u) << r.err;
  EXPECT_EQ(lines_of(r.err).back(), header + "SUCCEEDED (finished)") << r.err;
  EXPECT_EQ(count_of(r.err, "] QUEUED: submitted"), 1u) << r.err;
  EXPECT_EQ(count_of(r.err, "] RUNNING: running"), 2u) << r.err;  // the first run and the one after the restart
}

TEST(ChuteViewCli, LsTakesTheStateInAnyCase) {
  TempDir dir;
  Chuted d(dir / "data");
  v1::Job job;
  ASSERT_TRUE(submit(d.stub(), quick_spec(), &job).ok());
  ASSERT_EQ(wait_terminal(d.stub(), job.id()).state(), v1::Job::SUCCEEDED);
  for (const char* s : {"succeeded", "Succeeded", "SUCCEEDED"}) {
    const auto r = chute(d.address(), {"ls", "--state", s, "--json"});
    EXPECT_EQ(r.exit_status, 0) << s << ": " << r.err;
    EXPECT_EQ(lines_of(r.out).size(), 1u) << s;
  }
  auto r = chute(d.address(), {"ls", "--state", "running", "--json"});
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  r = chute(d.address(), {"ls", "--state", "sleeping"});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--state sleeping: not a state (queued, running, succeeded, failed, cancelled)"),
            std::string::npos)
      << r.err;
}

TEST(ChuteViewCli, HelpListsEveryCommandAndHelpCmdIsCmdHelp) {
  const auto top = run_process({CHUTE_BIN, "--help"});
  ASSERT_EQ(top.exit_status, 0);
  for (const char* c : {"run", "submit", "sweep", "status", "ls", "cancel", "watch", "fetch"}) {
    EXPECT_TRUE(std::regex_search(top.out, std::regex(std::string("\n  ") + c + " +[a-z]"))) << c << "\n" << top.out;
    const auto help = run_process({CHUTE_BIN, "help", c});
    const auto flag = run_process({CHUTE_BIN, c, "--help"});
    EXPECT_EQ(help.exit_status, 0) << c << ": " << help.err;
    EXPECT_EQ(help.out, flag.out) << c;
    EXPECT_NE(help.out.find(std::string("usage: chute ") + c), std::string::npos) << c << ": " << help.out;
  }
  EXPECT_EQ(run_process({CHUTE_BIN, "help"}).out, top.out);
  const auto bad = run_process({CHUTE_BIN, "help", "frobnicate"});
  EXPECT_EQ(bad.exit_status, 2);
  EXPECT_NE(bad.err.find("unknown command 'frobnicate'"), std::string::npos) << bad.err;
  const auto version = run_process({CHUTED_BIN, "--version"});
  EXPECT_EQ(version.exit_status, 0) << version.err;
  EXPECT_EQ(version.out, std::string("chuted ") + CHUTE_VERSION + "\n");
  EXPECT_EQ(run_process({CHUTE_BIN, "--version"}).out, std::string("chute ") + CHUTE_VERSION + "\n");
}

}  // namespace
}  // namespace chute
