// `chute report DIR... --out REPORT`: the paper's figures from result
// directories, drawn by the Python package (python/chute/report.py).
#pragma once

#include <string>
#include <vector>

namespace chute::cli {

// Replaces this process by `python3 -m chute.report ARGS...`, so that its
// output and exit status are the command's; returns only when that fails.
int report_command(const std::vector<std::string>& args);

}  // namespace chute::cli
