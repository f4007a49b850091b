// chute fetch ID... [--into DIR]: DIR/<name>-<id>/ (the name with odd
// characters made '_') with spec.json,
// results.h5 and events.jsonl, each checked against its SHA-256 before it
// replaces what is there (so a fetch can be repeated, or retried after a
// failure, safely).
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote.h"
#include "client/remote_commands.h"
#include "client/run_options.h"
#include "client/terminal_text.h"
#include "server/sha256.h"

namespace chute::cli {

namespace fs = std::filesystem;

namespace {

// One file being received: written to NAME.part, renamed once complete and
// verified.
class Receiver {
 public:
  explicit Receiver(fs::path dir) : dir_(std::move(dir)) {}
  // Throws std::runtime_error.
  void chunk(const v1::ResultChunk& c) {
    if (c.offset() == 0) {
      close();
      if (c.file_name().empty() || c.file_name().find('/') != std::string::npos || c.file_name()[0] == '.')
        throw std::runtime_error("bad file name from chuted: '" + c.file_name() + "'");
      name_ = c.file_name();
      size_ = c.file_size();
      sha_ = c.sha256_hex();
      got_ = 0;
      hash_ = std::make_unique<server::Sha256>();
      out_.open(dir_ / (name_ + ".part"), std::ios::binary | std::ios::trunc);
      if (!out_) throw std::runtime_error((dir_ / (name_ + ".part")).string() + ": cannot write");
    }
    if (name_.empty() || c.file_name() != name_ || c.offset() != got_)
      throw std::runtime_error("chunks out of order from chuted");
    out_.write(c.data().data(), static_cast<std::streamsize>(c.data().size()));
    hash_->update(c.data());
    got_ += static_cast<std::int64_t>(c.data().size());
  }
  void close() {
    if (name_.empty()) return;
    out_.close();
    const fs::path part = dir_ / (name_ + ".part");
    if (!out_) throw std::runtime_error(part.string() + ": write failed");
    const std::string sha = hash_->hex();
    if (got_ != size_ || sha != sha_) {
      fs::remove(part);
      throw std::runtime_error(name_ + ": checksum mismatch (got " + std::to_string(got_) + " bytes, sha256 " + sha +
                               "; expected " + std::to_string(size_) + " bytes, " + sha_ + ")");
    }
    fs::rename(part, dir_ / name_);
    files_.push_back(name_ + " " + std::to_string(size_) + " bytes sha256 " + sha);
    name_.clear();
  }
  const std::vector<std::string>& files() const { return files_; }

 private:
  fs::path dir_;
  std::string name_, sha_;
  std::int64_t size_ = 0, got_ = 0;
  std::unique_ptr<server::Sha256> hash_;
  std::ofstream out_;
  std::vector<std::string> files_;
};

// A job's name as a directory name: what is not a letter, digit or one of
// "._=+-" becomes '_'.
std::string dir_name(const std::string& name) {
  std::string out = name.empty() ? "job" : name;
  for (char& c : out)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '=' && c != '+' && c != '-')
      c = '_';
  if (out[0] == '.') out[0] = '_';
  return out;
}

}  // namespace

int fetch_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  fs::path into = "results";
  std::vector<std::string> ids;
  try {
    ro = parse_remote_options(args);
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      if (ro.rest[i] == "--into" && i + 1 < ro.rest.size()) into = ro.rest[++i];
      else if (ro.rest[i].rfind("--", 0) == 0) throw UsageError("fetch: unknown flag " + ro.rest[i]);
      else ids.push_back(ro.rest[i]);
    }
    if (!ro.help && ids.empty()) throw UsageError("fetch: no job id given");
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (ro.help) {
    std::fputs("usage: chute fetch ID... [--into DIR] [REMOTE FLAGS]\n"
               "Writes DIR/<name>-<id>/{spec.json,results.h5,events.jsonl} (DIR default results/),\n"
               "verified against the SHA-256 chuted sends; safe to repeat.\n", stdout);
    std::fputs(kRemoteFlagsUsage, stdout);
    return kExitOk;
  }
  Remote remote(ro);
  for (const auto& id : ids) {
    v1::GetJobRequest get;
    get.set_job_id(id);
    v1::Job job;
    auto ctx = remote.context();
    auto status = remote.stub().GetJob(ctx.get(), get, &job);
    if (!status.ok()) return remote.fail(status, "fetch " + id);
    const fs::path dir = into / (dir_name(job.name()) + "-" + id);
    try {
      fs::create_directories(dir);
      Receiver receiver(dir);
      auto stream_ctx = remote.context(std::max(600.0, ro.timeout_seconds));
      v1::FetchResultsRequest req;
      req.set_job_id(id);
      auto reader = remote.stub().FetchResults(stream_ctx.get(), req);
      v1::ResultChunk chunk;
      while (reader->Read(&chunk)) receiver.chunk(chunk);
      status = reader->Finish();
      if (!status.ok()) return remote.fail(status, "fetch " + id);
      receiver.close();
      if (ro.json) {
        std::printf("{\"job_id\":\"%s\",\"dir\":\"%s\",\"files\":%zu}\n", id.c_str(), dir.c_str(),
                    receiver.files().size());
      } else {
        std::printf("%s\n", printable(dir.string(), 0).c_str());
        for (const auto& f : receiver.files())
          std::fprintf(stderr, "chute: %s/%s\n", printable(dir.string(), 0).c_str(), printable(f).c_str());
      }
    } catch (const std::exception& e) {
      print_error("fetch " + id + ": " + e.what());
      return kExitFailure;
    }
  }
  return kExitOk;
}

}  // namespace chute::cli
