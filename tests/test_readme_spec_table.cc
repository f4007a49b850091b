// README.md's job-spec table against chute.v1.JobSpec itself: every field
// of the spec has a row and every row names a field, so the table cannot
// fall behind the .proto again.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "chute/v1/job_spec.pb.h"

namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;

// Dotted paths of the leaf fields under `d` (a message field is walked into;
// `derived` is listed as "derived.*", as the table has it).
void leaf_fields(const Descriptor* d, const std::string& prefix, std::set<std::string>& out) {
  for (int k = 0; k < d->field_count(); ++k) {
    const FieldDescriptor* f = d->field(k);
    const std::string path = prefix + std::string(f->name());
    if (path == "derived") {
      out.insert("derived.*");
    } else if (f->type() == FieldDescriptor::TYPE_MESSAGE) {
      leaf_fields(f->message_type(), path + ".", out);
    } else {
      out.insert(path);
    }
  }
}

// The backquoted names in the first cell of each row of the table under
// "## The job spec" (a row may name two fields: `a`, `b`).
std::set<std::string> readme_rows(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot open " << path;
  std::set<std::string> out;
  bool in_section = false, in_table = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("## ", 0) == 0) {
      if (in_section) break;
      in_section = line == "## The job spec";
      continue;
    }
    if (!in_section) continue;
    if (line.rfind("| field |", 0) == 0) {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.rfind("|", 0) != 0) break;  // the table ended
    if (line.rfind("|---", 0) == 0) continue;
    const std::string cell = line.substr(1, line.find('|', 1) - 1);
    for (std::size_t open = cell.find('`'); open != std::string::npos;) {
      const std::size_t close = cell.find('`', open + 1);
      if (close == std::string::npos) break;
      out.insert(cell.substr(open + 1, close - open - 1));
      open = cell.find('`', close + 1);
    }
  }
  return out;
}

std::string joined(const std::set<std::string>& s) {
  std::ostringstream o;
  for (const auto& x : s) o << "\n  " << x;
  return o.str();
}

TEST(ReadmeSpecTable, ListsExactlyTheFieldsOfJobSpec) {
  std::set<std::string> fields;
  leaf_fields(chute::v1::JobSpec::descriptor(), "", fields);
  const std::set<std::string> rows = readme_rows(CHUTE_README);
  ASSERT_GT(rows.size(), 10u) << "no spec table found in " << CHUTE_README;
  std::set<std::string> missing, extra;
  for (const auto& f : fields)
    if (!rows.count(f)) missing.insert(f);
  for (const auto& r : rows)
    if (!fields.count(r)) extra.insert(r);
  EXPECT_TRUE(missing.empty()) << "JobSpec fields without a row in README.md:" << joined(missing);
  EXPECT_TRUE(extra.empty()) << "README.md rows naming no JobSpec field:" << joined(extra);
}

}  // namespace
