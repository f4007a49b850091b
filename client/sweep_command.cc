// chute sweep SPEC.json --set FIELD=a,b,c [--set ...] [--wait] [--watch]:
// one job per point of the grid, each named for its parameters.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <cstdio>
#include <cstdlib>

#include "client/error_line.h"
#include "client/exit_status.h"
#include "client/remote_commands.h"
#include "client/run_options.h"
#include "client/submit_jobs.h"

namespace chute::cli {

namespace {

const char* const kUsage =
    "usage: chute sweep SPEC.json --set FIELD=V1,V2,... [--set ...] [--wait] [--watch]\n"
    "                   [--owner NAME] [--priority N] [REMOTE FLAGS]\n"
    "Submits one job per combination of the values (the grid of all --set),\n"
    "FIELD a spec field path such as contact.kn_mg_per_d or angle_deg; each\n"
    "job is named NAME-FIELD=V-... after the spec's name and its values.\n";

struct Axis {
  std::string field;
  std::vector<std::string> values;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto at = s.find(sep, start);
    out.push_back(s.substr(start, at - start));
    if (at == std::string::npos) return out;
    start = at + 1;
  }
}

// Sets the scalar field at `path` (dot-separated) from text. Throws UsageError.
void set_field(google::protobuf::Message& root, const std::string& path, const std::string& text) {
  using google::protobuf::FieldDescriptor;
  google::protobuf::Message* m = &root;
  const auto parts = split(path, '.');
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const FieldDescriptor* f = m->GetDescriptor()->FindFieldByName(parts[i]);
    if (!f || f->is_repeated()) throw UsageError("--set " + path + ": no such field");
    const auto* r = m->GetReflection();
    if (i + 1 < parts.size()) {
      if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) throw UsageError("--set " + path + ": no such field");
      m = r->MutableMessage(m, f);
      continue;
    }
    char* end = nullptr;
    const auto bad = [&] { return UsageError("--set " + path + "=" + text + ": not a valid value"); };
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE: {
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || *end) throw bad();
        r->SetDouble(m, f, v);
        break;
      }
      case FieldDescriptor::CPPTYPE_FLOAT: {
        const float v = std::strtof(text.c_str(), &end);
        if (text.empty() || *end) throw bad();
        r->SetFloat(m, f, v);
        break;
      }
      case FieldDescriptor::CPPTYPE_INT32:
      case FieldDescriptor::CPPTYPE_INT64:
      case FieldDescriptor::CPPTYPE_UINT32:
      case FieldDescriptor::CPPTYPE_UINT64: {
        const long long v = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || *end) throw bad();
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_INT32) r->SetInt32(m, f, static_cast<std::int32_t>(v));
        else if (f->cpp_type() == FieldDescriptor::CPPTYPE_INT64) r->SetInt64(m, f, v);
        else if (f->cpp_type() == FieldDescriptor::CPPTYPE_UINT32) r->SetUInt32(m, f, static_cast<std::uint32_t>(v));
        else r->SetUInt64(m, f, static_cast<std::uint64_t>(v));
        break;
      }
      case FieldDescriptor::CPPTYPE_BOOL:
        if (text != "true" && text != "false") throw bad();
        r->SetBool(m, f, text == "true");
        break;
      case FieldDescriptor::CPPTYPE_STRING:
        r->SetString(m, f, text);
        break;
      case FieldDescriptor::CPPTYPE_ENUM: {
        const auto* v = f->enum_type()->FindValueByName(text);
        if (!v) throw bad();
        r->SetEnum(m, f, v);
        break;
      }
      default:
        throw UsageError("--set " + path + ": not a scalar field");
    }
  }
}

}  // namespace

int sweep_command(const std::vector<std::string>& args) {
  RemoteOptions ro;
  SubmitFlags flags;
  std::string path;
  std::vector<Axis> axes;
  try {
    ro = parse_remote_options(args);
    for (std::size_t i = 0; i < ro.rest.size(); ++i) {
      const std::string& a = ro.rest[i];
      if (a == "--wait") flags.wait = true;
      else if (a == "--watch") flags.watch = true;
      else if (a == "--owner" && i + 1 < ro.rest.size()) flags.owner = ro.rest[++i];
      else if (a == "--priority" && i + 1 < ro.rest.size()) flags.priority = parse_priority(ro.rest[++i]);
      else if (a == "--set" && i + 1 < ro.rest.size()) {
        const std::string& kv = ro.rest[++i];
        const auto eq = kv.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == kv.size())
          throw UsageError("--set " + kv + ": expected FIELD=V1,V2,...");
        axes.push_back({kv.substr(0, eq), split(kv.substr(eq + 1), ',')});
      } else if (a.rfind("--", 0) == 0) throw UsageError("sweep: unknown flag or missing value: " + a);
      else if (path.empty()) path = a;
      else throw UsageError("sweep: one SPEC.json only");
    }
    if (!ro.help && (path.empty() || axes.empty())) throw UsageError("sweep: needs SPEC.json and at least one --set");
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  }
  if (ro.help) {
    std::fputs(kUsage, stdout);
    std::fputs(kRemoteFlagsUsage, stdout);
    return kExitOk;
  }
  std::vector<v1::JobSpec> specs;
  try {
    const v1::JobSpec base = read_spec_file(path);
    std::vector<std::size_t> index(axes.size(), 0);
    for (;;) {
      v1::JobSpec spec = base;
      std::string name = base.name().empty() ? "sweep" : base.name();
      for (std::size_t a = 0; a < axes.size(); ++a) {
        set_field(spec, axes[a].field, axes[a].values[index[a]]);
        const auto dot = axes[a].field.rfind('.');
        name += "-" + axes[a].field.substr(dot == std::string::npos ? 0 : dot + 1) + "=" + axes[a].values[index[a]];
      }
      spec.set_name(name);
      specs.push_back(std::move(spec));
      std::size_t a = axes.size();
      while (a > 0 && ++index[a - 1] == axes[a - 1].values.size()) index[--a] = 0;
      if (a == 0) break;
    }
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitUsage;
  }
  Remote remote(ro);
  return submit_and_follow(remote, specs, flags);
}

}  // namespace chute::cli
