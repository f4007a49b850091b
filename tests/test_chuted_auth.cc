// Identity in chuted: the token file and its parser, the Authenticator, and
// a real daemon with tokens refusing missing, wrong and revoked ones,
// keeping users to their own jobs, letting an admin act on all, and
// rereading its token file on SIGHUP.
#include <gtest/gtest.h>
#include <pwd.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "grpc/health/v1/health.grpc.pb.h"
#include "server/authenticator.h"
#include "server/grpc_status.h"
#include "common/loopback_address.h"
#include "server/options.h"
#include "server/service_errors.h"
#include "common/sha256.h"
#include "server/token_file.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"
#include "tests/test_users.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

const TestUser kCarol{"carol", "user", "carol-9d1e44b0"};

std::string sha256_of(const std::string& s) {
  chute::Sha256 h;
  h.update(s);
  return h.hex();
}

// --- the token file and the Authenticator, without a daemon ---

TEST(TokenFile, CommentsBlankLinesRolesAndSeveralTokensPerUser) {
  const std::string text = "# users of chuted\n\n" + std::string("alice user ") + sha256_of("a1") +
                           "   # laptop\n" + "alice user " + sha256_of("a2") + "\n" + "root admin " +
                           sha256_of("r") + "\n";
  const auto entries = server::parse_token_file(text, "tokens");
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries[0].user, "alice");
  EXPECT_FALSE(entries[0].admin);
  EXPECT_TRUE(entries[2].admin);
  EXPECT_EQ(server::find_token(entries, "a2")->user, "alice");
  EXPECT_EQ(server::find_token(entries, "r")->user, "root");
  EXPECT_FALSE(server::find_token(entries, "a3"));
  EXPECT_FALSE(server::find_token(entries, ""));
  // Upper-case hex is the same hash.
  std::string upper = sha256_of("u");
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  EXPECT_EQ(server::find_token(server::parse_token_file("bob user " + upper, "t"), "u")->user, "bob");
}

TEST(TokenFile, AMalformedLineIsNamed) {
  const std::string good = "alice user " + sha256_of("a") + "\n";
  auto message = [&](const std::string& bad_line) {
    try {
      server::parse_token_file("# c\n" + good + bad_line + "\n", "tokens");
    } catch (const server::TokenFileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("bob user").rfind("tokens:3: ", 0), 0u) << message("bob user");
  EXPECT_NE(message("bob user").find("USER ROLE SHA256HEX"), std::string::npos);
  EXPECT_NE(message("bob superuser " + sha256_of("b")).find("tokens:3: role 'superuser'"), std::string::npos);
  EXPECT_NE(message("bob user abc123").find("tokens:3: 'abc123' is not a SHA-256"), std::string::npos);
  EXPECT_NE(message("b@d user " + sha256_of("b")).find("tokens:3: user 'b@d'"), std::string::npos);
  EXPECT_NE(message("bob user " + sha256_of("a")).find("tokens:3: the same token hash as line 2"),
            std::string::npos);
  EXPECT_NE(message("alice admin " + sha256_of("b")).find("tokens:3: user 'alice' has another role"),
            std::string::npos);
  EXPECT_THROW(server::read_token_file("/nonexistent/tokens"), server::TokenFileError);
}

TEST(Authenticator, BearerTokensAndAReloadThatKeepsTheOldTableWhenMalformed) {
  TempDir dir;
  std::ofstream(dir / "tokens") << token_file_text({kAlice, kRoot});
  server::Options options;
  options.token_file = (dir / "tokens").string();
  server::Authenticator auth(options);
  EXPECT_TRUE(auth.enabled());
  const auto alice = auth.authenticate_header("Bearer " + kAlice.token);
  EXPECT_EQ(alice.user, "alice");
  EXPECT_FALSE(alice.admin);
  EXPECT_TRUE(auth.authenticate_header("Bearer " + kRoot.token).admin);
  EXPECT_THROW(auth.authenticate_header(std::nullopt), server::UnauthenticatedError);
  EXPECT_THROW(auth.authenticate_header("Bearer wrong"), server::UnauthenticatedError);
  EXPECT_THROW(auth.authenticate_header("Bearer "), server::UnauthenticatedError);
  EXPECT_THROW(auth.authenticate_header(kAlice.token), server::UnauthenticatedError);
  EXPECT_THROW(auth.authenticate_header("Basic " + kAlice.token), server::UnauthenticatedError);

  std::ofstream(dir / "tokens") << "alice user not-a-hash\n";
  EXPECT_FALSE(auth.reload());
  EXPECT_EQ(auth.authenticate_header("Bearer " + kAlice.token).user, "alice") << "the old table stays";
  std::ofstream(dir / "tokens") << token_file_text({kRoot});
  EXPECT_TRUE(auth.reload());
  EXPECT_THROW(auth.authenticate_header("Bearer " + kAlice.token), server::UnauthenticatedError) << "revoked";

  server::Options none;
  EXPECT_THROW(server::Authenticator{none}, std::runtime_error);
  none.insecure_no_auth = true;
  const server::Authenticator open(none);
  EXPECT_FALSE(open.enabled());
  EXPECT_TRUE(open.authenticate_header(std::nullopt).admin);
}

TEST(Authenticator, OwnersOfSubmitsListsAndJobs) {
  const server::Caller alice{"alice", false}, root{"root", true};
  EXPECT_EQ(server::owner_for_submit(alice, ""), "alice");
  EXPECT_EQ(server::owner_for_submit(alice, "alice"), "alice");
  EXPECT_THROW(server::owner_for_submit(alice, "bob"), server::PermissionError);
  EXPECT_EQ(server::owner_for_submit(root, "bob"), "bob");
  EXPECT_EQ(server::owner_for_list(alice, ""), "alice");
  EXPECT_THROW(server::owner_for_list(alice, "bob"), server::PermissionError);
  EXPECT_EQ(server::owner_for_list(root, ""), "");
  EXPECT_EQ(server::owner_for_list(root, "bob"), "bob");
  EXPECT_NO_THROW(server::require_access(alice, "alice", "job j1"));
  EXPECT_THROW(server::require_access(alice, "bob", "job j1"), server::NotFoundError);
  EXPECT_NO_THROW(server::require_access(root, "bob", "job j1"));
}

TEST(AuthErrors, HaveTheirStatusCodes) {
  auto code = [](auto error) {
    try {
      throw error;
    } catch (...) {
      return server::to_grpc_status(std::current_exception()).error_code();
    }
  };
  EXPECT_EQ(code(server::UnauthenticatedError("x")), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(code(server::PermissionError("x")), grpc::StatusCode::PERMISSION_DENIED);
}

TEST(LoopbackAddress, OnlyThisMachineCounts) {
  for (const char* a : {"127.0.0.1:50551", "127.3.4.5:1", "localhost:50551", "LOCALHOST:1", "[::1]:50551",
                        "dns:///localhost:50551", "ipv4:127.0.0.1:5", "unix:/run/chuted.sock"})
    EXPECT_TRUE(chute::is_loopback_address(a)) << a;
  for (const char* a : {"0.0.0.0:50551", "[::]:50551", "10.0.0.1:50551", "128.0.0.1:1", "groupserver:50551",
                        "localhost.example.org:1", "[::2]:1", "192.0.2.1:50551"})
    EXPECT_FALSE(chute::is_loopback_address(a)) << a;
  EXPECT_EQ(chute::host_of("[::1]:50551"), "::1");
  EXPECT_EQ(chute::host_of("groupserver:50551"), "groupserver");
}

TEST(Options, AuthAndTlsFlags) {
  const auto o = server::parse_options({"--token-file", "/etc/chuted/tokens", "--tls-cert", "c.pem", "--tls-key=k.pem"});
  EXPECT_EQ(o.token_file, "/etc/chuted/tokens");
  EXPECT_EQ(o.tls_cert, "c.pem");
  EXPECT_EQ(o.tls_key, "k.pem");
  EXPECT_FALSE(o.insecure_no_auth);
  EXPECT_TRUE(server::parse_options({"--insecure-no-auth"}).insecure_no_auth);
  EXPECT_TRUE(server::parse_options({"--hash-token"}).hash_token);
  EXPECT_THROW(server::parse_options({"--tls-cert", "c.pem"}), server::OptionsError);
  EXPECT_THROW(server::parse_options({"--insecure-no-auth", "--token-file", "t"}), server::OptionsError);
}

// --- a real daemon with tokens ---

grpc::Status list_jobs(v1::ChuteService::Stub& stub, std::vector<std::string>* ids, const std::string& owner = "") {
  v1::ListJobsRequest req;
  req.set_owner(owner);
  v1::ListJobsResponse resp;
  auto ctx = deadline_context();
  const auto s = stub.ListJobs(ctx.get(), req, &resp);
  if (ids) {
    ids->clear();
    for (const auto& j : resp.jobs()) ids->push_back(j.id());
  }
  return s;
}

grpc::Status cancel(v1::ChuteService::Stub& stub, const std::string& id) {
  v1::CancelJobRequest req;
  req.set_job_id(id);
  v1::Job job;
  auto ctx = deadline_context();
  return stub.CancelJob(ctx.get(), req, &job);
}

// Reads the whole stream; returns its status and the bytes received.
grpc::Status fetch(v1::ChuteService::Stub& stub, const std::string& id, std::size_t* bytes = nullptr) {
  const Fetched f = fetch_results(stub, id);
  if (bytes) {
    *bytes = 0;
    for (const auto& file : f.data) *bytes += file.second.size();
  }
  return f.status;
}

grpc::Status submit_as(v1::ChuteService::Stub& stub, const v1::JobSpec& spec, v1::Job* job,
                       const std::string& request_id, const std::string& owner = "") {
  v1::SubmitJobRequest req;
  req.set_request_id(request_id);
  req.set_owner(owner);
  *req.mutable_spec() = spec;
  v1::SubmitJobResponse resp;
  auto ctx = deadline_context();
  const auto s = stub.SubmitJob(ctx.get(), req, &resp);
  if (job) *job = resp.job();
  return s;
}

TEST(ChutedAuth, MissingWrongAndMalformedTokensAreUnauthenticated) {
  TempDir dir;
  Chuted d(dir / "data", {}, with_tokens({kAlice, kRoot}));
  auto root = d.stub_for(kRoot.token);
  auto wrong = d.stub_for("not-a-token");
  for (v1::ChuteService::Stub* stub : {&d.stub(), wrong.get()}) {
    EXPECT_EQ(submit(*stub, quick_spec(), nullptr).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(list_jobs(*stub, nullptr).error_code(), grpc::StatusCode::UNAUTHENTICATED);
    grpc::Status s;
    get_job(*stub, "jnope", &s);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << "before NOT_FOUND: ids are not probed";
    EXPECT_EQ(cancel(*stub, "jnope").error_code(), grpc::StatusCode::UNAUTHENTICATED);
    watch_all(*stub, "jnope", 0, 10, &s);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED);
    EXPECT_EQ(fetch(*stub, "jnope").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  // The token without "Bearer ", and another scheme.
  for (const std::string& value : {kAlice.token, "Basic " + kAlice.token}) {
    v1::ListJobsRequest req;
    v1::ListJobsResponse resp;
    auto ctx = deadline_context();
    ctx->AddMetadata("authorization", value);
    const auto s = d.stub().ListJobs(ctx.get(), req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << value;
    EXPECT_NE(s.error_message().find("Bearer"), std::string::npos) << s.error_message();
  }
  // Nothing was stored by the refused submits.
  std::vector<std::string> ids;
  ASSERT_TRUE(list_jobs(*root, &ids).ok());
  EXPECT_TRUE(ids.empty());
  EXPECT_TRUE(list_jobs(*d.stub_for(kAlice.token), nullptr).ok());
  // The health service needs no token.
  EXPECT_TRUE(serving(d.channel()));
}

TEST(ChutedAuth, AUserSeesAndActsOnlyOnTheirOwnJobs) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "1"}, with_tokens({kAlice, kBob, kRoot}));
  auto alice = d.stub_for(kAlice.token);
  auto bob = d.stub_for(kBob.token);
  v1::Job a, b;
  ASSERT_TRUE(submit_as(*alice, quick_spec(), &a, "alice-1").ok());
  EXPECT_EQ(a.owner(), "alice") << "the owner is the token's user";
  ASSERT_EQ(wait_terminal(*alice, a.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_TRUE(submit_as(*bob, slow_spec(), &b, "bob-1").ok());
  EXPECT_EQ(b.owner(), "bob");

  // Bob on Alice's job: get, watch, cancel, fetch; each answered exactly
  // as for a job that does not exist (same code, same message with the id),
  // so that Bob cannot tell which ids exist.
  const std::string missing = "j0000000000";  // the form of a job id
  auto same_as_missing = [&](const std::function<grpc::Status(const std::string&)>& call) {
    const grpc::Status hidden = call(a.id()), absent = call(missing);
    EXPECT_EQ(hidden.error_code(), grpc::StatusCode::NOT_FOUND) << hidden.error_message();
    EXPECT_EQ(absent.error_code(), grpc::StatusCode::NOT_FOUND) << absent.error_message();
    std::string expected = absent.error_message();
    expected.replace(expected.find(missing), missing.size(), a.id());
    EXPECT_EQ(hidden.error_message(), expected);
  };
  grpc::Status s;
  same_as_missing([&](const std::string& id) {
    grpc::Status st;
    get_job(*bob, id, &st);
    return st;
  });
  same_as_missing([&](const std::string& id) {
    grpc::Status st;
    EXPECT_TRUE(watch_all(*bob, id, 0, 10, &st).empty()) << "not even the snapshot";
    return st;
  });
  same_as_missing([&](const std::string& id) { return cancel(*bob, id); });
  std::size_t bytes = 1;
  same_as_missing([&](const std::string& id) { return fetch(*bob, id, &bytes); });
  EXPECT_EQ(bytes, 0u);
  // Alice cannot cancel Bob's job, which goes on.
  EXPECT_EQ(cancel(*alice, b.id()).error_code(), grpc::StatusCode::NOT_FOUND);
  const auto b_now = get_job(*bob, b.id(), &s);
  ASSERT_TRUE(s.ok());
  EXPECT_NE(b_now.state(), v1::Job::CANCELLED);

  // Each lists only their own; asking for another's list is refused.
  std::vector<std::string> ids;
  ASSERT_TRUE(list_jobs(*alice, &ids).ok());
  EXPECT_EQ(ids, std::vector<std::string>{a.id()});
  ASSERT_TRUE(list_jobs(*bob, &ids).ok());
  EXPECT_EQ(ids, std::vector<std::string>{b.id()});
  EXPECT_EQ(list_jobs(*bob, &ids, "alice").error_code(), grpc::StatusCode::PERMISSION_DENIED);

  // No submitting in Alice's name, nor getting her job back by her request_id.
  EXPECT_EQ(submit_as(*bob, quick_spec(), nullptr, "bob-2", "alice").error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  // Her request_id is answered as a reuse of one's own (it says nothing of whose it is).
  EXPECT_EQ(submit_as(*bob, quick_spec(), nullptr, "alice-1").error_code(), grpc::StatusCode::ALREADY_EXISTS);
  ASSERT_TRUE(list_jobs(*d.stub_for(kRoot.token), &ids).ok());
  EXPECT_EQ(ids.size(), 2u) << "the refused submits stored nothing";

  // Alice herself fetches her results.
  EXPECT_TRUE(fetch(*alice, a.id(), &bytes).ok());
  EXPECT_GT(bytes, 0u);
}

TEST(ChutedAuth, AnAdminActsOnEveryJob) {
  TempDir dir;
  Chuted d(dir / "data", {"--workers", "1"}, with_tokens({kAlice, kBob, kRoot}));
  auto alice = d.stub_for(kAlice.token);
  auto bob = d.stub_for(kBob.token);
  auto root = d.stub_for(kRoot.token);
  v1::Job a, b, c, r;
  ASSERT_TRUE(submit_as(*alice, quick_spec(), &a, "alice-1").ok());
  ASSERT_EQ(wait_terminal(*alice, a.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_TRUE(submit_as(*bob, slow_spec(), &b, "bob-1").ok());

  std::vector<std::string> ids;
  ASSERT_TRUE(list_jobs(*root, &ids).ok());
  EXPECT_EQ(ids, (std::vector<std::string>{a.id(), b.id()}));
  ASSERT_TRUE(list_jobs(*root, &ids, "bob").ok());
  EXPECT_EQ(ids, std::vector<std::string>{b.id()});

  grpc::Status s;
  EXPECT_EQ(get_job(*root, a.id(), &s).owner(), "alice");
  EXPECT_TRUE(s.ok());
  const auto watched = watch_all(*root, a.id(), 0, 30, &s);
  EXPECT_TRUE(s.ok());
  ASSERT_FALSE(watched.empty());
  EXPECT_EQ(watched.back().event().state().state(), v1::Job::SUCCEEDED);
  std::size_t bytes = 0;
  EXPECT_TRUE(fetch(*root, a.id(), &bytes).ok());
  EXPECT_GT(bytes, 0u);
  EXPECT_TRUE(cancel(*root, b.id()).ok());
  EXPECT_EQ(wait_terminal(*bob, b.id()).state(), v1::Job::CANCELLED);

  // An admin may submit on a user's behalf; the job is then theirs.
  ASSERT_TRUE(submit_as(*root, slow_spec(), &c, "root-for-alice", "alice").ok());
  EXPECT_EQ(c.owner(), "alice");
  EXPECT_TRUE(cancel(*alice, c.id()).ok());
  // Not for a user the token file does not know (a typo would make a job
  // nobody but admins sees); the refused submit stores nothing.
  const grpc::Status typo = submit_as(*root, slow_spec(), nullptr, "root-for-alcie", "alcie");
  EXPECT_EQ(typo.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(typo.error_message().find("owner 'alcie' is not a user"), std::string::npos) << typo.error_message();
  ASSERT_TRUE(list_jobs(*root, &ids, "alcie").ok());
  EXPECT_TRUE(ids.empty());
  ASSERT_TRUE(submit_as(*root, slow_spec(), &r, "root-1").ok());
  EXPECT_EQ(r.owner(), "root");
  EXPECT_EQ(cancel(*alice, r.id()).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST(ChutedAuth, SighupRevokesRemovedTokensAndAMalformedFileKeepsTheOldOnes) {
  TempDir dir;
  Chuted d(dir / "data", {"--log-level", "info"}, with_tokens({kAlice, kBob}));
  auto alice = d.stub_for(kAlice.token);
  auto bob = d.stub_for(kBob.token);
  auto carol = d.stub_for(kCarol.token);
  ASSERT_TRUE(list_jobs(*alice, nullptr).ok());
  ASSERT_EQ(list_jobs(*carol, nullptr).error_code(), grpc::StatusCode::UNAUTHENTICATED);

  // Alice's line removed, Carol's added.
  d.write_tokens({kBob, kCarol});
  d.reload();
  ASSERT_TRUE(eventually([&] { return list_jobs(*carol, nullptr).ok(); }));
  EXPECT_EQ(list_jobs(*alice, nullptr).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(list_jobs(*bob, nullptr).ok());

  // A broken file: an error naming the line, and the tokens stay as they were.
  d.write_token_file_text(token_file_text({kBob}) + "carol superuser " + sha256_of(kCarol.token) + "\n" +
                          token_file_text({kAlice}));
  d.reload();
  ASSERT_TRUE(eventually([&] { return d.log().find("token file not reloaded") != std::string::npos; }))
      << d.log();
  EXPECT_NE(d.log().find(d.token_file().string() + ":3: role 'superuser'"), std::string::npos) << d.log();
  EXPECT_TRUE(list_jobs(*carol, nullptr).ok());
  EXPECT_TRUE(list_jobs(*bob, nullptr).ok());
  EXPECT_EQ(list_jobs(*alice, nullptr).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  // The daemon is unharmed and still drains cleanly.
  EXPECT_EQ(d.terminate().exit_status, 0);
}

// --- starting up ---

ProcessResult start_chuted(const fs::path& data, std::vector<std::string> flags) {
  flags.insert(flags.begin(), {CHUTED_BIN, "--data-dir", data.string()});
  return run_process(flags, 30);
}

TEST(ChutedAuth, RefusesToStartWithoutTokensWithABadTokenFileOrWithTokensInClearOnTheNetwork) {
  TempDir dir;
  auto r = start_chuted(dir / "d1", {"--listen", "127.0.0.1:0"});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("--token-file"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--insecure-no-auth"), std::string::npos) << r.err;

  std::ofstream(dir / "tokens") << token_file_text({kAlice}) << "bob user\n";
  r = start_chuted(dir / "d2", {"--listen", "127.0.0.1:0", "--token-file", (dir / "tokens").string()});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find((dir / "tokens").string() + ":3: expected 'USER ROLE SHA256HEX'"), std::string::npos)
      << r.err;

  std::ofstream(dir / "tokens") << token_file_text({kAlice});
  r = start_chuted(dir / "d3", {"--listen", "0.0.0.0:0", "--token-file", (dir / "tokens").string()});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("--listen 0.0.0.0:0 is not a loopback address"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--tls-cert"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "d3")) << "refused before anything was created";

  r = start_chuted(dir / "d4", {"--tls-cert", "x.pem"});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--tls-key"), std::string::npos) << r.err;
}

TEST(ChutedAuth, InsecureNoAuthSaysSoAndMakesEveryCallerTheLocalAdmin) {
  TempDir dir;
  Chuted d(dir / "data");  // the harness's default
  EXPECT_NE(d.log().find("NO AUTHENTICATION"), std::string::npos) << d.log();
  v1::Job job;
  ASSERT_TRUE(submit(*d.stub_for("whatever"), quick_spec(), &job).ok()) << "tokens are ignored";
  const passwd* pw = getpwuid(geteuid());
  ASSERT_NE(pw, nullptr);
  EXPECT_EQ(job.owner(), pw->pw_name);
  ASSERT_TRUE(submit_as(d.stub(), quick_spec(), &job, "for-bob", "bob").ok());
  EXPECT_EQ(job.owner(), "bob") << "the local user is an admin";
}

TEST(ChutedAuth, HashTokenPrintsTheSha256TheFileHolds) {
  const std::string script = std::string("printf %s 'alice-7f3c0d9e' | ") + CHUTED_BIN +
                             " --hash-token && echo 'alice-7f3c0d9e' | " + CHUTED_BIN + " --hash-token";
  const auto r = run_process({"/bin/sh", "-c", script});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::string hex = sha256_of("alice-7f3c0d9e");
  EXPECT_EQ(r.out, hex + "\n" + hex + "\n") << "a trailing newline is not part of the token";
}

}  // namespace
}  // namespace chute
