// The `chute` commands with identity and TLS, run as programs against a
// real chuted: where the token comes from (flag, variable, config file),
// what a refused token or someone else's job prints, the refusal to send a
// token in clear beyond loopback, and TLS with the right, no or a wrong CA
// (a throw-away CA made with openssl).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "jobs/job_spec_json.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"
#include "tests/test_certs.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;

const TestUser kAlice{"alice", "user", "alice-3be1c07a"};
const TestUser kBob{"bob", "user", "bob-a7d26f10"};

// Runs chute with a clean environment for what it reads: XDG_CONFIG_HOME
// points into the test's directory (never the developer's own config),
// CHUTE_* unset unless `env` sets them ("NAME=value").
ProcessResult chute(const fs::path& config_home, const std::vector<std::string>& env,
                    const std::vector<std::string>& args, double timeout = 120) {
  std::vector<std::string> argv = {"/usr/bin/env", "-u", "CHUTE_SERVER", "-u", "CHUTE_TOKEN", "-u", "CHUTE_TLS_CA",
                                   "XDG_CONFIG_HOME=" + config_home.string()};
  argv.insert(argv.end(), env.begin(), env.end());
  argv.push_back(CHUTE_BIN);
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv, timeout);
}

fs::path write_config(const fs::path& config_home, const std::string& text, unsigned mode = 0600) {
  fs::create_directories(config_home / "chute");
  const fs::path path = config_home / "chute" / "config";
  std::ofstream(path) << text;
  chmod(path.c_str(), mode);
  return path;
}

fs::path write_spec(const fs::path& path, const v1::JobSpec& spec) {
  std::ofstream(path) << job::job_spec_to_json(spec);
  return path;
}

TEST(ChuteAuthCli, TheTokenComesFromTheFlagElseTheVariableElseTheConfigFile) {
  TempDir dir;
  Chuted d(dir / "data", {}, with_tokens({kAlice, kBob}));
  const fs::path home = dir / "config";
  write_config(home, "# mine\nserver = " + d.address() + "\ntoken = " + kAlice.token + "\n");
  const auto spec = write_spec(dir / "quick.json", quick_spec());

  // Server and token from the config file alone.
  auto r = chute(home, {}, {"submit", spec.string(), "--wait"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  const std::string id = lines_of(r.out).at(0);
  r = chute(home, {}, {"status", id, "--json"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_NE(r.out.find("\"owner\":\"alice\""), std::string::npos) << r.out;

  // CHUTE_TOKEN beats the file: Bob sees none of Alice's jobs.
  r = chute(home, {"CHUTE_TOKEN=" + kBob.token}, {"ls", "--json"});
  ASSERT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(r.out, "");
  r = chute(home, {"CHUTE_TOKEN=" + kBob.token}, {"status", id});
  EXPECT_EQ(r.exit_status, 1);
  // --token beats CHUTE_TOKEN.
  r = chute(home, {"CHUTE_TOKEN=" + kBob.token}, {"status", id, "--token", kAlice.token});
  EXPECT_EQ(r.exit_status, 0) << r.err;
  // --server beats the file's server.
  r = chute(home, {}, {"ls", "--server", "127.0.0.1:1", "--timeout", "3"});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("cannot reach chuted at 127.0.0.1:1"), std::string::npos) << r.err;
}

TEST(ChuteAuthCli, AConfigFileOthersCanReadOrThatIsMalformedIsRefused) {
  TempDir dir;
  const fs::path home = dir / "config";
  const fs::path path = write_config(home, "token = secret\n", 0644);
  auto r = chute(home, {}, {"ls"});
  EXPECT_EQ(r.exit_status, 2);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find(path.string() + " has mode 0644"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("chmod 600"), std::string::npos) << r.err;

  write_config(home, "server = 127.0.0.1:1\ntokn = secret\n");
  r = chute(home, {}, {"ls"});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find(path.string() + ":2: unknown key 'tokn'"), std::string::npos) << r.err;
}

TEST(ChuteAuthCli, RefusedTokensAndOthersJobsSayWhatToDo) {
  TempDir dir;
  Chuted d(dir / "data", {}, with_tokens({kAlice, kBob}));
  const fs::path home = dir / "config";  // no config file
  v1::Job job;
  ASSERT_TRUE(submit(*d.stub_for(kAlice.token), quick_spec(), &job).ok());
  ASSERT_EQ(wait_terminal(*d.stub_for(kAlice.token), job.id()).state(), v1::Job::SUCCEEDED);

  auto r = chute(home, {}, {"ls", "--server", d.address()});
  EXPECT_EQ(r.exit_status, 1);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("UNAUTHENTICATED"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("set --token, CHUTE_TOKEN"), std::string::npos) << r.err;

  r = chute(home, {}, {"ls", "--server", d.address(), "--token", "wrong"});
  EXPECT_EQ(r.exit_status, 1);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("the server rejected the token (UNAUTHENTICATED"), std::string::npos) << r.err;

  // Bob on Alice's job: every command is refused at once (watch does not
  // retry), with one line, as for a job that does not exist (ids cannot be
  // probed).
  for (const std::vector<std::string>& command :
       {std::vector<std::string>{"status", job.id()}, {"watch", job.id()}, {"cancel", job.id()},
        {"fetch", job.id(), "--into", (dir / "got").string()}}) {
    auto args = command;
    args.insert(args.end(), {"--server", d.address(), "--token", kBob.token});
    r = chute(home, {}, args, 60);
    EXPECT_EQ(r.exit_status, 1) << command[0];
    ASSERT_EQ(lines_of(r.err).size(), 1u) << command[0] << ": " << r.err;
    EXPECT_NE(r.err.find("no job " + job.id()), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "got" / "results.h5"));
  // Nor may Bob submit in Alice's name.
  r = chute(home, {}, {"submit", write_spec(dir / "q.json", quick_spec()).string(), "--owner", "alice", "--server",
                       d.address(), "--token", kBob.token});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("only an admin may submit for another user"), std::string::npos) << r.err;
}

TEST(ChuteAuthCli, ATokenIsNeverSentInClearBeyondLoopback) {
  TempDir dir;
  const fs::path home = dir / "config";
  // 192.0.2.0/24 is TEST-NET-1: nothing answers there, so a refusal is the CLI's.
  auto r = chute(home, {}, {"ls", "--server", "192.0.2.1:50551", "--token", "secret"});
  EXPECT_EQ(r.exit_status, 2);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("refusing to send the token to 192.0.2.1:50551 over plain TCP"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--tls-ca"), std::string::npos) << r.err;
  r = chute(home, {"CHUTE_TOKEN=secret", "CHUTE_SERVER=groupserver.example:50551"}, {"ls"});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--tls-ca"), std::string::npos) << r.err;
  // Loopback is fine (nothing listens on port 1).
  r = chute(home, {}, {"ls", "--server", "localhost:1", "--token", "secret", "--timeout", "3"});
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_NE(r.err.find("cannot reach chuted"), std::string::npos) << r.err;
}

class ChuteTls : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "certs");
    certs_ = make_test_certs(dir_ / "certs");
    daemon_ = std::make_unique<Chuted>(dir_ / "data", std::vector<std::string>{},
                                       ChutedSecurity{{kAlice}, certs_.server_cert, certs_.server_key, certs_.ca});
    port_ = daemon_->address().substr(daemon_->address().rfind(':') + 1);
  }
  ProcessResult ls(const std::string& server, const std::vector<std::string>& flags) {
    std::vector<std::string> args = {"ls", "--server", server, "--token", kAlice.token, "--timeout", "5"};
    args.insert(args.end(), flags.begin(), flags.end());
    return chute(dir_ / "config", {}, args);
  }
  TempDir dir_;
  TestCerts certs_;
  std::unique_ptr<Chuted> daemon_;
  std::string port_;
};

TEST_F(ChuteTls, AClientWithTheRightCaConnects) {
  // The harness's own client speaks TLS with the CA.
  v1::Job job;
  ASSERT_TRUE(submit(*daemon_->stub_for(kAlice.token), quick_spec(), &job).ok());
  for (const std::string host : {"127.0.0.1", "localhost"}) {
    const auto r = ls(host + ":" + port_, {"--tls-ca", certs_.ca.string()});
    ASSERT_EQ(r.exit_status, 0) << host << ": " << r.err;
    EXPECT_NE(r.out.find(job.id()), std::string::npos) << r.out;
  }
  // The CA may come from the config file too, and a non-loopback server
  // would then be allowed the token (checked here against loopback).
  write_config(dir_ / "config", "tls_ca = " + certs_.ca.string() + "\n");
  const auto r = ls("127.0.0.1:" + port_, {});
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(wait_terminal(*daemon_->stub_for(kAlice.token), job.id()).state(), v1::Job::SUCCEEDED);
  const auto f = chute(dir_ / "config", {},
                       {"fetch", job.id(), "--into", (dir_ / "got").string(), "--server", "127.0.0.1:" + port_,
                        "--token", kAlice.token});
  EXPECT_EQ(f.exit_status, 0) << f.err;
  EXPECT_TRUE(fs::exists(dir_ / "got" / "results.h5"));  // --into: the job's directory itself
}

TEST_F(ChuteTls, WithoutTheCaOrWithAWrongOneTheClientFailsWithAClearMessage) {
  auto r = ls("127.0.0.1:" + port_, {});
  EXPECT_EQ(r.exit_status, 1);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("cannot reach chuted at 127.0.0.1:" + port_), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("if chuted serves TLS, give --tls-ca"), std::string::npos) << r.err;

  r = ls("127.0.0.1:" + port_, {"--tls-ca", certs_.other_ca.string()});
  EXPECT_EQ(r.exit_status, 1);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("TLS with chuted at 127.0.0.1:" + port_ + " failed"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is --tls-ca " + certs_.other_ca.string() + " the CA that signed"), std::string::npos)
      << r.err;

  // watch, which reconnects after a dropped stream, gives the same answer.
  r = chute(dir_ / "config", {},
            {"watch", "jnope", "--server", "127.0.0.1:" + port_, "--token", kAlice.token, "--tls-ca",
             certs_.other_ca.string()});
  EXPECT_EQ(r.exit_status, 1);
  ASSERT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_NE(r.err.find("the CA that signed"), std::string::npos) << r.err;

  r = ls("127.0.0.1:" + port_, {"--tls-ca", (dir_ / "nonexistent.pem").string()});
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_NE(r.err.find("--tls-ca " + (dir_ / "nonexistent.pem").string() + ": cannot read"), std::string::npos)
      << r.err;

  // A plain-TCP gRPC client gets nowhere either.
  auto plain = v1::ChuteService::NewStub(grpc::CreateChannel(daemon_->address(), grpc::InsecureChannelCredentials()));
  EXPECT_EQ(submit(*plain, quick_spec(), nullptr).error_code(), grpc::StatusCode::UNAVAILABLE);
}

}  // namespace
}  // namespace chute
