// A few thousand malformed and hostile requests against a real chuted:
// random values in random fields of the spec (NaN, infinities, negative and
// huge numbers, unknown enum values), huge strings, path-like ids and names,
// and raw bytes as the payload of every method. Each one gets a proper
// status code (never INTERNAL for a well-formed message, never a hang); the
// daemon stays up and usable; and nothing is written outside its data
// directory. Seeded: the seed is printed and CHUTE_FUZZ_SEED replays it
// (CHUTE_FUZZ_REQUESTS sets the number of requests).
#include <gtest/gtest.h>
#include <grpcpp/generic/generic_stub.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "grpc/health/v1/health.grpc.pb.h"
#include "tests/chuted_harness.h"
#include "tests/service_specs.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using namespace test_support;
namespace fs = std::filesystem;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using Rng = std::mt19937_64;

std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

int uniform(Rng& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }
bool chance(Rng& rng, double p) { return std::uniform_real_distribution<double>(0, 1)(rng) < p; }

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kDoubles[] = {kNaN, -kNaN, kInf, -kInf, 0.0, -0.0, -1.0, 1e308, -1e308,
                           std::numeric_limits<double>::max(), std::numeric_limits<double>::min(),
                           std::numeric_limits<double>::denorm_min(), 1e-300, 0.5, 2.0};
const std::int64_t kInts[] = {0, -1, 1, std::numeric_limits<std::int32_t>::min(),
                              std::numeric_limits<std::int32_t>::max(), 100000001, -100000000,
                              std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()};
const char* const kPaths[] = {"../../x", "../../../../../../../../tmp/chute-fuzz-x", "/etc/passwd",
                              "/dev/zero", "/dev/urandom", "/dev/stdin", "/", ".", "..", "%00", "%2e%2e%2fx",
                              "jobs/../../x", "chuted.lock", "jobs.db", "*", "j0000000000", "-", " ",
                              "x\ny", "\t", ""};

std::string long_string(std::size_t n) {
  std::string s(n, 'a');
  for (std::size_t i = 0; i < n; i += 997) s[i] = static_cast<char>('0' + i % 10);
  s.replace(0, std::min<std::size_t>(7, n), "../../x", std::min<std::size_t>(7, n));
  return s;
}

double hostile_double(Rng& rng) {
  switch (uniform(rng, 0, 2)) {
    case 0: return kDoubles[uniform(rng, 0, std::size(kDoubles) - 1)];
    case 1: {  // any bit pattern: NaN payloads, denormals, anything
      const std::uint64_t bits = rng();
      double d;
      std::memcpy(&d, &bits, sizeof d);
      return d;
    }
    default:  // plausible magnitudes, either sign, small enough to stay cheap
      return std::uniform_real_distribution<double>(-100.0, 100.0)(rng);
  }
}

std::int64_t hostile_int(Rng& rng) {
  if (chance(rng, 0.6)) return kInts[uniform(rng, 0, std::size(kInts) - 1)];
  return uniform(rng, -1000, 1000);
}

// Valid UTF-8 (protobuf strings must be), anything else goes.
std::string hostile_string(Rng& rng) {
  switch (uniform(rng, 0, 5)) {
    case 0:
    case 1: return kPaths[uniform(rng, 0, std::size(kPaths) - 1)];
    case 2: return std::string("a\0b/../x", 8);  // an embedded NUL
    case 3: {  // random code points, controls and NUL included
      std::string s;
      const int n = uniform(rng, 0, 64);
      for (int i = 0; i < n; ++i) {
        char32_t c = static_cast<char32_t>(uniform(rng, 0, 0x10FFFF));
        if (c >= 0xD800 && c <= 0xDFFF) c = 0xFFFD;  // surrogates are not UTF-8
        if (c < 0x80) {
          s += static_cast<char>(c);
        } else if (c < 0x800) {
          s += static_cast<char>(0xC0 | (c >> 6));
          s += static_cast<char>(0x80 | (c & 0x3F));
        } else if (c < 0x10000) {
          s += static_cast<char>(0xE0 | (c >> 12));
          s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
          s += static_cast<char>(0x80 | (c & 0x3F));
        } else {
          s += static_cast<char>(0xF0 | (c >> 18));
          s += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
          s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
          s += static_cast<char>(0x80 | (c & 0x3F));
        }
      }
      return s;
    }
    case 4: {  // long: a kilobyte to 64 kB, now and then 1 to 10 MB
      return long_string(chance(rng, 0.05) ? static_cast<std::size_t>(uniform(rng, 1, 10)) << 20
                                           : static_cast<std::size_t>(uniform(rng, 1 << 10, 1 << 16)));
    }
    default: return "";
  }
}

// Sets one random field (at any depth) of `m` to a hostile value; appends
// what it did to `what`.
void mutate(Message& m, Rng& rng, std::string& what, const std::string& prefix = "") {
  const auto* d = m.GetDescriptor();
  const FieldDescriptor* f = d->field(uniform(rng, 0, d->field_count() - 1));
  const auto* r = m.GetReflection();
  const std::string name = prefix + f->name();
  if (f->is_repeated()) {  // only ListJobsRequest.states here
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_ENUM)
      for (int i = uniform(rng, 1, 5); i > 0; --i) r->AddEnumValue(&m, f, static_cast<int>(hostile_int(rng)));
    what += name + "=[...] ";
    return;
  }
  char buf[64];
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_MESSAGE:
      mutate(*r->MutableMessage(&m, f), rng, what, name + ".");
      return;
    case FieldDescriptor::CPPTYPE_DOUBLE: {
      const double v = hostile_double(rng);
      r->SetDouble(&m, f, v);
      std::snprintf(buf, sizeof buf, "%.17g", v);
      what += name + "=" + buf + " ";
      return;
    }
    case FieldDescriptor::CPPTYPE_FLOAT:
      r->SetFloat(&m, f, static_cast<float>(hostile_double(rng)));
      break;
    case FieldDescriptor::CPPTYPE_INT32: {
      const auto v = static_cast<std::int32_t>(hostile_int(rng));
      r->SetInt32(&m, f, v);
      what += name + "=" + std::to_string(v) + " ";
      return;
    }
    case FieldDescriptor::CPPTYPE_INT64: {
      const auto v = hostile_int(rng);
      r->SetInt64(&m, f, v);
      what += name + "=" + std::to_string(v) + " ";
      return;
    }
    case FieldDescriptor::CPPTYPE_UINT32:
      r->SetUInt32(&m, f, static_cast<std::uint32_t>(rng()));
      break;
    case FieldDescriptor::CPPTYPE_UINT64:
      r->SetUInt64(&m, f, rng());
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      r->SetBool(&m, f, chance(rng, 0.5));
      break;
    case FieldDescriptor::CPPTYPE_ENUM: {  // open enums: unknown numbers too
      const int v = static_cast<int>(hostile_int(rng) % 16);
      r->SetEnumValue(&m, f, v);
      what += name + "=" + std::to_string(v) + " ";
      return;
    }
    case FieldDescriptor::CPPTYPE_STRING: {
      const std::string v = hostile_string(rng);
      r->SetString(&m, f, v);
      what += name + "=\"" + (v.size() > 40 ? v.substr(0, 20) + "...(" + std::to_string(v.size()) + " bytes)" : v) +
              "\" ";
      return;
    }
  }
  what += name + "=? ";
}

// Every singular field below `d` (at any depth), as the fields leading to it.
using FieldPath = std::vector<const FieldDescriptor*>;
void leaves(const google::protobuf::Descriptor* d, const FieldPath& prefix, std::vector<FieldPath>& out) {
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->is_repeated()) continue;
    FieldPath p = prefix;
    p.push_back(f);
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) leaves(f->message_type(), p, out);
    else out.push_back(p);
  }
}

// Each fixed hostile value of the field's type, set into `m` by the
// returned setters (with a description).
using Setter = std::function<void(Message&)>;
std::vector<std::pair<std::string, Setter>> fixed_values(const FieldDescriptor* f) {
  std::vector<std::pair<std::string, Setter>> out;
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_DOUBLE:
      for (double v : kDoubles) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.17g", v);
        out.emplace_back(buf, [f, v](Message& m) { m.GetReflection()->SetDouble(&m, f, v); });
      }
      break;
    case FieldDescriptor::CPPTYPE_INT32:
    case FieldDescriptor::CPPTYPE_INT64:
      for (std::int64_t v : kInts)
        out.emplace_back(std::to_string(v), [f, v](Message& m) {
          if (f->cpp_type() == FieldDescriptor::CPPTYPE_INT32)
            m.GetReflection()->SetInt32(&m, f, static_cast<std::int32_t>(v));
          else
            m.GetReflection()->SetInt64(&m, f, v);
        });
      break;
    case FieldDescriptor::CPPTYPE_UINT32:
      for (std::uint32_t v : {0u, 0xFFFFFFFFu})
        out.emplace_back(std::to_string(v), [f, v](Message& m) { m.GetReflection()->SetUInt32(&m, f, v); });
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      for (bool v : {false, true})
        out.emplace_back(v ? "true" : "false", [f, v](Message& m) { m.GetReflection()->SetBool(&m, f, v); });
      break;
    case FieldDescriptor::CPPTYPE_ENUM:
      for (int v : {-1, 3, 99, std::numeric_limits<int>::max()})
        out.emplace_back(std::to_string(v), [f, v](Message& m) { m.GetReflection()->SetEnumValue(&m, f, v); });
      break;
    case FieldDescriptor::CPPTYPE_STRING: {
      std::vector<std::string> values(std::begin(kPaths), std::end(kPaths));
      values.emplace_back("a\0b/../x", 8);
      values.push_back(long_string(1 << 20));
      values.push_back(long_string(5 << 20));
      for (auto& v : values) {
        const std::string label = v.size() > 40 ? std::to_string(v.size()) + " bytes" : "\"" + v + "\"";
        out.emplace_back(label, [f, v](Message& m) { m.GetReflection()->SetString(&m, f, v); });
      }
      break;
    }
    default:
      break;
  }
  return out;
}

// Bytes that are not a well-formed message: random, truncated varints,
// lengths past the end, strings that are not UTF-8, nesting past the
// parser's depth limit.
std::string garbage(Rng& rng) {
  switch (uniform(rng, 0, 4)) {
    case 0: {
      std::string s(static_cast<std::size_t>(uniform(rng, 1, 4096)), '\0');
      for (auto& c : s) c = static_cast<char>(rng());
      return s;
    }
    case 1: return std::string("\x08\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff", 11);  // varint too long
    case 2: return std::string("\x0a\xff\xff\xff\x7f" "abc", 8);                      // length past the end
    case 3: return std::string("\x0a\x04\xff\xfe\xc0\x80", 6);                       // field 1 not UTF-8
    default: return std::string(20000, '\x12');  // field 2, length 18, field 2, ...
  }
}

const char* const kMethods[] = {"SubmitJob", "GetJob", "ListJobs", "CancelJob", "WatchJob", "FetchResults"};

// A raw call: `payload` as the request of `method`; its status.
grpc::Status raw_call(grpc::GenericStub& stub, const std::string& token, const std::string& method,
                      const std::string& payload) {
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer " + token);
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::Slice slice(payload);
  grpc::ByteBuffer request(&slice, 1), response;
  grpc::CompletionQueue cq;
  auto call = stub.PrepareUnaryCall(&ctx, method, request, &cq);
  call->StartCall();
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  return status;
}

// Every file and folder under `root` but `skip`, with size and mtime.
std::map<std::string, std::tuple<bool, std::uintmax_t, long long>> tree(const fs::path& root, const fs::path& skip) {
  std::map<std::string, std::tuple<bool, std::uintmax_t, long long>> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    if (it->path() == skip) {
      it.disable_recursion_pending();
      continue;
    }
    const bool dir = it->is_directory();
    out[it->path().string()] = {dir, dir ? 0 : it->file_size(),
                                static_cast<long long>(it->last_write_time().time_since_epoch().count())};
  }
  return out;
}

using Code = grpc::StatusCode;

TEST(ChutedFuzz, HostileRequestsGetProperCodesAndTheDaemonStaysUp) {
  const std::uint64_t seed = env_or("CHUTE_FUZZ_SEED", std::random_device{}());
  const int requests = static_cast<int>(env_or("CHUTE_FUZZ_REQUESTS", 3000));
  std::printf("fuzz test: seed %llu (CHUTE_FUZZ_SEED replays it), %d requests\n",
              static_cast<unsigned long long>(seed), requests);
  RecordProperty("seed", std::to_string(seed));
  Rng rng(seed);

  // The daemon runs in a working directory three levels down a tree the
  // test watches, so that a relative path such as ../../x would land in it.
  TempDir dir;
  const fs::path data = dir / "data";
  const fs::path cwd = dir / "a" / "b" / "c";
  fs::create_directories(cwd);
  const fs::path test_cwd = fs::current_path();
  fs::current_path(cwd);
  // As deployed: with tokens. Every request carries a user's token but
  // those of one kind, which carry hostile ones.
  const std::string token = "fuzz-token-0123456789abcdef";
  Chuted d(data, {"--workers", "1"}, with_tokens({{"fuzzer", "user", token}}));
  const auto user_stub = d.stub_for(token);
  v1::ChuteService::Stub& user = *user_stub;
  fs::current_path(test_cwd);
  // A finished and a cancelled job, for the calls that need a real id.
  v1::Job done, cancelled;
  ASSERT_TRUE(submit(user, quick_spec(), &done).ok());
  ASSERT_EQ(wait_terminal(user, done.id()).state(), v1::Job::SUCCEEDED);
  ASSERT_TRUE(submit(user, slow_spec(), &cancelled).ok());
  {
    v1::CancelJobRequest req;
    req.set_job_id(cancelled.id());
    v1::Job j;
    auto ctx = deadline_context();
    ASSERT_TRUE(user.CancelJob(ctx.get(), req, &j).ok());
    ASSERT_EQ(wait_terminal(user, cancelled.id()).state(), v1::Job::CANCELLED);
  }
  const auto before = tree(dir.path(), data);

  grpc::GenericStub generic(d.channel());
  std::map<std::string, std::map<int, int>> codes;  // kind -> code -> count
  std::vector<std::string> failures;
  int accepted = 0, stream_retries = 0;
  const auto start = std::chrono::steady_clock::now();
  auto check = [&](const std::string& kind, const std::string& what, const grpc::Status& s,
                   std::initializer_list<Code> allowed) {
    ++codes[kind][s.error_code()];
    for (Code c : allowed)
      if (s.error_code() == c) return;
    failures.push_back(kind + " " + what.substr(0, 300) + " -> " + std::to_string(s.error_code()) + " " +
                       s.error_message().substr(0, 200));
  };
  // Codes a well-formed request may get: it is answered on its merits.
  // RESOURCE_EXHAUSTED: gRPC's 4 MB limit on a message; ALREADY_EXISTS: a
  // hostile request_id used before with another spec; PERMISSION_DENIED:
  // an owner that is not the token's user.
  const std::initializer_list<Code> kAnswered = {Code::OK,
                                                 Code::INVALID_ARGUMENT,
                                                 Code::NOT_FOUND,
                                                 Code::FAILED_PRECONDITION,
                                                 Code::RESOURCE_EXHAUSTED,
                                                 Code::ALREADY_EXISTS,
                                                 Code::PERMISSION_DENIED};
  auto hostile_id = [&] {
    if (chance(rng, 0.1)) return chance(rng, 0.5) ? done.id() : cancelled.id();
    return hostile_string(rng);
  };

  int sent = 0;
  auto base_submit = [&] {
    v1::SubmitJobRequest req;
    req.set_request_id("fuzz-" + std::to_string(seed) + "-" + std::to_string(sent));
    req.set_owner("fuzzer");
    *req.mutable_spec() = quick_spec();
    return req;
  };
  auto do_submit = [&](const v1::SubmitJobRequest& req, const std::string& what) {
    v1::SubmitJobResponse resp;
    auto ctx = deadline_context(10);
    const auto s = user.SubmitJob(ctx.get(), req, &resp);
    check("SubmitJob", what, s, kAnswered);
    if (s.ok() && resp.created()) {
      // Whatever was accepted must not hold the worker: cancel it.
      ++accepted;
      v1::CancelJobRequest cancel;
      cancel.set_job_id(resp.job().id());
      v1::Job j;
      auto c = deadline_context();
      check("CancelJob(accepted)", resp.job().id(), user.CancelJob(c.get(), cancel, &j), {Code::OK});
    }
  };
  // On a loaded machine a stream is now and then cut by the transport
  // (UNAVAILABLE "Transport closed", about one run in three with three fuzz
  // runs at once; the daemon stays up and answers the next call; the cause
  // in gRPC's HTTP/2 layer is not found yet). A client resumes a cut watch
  // (chute watch does) or repeats a cut fetch (chute fetch is safe to
  // repeat); the second call must get a proper answer.
  auto resumed_if_cut = [&](const std::function<grpc::Status()>& call) {
    grpc::Status s = call();
    if (s.error_code() == Code::UNAVAILABLE) {
      ++stream_retries;
      s = call();
    }
    return s;
  };
  bool alive = true;
  // After a transport cut (above) the channel reconnects, and
  // a check sent meanwhile fails at once; so a failed check is asked once
  // more, waiting for the channel (a daemon that is gone still fails it).
  auto health_check = [&] {
    if (++sent % 100 == 0 && !serving(d.channel()) && !serving(d.channel(), 10, true)) {
      const std::string log = d.log();
      ADD_FAILURE() << "chuted stopped serving after request " << sent << " (seed " << seed
                    << "); the end of its log:\n"
                    << log.substr(log.size() > 4000 ? log.size() - 4000 : 0);
      alive = false;
    }
  };

  // First every field of a submit with each fixed hostile value of its type,
  std::vector<FieldPath> fields;
  leaves(v1::SubmitJobRequest::descriptor(), {}, fields);
  for (const auto& path : fields) {
    for (const auto& [label, set] : fixed_values(path.back())) {
      if (!alive) break;
      v1::SubmitJobRequest req = base_submit();
      Message* m = &req;
      std::string name;
      for (std::size_t k = 0; k + 1 < path.size(); ++k) {
        m = m->GetReflection()->MutableMessage(m, path[k]);
        name += path[k]->name() + ".";
      }
      set(*m);
      do_submit(req, name + path.back()->name() + "=" + label);
      health_check();
    }
  }
  const int systematic = sent;
  // then random requests of every kind.
  for (int i = systematic; i < requests && alive; ++i) {
    const int kind = uniform(rng, 0, 99);
    std::string what;
    if (kind < 40) {
      v1::SubmitJobRequest req = base_submit();
      if (chance(rng, 0.03)) req.clear_spec();
      for (int m = uniform(rng, 1, 4); m > 0; --m) mutate(req, rng, what);
      do_submit(req, what);
    } else if (kind < 50) {
      v1::GetJobRequest req;
      req.set_job_id(hostile_id());
      what = req.job_id().substr(0, 40);
      v1::Job job;
      auto ctx = deadline_context(10);
      check("GetJob", what, user.GetJob(ctx.get(), req, &job), kAnswered);
    } else if (kind < 55) {
      v1::CancelJobRequest req;
      req.set_job_id(hostile_id());
      what = req.job_id().substr(0, 40);
      v1::Job job;
      auto ctx = deadline_context(10);
      check("CancelJob", what, user.CancelJob(ctx.get(), req, &job), kAnswered);
    } else if (kind < 62) {
      v1::WatchJobRequest req;
      req.set_job_id(hostile_id());
      req.set_after_seq(chance(rng, 0.5) ? hostile_int(rng) : 0);
      what = req.job_id().substr(0, 40) + " after " + std::to_string(req.after_seq());
      const grpc::Status s = resumed_if_cut([&] {
        grpc::Status status;
        watch_all(user, req.job_id(), req.after_seq(), 10, &status);
        return status;
      });
      check("WatchJob", what, s, kAnswered);
    } else if (kind < 67) {
      v1::FetchResultsRequest req;
      req.set_job_id(hostile_id());
      what = req.job_id().substr(0, 40);
      const grpc::Status s = resumed_if_cut([&] {
        auto ctx = deadline_context(10);
        auto reader = user.FetchResults(ctx.get(), req);
        v1::ResultChunk chunk;
        while (reader->Read(&chunk)) {
        }
        return reader->Finish();
      });
      check("FetchResults", what, s, kAnswered);
    } else if (kind < 74) {
      v1::ListJobsRequest req;
      for (int m = uniform(rng, 1, 3); m > 0; --m) mutate(req, rng, what);
      v1::ListJobsResponse resp;
      auto ctx = deadline_context(10);
      check("ListJobs", what, user.ListJobs(ctx.get(), req, &resp), kAnswered);
    } else if (kind < 77) {
      // A hostile token (printable, as gRPC metadata must be): refused
      // before anything else.
      const std::string tokens[] = {"", "Bearer", "Bearer ", "Basic Zm9vOmJhcg==", "Bearer " + token + "x",
                                    "Bearer ../../x", "bearer " + token, "Bearer " + std::string(4000, 'A'),
                                    "Bearer " + token.substr(0, token.size() - 1)};
      const std::string& bad = tokens[uniform(rng, 0, std::size(tokens) - 1)];
      what = "authorization: " + bad.substr(0, 40) + " (" + std::to_string(bad.size()) + " bytes)";
      v1::GetJobRequest req;
      req.set_job_id(done.id());
      v1::Job job;
      auto ctx = deadline_context(10);
      if (!bad.empty()) ctx->AddMetadata("authorization", bad);
      // RESOURCE_EXHAUSTED: gRPC's own limit on the size of headers.
      check("GetJob(bad token)", what, d.stub().GetJob(ctx.get(), req, &job),
            {Code::UNAUTHENTICATED, Code::RESOURCE_EXHAUSTED});
    } else {
      // Not a message at all, to a method of the service or to none.
      const bool unknown = chance(rng, 0.1);
      const std::string method = std::string("/chute.v1.ChuteService/") +
                                 (unknown ? "NoSuchMethod" : kMethods[uniform(rng, 0, std::size(kMethods) - 1)]);
      const std::string payload = garbage(rng);
      what = method + " with " + std::to_string(payload.size()) + " bytes";
      check("raw bytes", what, raw_call(generic, token, method, payload),
            {Code::INTERNAL, Code::INVALID_ARGUMENT, Code::UNIMPLEMENTED, Code::OK, Code::NOT_FOUND,
             Code::RESOURCE_EXHAUSTED, Code::ALREADY_EXISTS, Code::PERMISSION_DENIED});
    }
    health_check();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(alive);

  for (std::size_t i = 0; i < failures.size() && i < 30; ++i) ADD_FAILURE() << failures[i];
  EXPECT_TRUE(failures.empty()) << failures.size() << " request(s) got an improper code (seed " << seed << ")";
  for (const auto& [kind, by_code] : codes) {
    std::string line;
    for (const auto& [code, n] : by_code) line += " code " + std::to_string(code) + ": " + std::to_string(n) + ";";
    std::printf("  %-20s%s\n", kind.c_str(), line.c_str());
  }
  std::printf("fuzz test: %d requests (%d one field at a time, the rest random) in %.1f s, %d submits accepted "
              "(and cancelled), %d stream(s) cut by the transport and resumed\n",
              sent, systematic, seconds, accepted, stream_retries);
  RecordProperty("requests", sent);

  // Still usable: the jobs list pages, a new job runs to the end.
  ASSERT_TRUE(serving(d.channel()));
  for (v1::ListJobsRequest req;;) {
    v1::ListJobsResponse resp;
    auto ctx = deadline_context();
    const auto s = user.ListJobs(ctx.get(), req, &resp);
    ASSERT_TRUE(s.ok()) << "ListJobs after the fuzzing: " << s.error_code() << " " << s.error_message();
    if (resp.next_page_token().empty()) break;
    req.set_page_token(resp.next_page_token());
  }
  v1::Job last;
  ASSERT_TRUE(submit(user, quick_spec(), &last).ok());
  EXPECT_EQ(wait_terminal(user, last.id()).state(), v1::Job::SUCCEEDED);
  const auto r = d.terminate();
  EXPECT_EQ(r.exit_status, 0) << r.err.substr(0, 2000);

  // Nothing was written outside the data directory.
  const auto after = tree(dir.path(), data);
  for (const auto& [path, entry] : after)
    EXPECT_TRUE(before.count(path) && before.at(path) == entry) << "written outside the data directory: " << path;
  for (const auto& [path, entry] : before) EXPECT_TRUE(after.count(path)) << "removed: " << path;
  EXPECT_FALSE(fs::exists("/tmp/chute-fuzz-x"));
}

}  // namespace
}  // namespace chute
