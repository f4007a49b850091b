// chute fetch ID... [--into DIR]: a job's files (every file chuted sends:
// spec.json, results.h5, events.jsonl, final_state.h5, dumps, ...; the list
// is jobs/job_dir.h's kFetchableFiles) each checked against its
// SHA-256 before it replaces what is there. A sweep id fetches every
// finished job of the sweep into DIR/<job-name>/. Resumable: a file that is
// there already with the SHA-256 chuted announces is not written again, and
// a job whose directory holds the record of a complete fetch (.fetched,
// still matching its files) is not asked for at all.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/results_dir.h"
#include "client/sweep_view.h"
#include "client/terminal_text.h"
#include "client/usage_error.h"
#include "common/sha256.h"
#include "jobs/atomic_file.h"
#include "jobs/job_dir.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {

const char* const kUsage =
    "usage: chute fetch ID... [--into DIR] [REMOTE FLAGS]\n"
    "The files of SUCCEEDED jobs (spec.json, results.h5, events.jsonl, the\n"
    "final state that chute run --extend DIR goes on from, and any other\n"
    "output), each verified against the SHA-256 chuted sends.\n"
    "  one job ID          into DIR exactly (default results/<name>-<id>/)\n"
    "  several job IDs     into DIR/<name>-<id>/ each (DIR default results/)\n"
    "  a sweep ID (sw-...) every SUCCEEDED job of the sweep into DIR/<job-name>/\n"
    "                      (default DIR results/<sweep-name>-<id>/); the others\n"
    "                      are listed, and the exit status is 1 until all are in\n"
    "Directory names keep letters, digits, '._=+-' and non-ASCII text, make\n"
    "anything else '_', and are cut (with a hash) past 96 bytes.\n"
    "Safe to repeat and to resume: files already there with the right SHA-256\n"
    "are kept as they are, and a job fetched in full is not fetched again.\n";

// Records that the job's files were all received: its id, when it ended
// (an extended job ends again, with new results) and each file's size and
// SHA-256. A dot file, which no job output can be named.
constexpr const char* kFetchedRecord = ".fetched";

struct FileRecord {
  std::int64_t size = 0;
  std::string sha256_hex;
};

std::string record_text(const v1::Job& job, const std::map<std::string, FileRecord>& files) {
  std::ostringstream s;
  s << "job " << job.id() << " " << job.end_time_unix_ms() << "\n";
  for (const auto& [name, f] : files) s << f.size << " " << f.sha256_hex << " " << name << "\n";
  return s.str();
}

// Whether `dir` holds a complete fetch of `job` whose files are unchanged:
// every file the record lists, and among them every file that any job
// finished since it was added has (kFetchableFiles: a record made by an
// older chute is not complete; for a job too old to have such a file every
// fetch asks again, costing only the transfer, since unchanged files are
// not rewritten).
bool fetched_already(const fs::path& dir, const v1::Job& job) {
  std::ifstream in(dir / kFetchedRecord);
  std::string word, id;
  std::int64_t end = 0;
  if (!(in >> word >> id >> end) || word != "job" || id != job.id() || end != job.end_time_unix_ms()) return false;
  std::set<std::string> names;
  FileRecord f;
  std::string name;
  while (in >> f.size >> f.sha256_hex && in.get() == ' ' && std::getline(in, name)) {
    std::error_code ec;
    if (name.empty() || static_cast<std::int64_t>(fs::file_size(dir / name, ec)) != f.size || ec) return false;
    try {
      if (chute::sha256_file(dir / name).sha256_hex != f.sha256_hex) return false;
    } catch (const std::exception&) {
      return false;
    }
    names.insert(name);
  }
  for (const auto& file : job::kFetchableFiles)
    if (file.kept != job::Kept::kIfAsked && names.count(file.name) == 0) return false;
  return true;
}

// One file being received: written to NAME.part, renamed once complete and
// verified; a file already there with the announced SHA-256 is left alone
// and its chunks dropped.
class Receiver {
 public:
  explicit Receiver(fs::path dir) : dir_(std::move(dir)) {}
  // Throws std::runtime_error.
  void chunk(const v1::ResultChunk& c) {
    if (c.offset() == 0) {
      close();
      const std::string& n = c.file_name();
      if (n.empty() || n.find('/') != std::string::npos || n[0] == '.' || n.find('\0') != std::string::npos ||
          n.size() > 255)
        throw std::runtime_error("bad file name from chuted: '" + printable(n) + "'");
      name_ = n;
      size_ = c.file_size();
      sha_ = c.sha256_hex();
      got_ = 0;
      skip_ = false;
      std::error_code ec;
      if (fs::is_regular_file(dir_ / name_, ec) && static_cast<std::int64_t>(fs::file_size(dir_ / name_, ec)) == size_ &&
          !ec && chute::sha256_file(dir_ / name_).sha256_hex == sha_) {
        skip_ = true;
      } else {
        hash_ = std::make_unique<chute::Sha256>();
        out_.open(dir_ / (name_ + ".part"), std::ios::binary | std::ios::trunc);
        if (!out_) throw std::runtime_error((dir_ / (name_ + ".part")).string() + ": cannot write");
      }
    }
    if (name_.empty() || c.file_name() != name_ || c.offset() != got_)
      throw std::runtime_error("chunks out of order from chuted");
    got_ += static_cast<std::int64_t>(c.data().size());
    if (skip_) return;
    out_.write(c.data().data(), static_cast<std::streamsize>(c.data().size()));
    hash_->update(c.data());
  }
  void close() {
    if (name_.empty()) return;
    files_[name_] = {size_, sha_};
    if (skip_) {
      ++kept_;
      name_.clear();
      return;
    }
    out_.close();
    const fs::path part = dir_ / (name_ + ".part");
    if (!out_) throw std::runtime_error(part.string() + ": write failed");
    const std::string sha = hash_->hex();
    if (got_ != size_ || sha != sha_) {
      fs::remove(part);
      throw std::runtime_error(printable(name_) + ": checksum mismatch (got " + std::to_string(got_) +
                               " bytes, sha256 " + sha + "; expected " + std::to_string(size_) + " bytes, " +
                               printable(sha_) + ")");
    }
    fs::rename(part, dir_ / name_);
    ++written_;
    name_.clear();
  }
  const std::map<std::string, FileRecord>& files() const { return files_; }
  int written() const { return written_; }
  int kept() const { return kept_; }

 private:
  fs::path dir_;
  std::string name_, sha_;
  std::int64_t size_ = 0, got_ = 0;
  bool skip_ = false;
  std::unique_ptr<chute::Sha256> hash_;
  std::ofstream out_;
  std::map<std::string, FileRecord> files_;
  int written_ = 0, kept_ = 0;
};

// Fetches one job into `dir`; returns 0 or the exit status of the failure
// (already reported).
int fetch_job(Remote& remote, const v1::Job& job, const fs::path& dir) {
  const std::string& id = job.id();
  const bool json = remote.options().json;
  try {
    if (fetched_already(dir, job)) {
      if (json) std::printf("{\"job_id\":\"%s\",\"dir\":%s,\"up_to_date\":true}\n", printable(id).c_str(),
                            json_string(dir.string()).c_str());
      else std::printf("%s\n", dir.c_str());
      std::fprintf(stderr, "chute: %s: up to date (fetched in full before)\n", dir.c_str());
      return kExitOk;
    }
    fs::create_directories(dir);
    fs::remove(dir / kFetchedRecord);
    Receiver receiver(dir);
    auto ctx = remote.context(std::max(600.0, remote.options().timeout_seconds));
    v1::FetchResultsRequest req;
    req.set_job_id(id);
    auto reader = remote.stub().FetchResults(ctx.get(), req);
    v1::ResultChunk chunk;
    while (reader->Read(&chunk)) receiver.chunk(chunk);
    const auto status = reader->Finish();
    if (!status.ok()) return remote.fail(status, "fetch " + printable(id));
    receiver.close();
    job::write_file_atomically(dir / kFetchedRecord, record_text(job, receiver.files()));
    if (json)
      std::printf("{\"job_id\":\"%s\",\"dir\":%s,\"files\":%zu,\"written\":%d}\n", printable(id).c_str(),
                  json_string(dir.string()).c_str(), receiver.files().size(), receiver.written());
    else std::printf("%s\n", dir.c_str());
    std::fprintf(stderr, "chute: %s: %zu files, %d written, %d already there\n", dir.c_str(),
                 receiver.files().size(), receiver.written(), receiver.kept());
    std::fflush(stdout);
  } catch (const std::exception& e) {
    print_error("fetch " + printable(id) + ": " + e.what());
    return kExitFailure;
  }
  return kExitOk;
}

int fetch_sweep(Remote& remote, const std::string& id, const std::optional<fs::path>& into) {
  v1::Sweep sweep;
  if (const auto status = get_sweep(remote, id, sweep); !status.ok()) return remote.fail(status, "fetch " + printable(id));
  const fs::path root = into ? *into : fs::path("results") / results_dir_name(sweep.name(), "-" + sweep.id());
  int status = kExitOk, waiting = 0;
  for (const auto& job : sweep.jobs()) {
    if (job.state() != v1::Job::SUCCEEDED) {
      ++waiting;
      std::fprintf(stderr, "chute: %s %s is %s: not fetched\n", printable(job.id()).c_str(),
                   printable(job.name()).c_str(), state_text(job.state()).c_str());
      continue;
    }
    if (const int s = fetch_job(remote, job, root / results_dir_name(job.name())); s != kExitOk) status = s;
  }
  if (waiting > 0) {
    std::fprintf(stderr, "chute: %d of %d jobs of sweep %s not fetched (not SUCCEEDED); fetch again once they are\n",
                 waiting, sweep.jobs_size(), printable(id).c_str());
    if (status == kExitOk) status = kExitFailure;
  }
  return status;
}

}  // namespace

int fetch_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  std::optional<fs::path> into;
  std::vector<std::string> ids;
  const auto parsed = parse_remote_command(args, kUsage, ro, [&] {
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      if (ro.rest[i] == "--into" && i + 1 < ro.rest.size()) {
        into = ro.rest[++i];
        if (into->empty()) throw UsageError("--into needs a directory");
      } else if (ro.rest[i].rfind("--", 0) == 0) throw UsageError("fetch: unknown flag " + ro.rest[i]);
      else ids.push_back(ro.rest[i]);
    }
    if (!ro.help && ids.empty()) throw UsageError("fetch: no job or sweep id given");
    std::size_t sweeps = 0;
    for (const auto& id : ids) sweeps += is_sweep_id(id);
    if (sweeps > 0 && ids.size() > 1 && into)
      throw UsageError("fetch: --into with a sweep id takes that one id only");
  });
  if (parsed) return *parsed;
  Remote remote(ro);
  int status = kExitOk;
  for (const auto& id : ids) {
    if (is_sweep_id(id)) {
      if (const int s = fetch_sweep(remote, id, into); s != kExitOk) status = s;
      continue;
    }
    v1::GetJobRequest get;
    get.set_job_id(id);
    v1::Job job;
    auto ctx = remote.context();
    const auto st = remote.stub().GetJob(ctx.get(), get, &job);
    if (!st.ok()) return remote.fail(st, "fetch " + printable(id));
    const fs::path dir = (into && ids.size() == 1) ? *into
                                                   : into.value_or("results") / results_dir_name(job.name(), "-" + job.id());
    if (const int s = fetch_job(remote, job, dir); s != kExitOk) return s;
  }
  return status;
}

}  // namespace chute::cli
