// Ctrl-C as a request to stop cleanly: the run ends after its current step
// and the results so far are written.
#pragma once

#include <atomic>

namespace chute::cli {

// Installs handlers for SIGINT and SIGTERM and returns the flag they set,
// for chute::run_chute's `stop`. Each handler is one-shot: a second signal
// of the same kind has its default effect, so a run that does not stop
// can still be killed from the keyboard.
const std::atomic<bool>& install_stop_handlers();

}  // namespace chute::cli
