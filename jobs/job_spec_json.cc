#include "jobs/job_spec_json.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>

#include <regex>
#include <stdexcept>
#include <string>

#include "jobs/spec_error.h"

namespace chute::job {

namespace {

namespace pb = google::protobuf;

// What a JSON value must look like for a field of the given protobuf type,
// as protobuf's parser names it ("TYPE_INT32", or an enum's type URL).
std::string expected_value(const std::string& type) {
  if (type == "TYPE_INT32") return "an integer in [-2147483648, 2147483647]";
  if (type == "TYPE_UINT32") return "an integer in [0, 4294967295]";
  if (type == "TYPE_DOUBLE") return "a number (or \"NaN\", \"Infinity\" as strings)";
  if (type == "TYPE_STRING") return "a string";
  if (type == "TYPE_BOOL") return "true or false";
  const std::string url_prefix = "type.googleapis.com/";
  if (type.starts_with(url_prefix)) {
    const std::string name = type.substr(url_prefix.size());
    if (const pb::EnumDescriptor* e = pb::DescriptorPool::generated_pool()->FindEnumTypeByName(name)) {
      std::string names;
      for (int i = 0; i < e->value_count(); ++i) names += (i ? ", " : "") + e->value(i)->name();
      return "one of " + names;
    }
    if (pb::DescriptorPool::generated_pool()->FindMessageTypeByName(name)) return "a JSON object";
  }
  return type;
}

std::string dotted(const std::string& parent, const std::string& name) {
  return parent.empty() ? name : parent + "." + name;
}

// Protobuf's messages carry the field path in parentheses and, for syntax
// errors, a copy of the offending line and a caret on further lines. The
// CLI prints errors as one line, so rewrite the ones we know and flatten
// the rest.
std::string describe_parse_error(const std::string& message) {
  static const std::regex unknown_field(R"(^(?:\(([^)]*)\) )?(.+): Cannot find field\.$)");
  static const std::regex bad_value(R"(^\(([^)]*)\): invalid value (.*) for type (\S+)$)");
  static const std::regex oneof_twice(
      R"(^\(([^)]*)\): invalid value oneof field '(\w+)' is already set\. Cannot set '(\w+)' for type oneof$)");
  std::smatch m;
  if (std::regex_match(message, m, unknown_field))
    return "unknown field " + dotted(m[1], m[2]) + " (field names are as in job_spec.proto)";
  // Before bad_value, whose pattern matches this message too.
  if (std::regex_match(message, m, oneof_twice))
    return dotted(m[1], m[3]) + ": only one field of '" + std::string(m[2]) + "' may be given";
  if (std::regex_match(message, m, bad_value))
    return std::string(m[1]) + ": invalid value " + std::string(m[2]) + ", expected " +
           expected_value(m[3]);
  if (message.find("Root element must be a message") != std::string::npos)
    return "the job spec must be a JSON object";

  // A syntax error: "<what>\n<line of input>\n<caret>".
  const std::size_t end_first = message.find('\n');
  std::string text = "invalid JSON: " + message.substr(0, end_first);
  if (end_first != std::string::npos) {
    const std::size_t end_snippet = message.find('\n', end_first + 1);
    std::string snippet = message.substr(end_first + 1, end_snippet - end_first - 1);
    const std::size_t first = snippet.find_first_not_of(" \t");
    if (first != std::string::npos)
      text += " near '" + snippet.substr(first, snippet.find_last_not_of(" \t") - first + 1) + "'";
  }
  return text;
}

}  // namespace

chute::v1::JobSpec parse_job_spec_json(std::string_view json) {
  pb::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  chute::v1::JobSpec spec;
  const pb::util::Status status = pb::util::JsonStringToMessage(json, &spec, options);
  if (!status.ok()) throw SpecParseError(describe_parse_error(std::string(status.message())));
  return spec;
}

std::string job_spec_to_json(const chute::v1::JobSpec& spec) {
  pb::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string json;
  const pb::util::Status status = pb::util::MessageToJsonString(spec, &json, options);
  // Printing a well-formed message cannot fail; if it ever does, say so.
  if (!status.ok()) throw std::runtime_error("cannot print job spec: " + std::string(status.message()));
  return json;
}

}  // namespace chute::job
