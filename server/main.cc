// chuted: main only parses flags into Options and starts the server; SIGTERM
// and SIGINT drain it, SIGHUP rereads the token file.
#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "server/chuted_server.h"
#include "server/options.h"
#include "server/run_job_dir.h"
#include "server/token_file.h"

namespace {

// --hash-token: the token file's hash of the token on stdin. One trailing
// newline (from echo or a here-string) is not part of the token.
int print_token_hash() {
  std::string token((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
  if (!token.empty() && token.back() == '\n') token.pop_back();
  if (!token.empty() && token.back() == '\r') token.pop_back();
  if (token.empty()) {
    std::fputs("chuted: error: --hash-token: no token on stdin\n", stderr);
    return 2;
  }
  std::printf("%s\n", chute::server::token_sha256_hex(token).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace chute::server;
  Options options;
  try {
    options = parse_options(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const OptionsError& e) {
    std::fprintf(stderr, "chuted: error: %s\n", e.what());
    return 2;
  }
  if (options.help) {
    std::fputs(kChutedUsage, stdout);
    return 0;
  }
  if (options.version) {
    std::printf("chuted %s\n", CHUTE_VERSION);
    return 0;
  }
  if (options.hash_token) return print_token_hash();
  if (!options.run_job_dir.empty()) return run_job_dir(options);
  // Logs go to stderr (spdlog's default is stdout), as documented.
  spdlog::set_default_logger(
      std::make_shared<spdlog::logger>("", std::make_shared<spdlog::sinks::stderr_color_sink_mt>()));
  spdlog::set_level(spdlog::level::from_str(options.log_level));
  // Signals are taken by sigwait below, not by whichever thread they hit.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::unique_ptr<ChutedServer> server;
  try {
    server = ChutedServer::BuildAndStart(options);
  } catch (const std::exception& e) {
    spdlog::critical("cannot start: {}", e.what());
    return 1;
  }
  int sig = 0;
  for (;;) {
    sigwait(&signals, &sig);
    if (sig != SIGHUP) break;
    spdlog::info("got SIGHUP: rereading the token file");
    server->reload_tokens();
  }
  spdlog::info("got {}", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  server->drain();
  return 0;
}
