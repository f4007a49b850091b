// The exit statuses of `chute`, documented in README.md.
#pragma once

namespace chute::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;      // the run or writing its results failed
inline constexpr int kExitUsage = 2;        // bad command line, spec or output directory
inline constexpr int kExitInterrupted = 130;  // stopped by SIGINT/SIGTERM, partial results written

}  // namespace chute::cli
