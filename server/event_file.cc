#include "jobs/atomic_file.h"
#include "server/event_file.h"

#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace chute::server {

namespace fs = std::filesystem;

namespace {

bool parse_line(const std::string& line, v1::JobEvent& e) {
  google::protobuf::util::JsonParseOptions opts;
  opts.ignore_unknown_fields = true;
  return google::protobuf::util::JsonStringToMessage(line, &e, opts).ok();
}


}  // namespace

EventFileWriter::EventFileWriter(const fs::path& job_dir) {
  const fs::path path = job_dir / job::kRunEventsFile;
  // Keep the whole, well-numbered lines of earlier runs; cut the rest.
  std::int64_t keep = 0;
  {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    std::int64_t pos = 0;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // no newline: torn
      v1::JobEvent e;
      if (!parse_line(line, e) || e.seq() != seq_ + 1) break;
      seq_ = e.seq();
      pos += static_cast<std::int64_t>(line.size()) + 1;
      keep = pos;
    }
  }
  if (fs::exists(path) && static_cast<std::int64_t>(fs::file_size(path)) != keep) fs::resize_file(path, keep);
  file_ = std::fopen(path.c_str(), "ab");
  if (!file_) throw std::runtime_error(path.string() + ": cannot open for appending");
}

EventFileWriter::~EventFileWriter() {
  if (file_) std::fclose(file_);
}

void EventFileWriter::append(v1::JobEvent event) {
  event.set_seq(seq_ + 1);
  google::protobuf::util::JsonPrintOptions po;
  po.preserve_proto_field_names = true;
  std::string json;
  (void)google::protobuf::util::MessageToJsonString(event, &json, po);
  json += '\n';
  if (std::fwrite(json.data(), 1, json.size(), file_) != json.size() || std::fflush(file_) != 0 ||
      ::fdatasync(fileno(file_)) != 0)
    throw std::runtime_error(std::string(job::kRunEventsFile) + ": cannot append");
  ++seq_;
}

EventFileReader::EventFileReader(fs::path job_dir) : dir_(std::move(job_dir)) {}

std::vector<v1::JobEvent> EventFileReader::read_new() {
  std::vector<v1::JobEvent> out;
  std::ifstream in(dir_ / job::kRunEventsFile, std::ios::binary);
  if (!in) return out;
  in.seekg(offset_);
  if (!in) return out;
  std::string line;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // not whole yet
    v1::JobEvent e;
    if (!parse_line(line, e) || e.seq() != seq_ + 1) break;
    seq_ = e.seq();
    offset_ += static_cast<std::int64_t>(line.size()) + 1;
    out.push_back(std::move(e));
  }
  return out;
}

void EventFileReader::load_cursor() {
  std::ifstream in(dir_ / job::kRunEventsCursorFile);
  std::int64_t offset = 0, seq = 0;
  if (in >> offset >> seq && offset >= 0 && seq >= 0) {
    offset_ = offset;
    seq_ = seq;
  }
}

void EventFileReader::save_cursor() const {
  job::write_file_atomically(dir_ / job::kRunEventsCursorFile, std::to_string(offset_) + " " + std::to_string(seq_) + "\n");
}

void write_run_outcome(const fs::path& job_dir, const std::string& kind, const std::string& reason) {
  job::write_file_atomically(job_dir / job::kRunOutcomeFile, kind + "\n" + reason);
}

RunOutcome read_run_outcome(const fs::path& job_dir) {
  RunOutcome o;
  std::ifstream in(job_dir / job::kRunOutcomeFile, std::ios::binary);
  if (!in || !std::getline(in, o.kind)) return {};
  std::stringstream rest;
  rest << in.rdbuf();
  o.reason = rest.str();
  if (o.kind != "finished" && o.kind != "stopped" && o.kind != "failed") return {};
  return o;
}

}  // namespace chute::server
