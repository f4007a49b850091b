// chuted: main only parses flags into Options and starts the server; SIGTERM
// and SIGINT drain it.
#include <pthread.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <string>
#include <vector>

#include "server/chuted_server.h"
#include "server/options.h"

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
  spdlog::set_level(spdlog::level::from_str(options.log_level));
  // Signals are taken by sigwait below, not by whichever thread they hit.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  std::unique_ptr<ChutedServer> server;
  try {
    server = ChutedServer::BuildAndStart(options);
  } catch (const std::exception& e) {
    spdlog::critical("cannot start: {}", e.what());
    return 1;
  }
  int sig = 0;
  sigwait(&signals, &sig);
  spdlog::info("got {}", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  server->drain();
  return 0;
}
