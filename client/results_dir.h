// The results directory of one `chute run`: a job directory
// (jobs/job_dir.h), made ready for the run, and named from the job.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace chute::cli {

// The directory cannot be used as asked (it is a file, or holds files and
// --force was not given): a user error, unlike a failing disk.
class ResultsDirError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Makes `dir` ready for a run's files, creating it and its parents if
// missing. An existing empty directory is used as it is. A non-empty one is
// refused unless `force`, and even then only if it holds nothing but the
// files chute writes (which are removed), so that a mistyped --out cannot
// wipe unrelated data. Throws ResultsDirError, or
// std::filesystem::filesystem_error on an I/O failure.
void prepare_results_dir(const std::filesystem::path& dir, bool force);

// The one rule for naming a job's results directory from its name (which
// anyone may choose: 70 kB long, CJK, '/', control characters): letters,
// digits and "._=+-" kept, valid non-ASCII UTF-8 kept (so CJK stays
// readable), anything else '_'; a leading '.' becomes '_'; a name longer
// than kMaxDirNameBytes is cut at a character boundary and gets "~" and 8
// hex digits of its SHA-256 so that long names stay distinct. `suffix`
// (e.g. "-j1a2b...") is appended as it is. The result is never empty and
// always far below the 255 bytes a file name may have.
inline constexpr std::size_t kMaxDirNameBytes = 96;
std::string results_dir_name(std::string_view name, std::string_view suffix = "");

}  // namespace chute::cli
