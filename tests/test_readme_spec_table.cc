// README.md's job-spec table against chute.v1.JobSpec itself: every field
// of the spec has a row and every row names a field, so the table cannot
// fall behind the .proto again. Its defaults and ranges against their one
// owner, the core's RunConfig (its defaults, and its validate() through the
// spec's conversion, jobs/spec_convert.h): a default is what a filled spec
// holds, and a range's bounds are where the conversion starts refusing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "chute/v1/job_spec.pb.h"
#include "core/validation_error.h"
#include "jobs/spec_convert.h"
#include "jobs/sweep_grid.h"
#include "tests/tiny_spec.h"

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

struct Row {
  std::vector<std::string> fields;  // the backquoted names of the first cell
  std::string default_cell, allowed_cell;
};

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t from = 1;
  for (std::size_t bar; (bar = line.find('|', from)) != std::string::npos; from = bar + 1)
    cells.push_back(line.substr(from, bar - from));
  for (auto& c : cells) {
    c.erase(0, c.find_first_not_of(' '));
    c.erase(c.find_last_not_of(' ') + 1);
  }
  return cells;
}

// The rows of the table under "## The job spec".
std::vector<Row> readme_table(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot open " << path;
  std::vector<Row> out;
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
    if (line.rfind("|", 0) != 0) break;
    if (line.rfind("|---", 0) == 0) continue;
    const auto cells = cells_of(line);
    if (cells.size() < 4) continue;
    Row row{{}, cells[2], cells[3]};
    const std::string& cell = cells[0];
    for (std::size_t open = cell.find('`'); open != std::string::npos;) {
      const std::size_t close = cell.find('`', open + 1);
      if (close == std::string::npos) break;
      row.fields.push_back(cell.substr(open + 1, close - open - 1));
      open = cell.find('`', close + 1);
    }
    out.push_back(std::move(row));
  }
  return out;
}

// The backquoted names in the first cells of the table (a row may name two
// fields: `a`, `b`).
std::set<std::string> readme_rows(const std::string& path) {
  std::set<std::string> out;
  for (const Row& row : readme_table(path)) out.insert(row.fields.begin(), row.fields.end());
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

using chute::v1::JobSpec;

// The spec every default and range is tried on: the required fields only.
JobSpec minimal_spec() { return chute::test_support::required_fields_spec(); }

const FieldDescriptor* leaf(const google::protobuf::Message& root, const std::string& path,
                            const google::protobuf::Message** holder) {
  const google::protobuf::Message* m = &root;
  std::size_t from = 0;
  for (std::size_t dot; (dot = path.find('.', from)) != std::string::npos; from = dot + 1) {
    const FieldDescriptor* f = m->GetDescriptor()->FindFieldByName(path.substr(from, dot - from));
    if (!f) return nullptr;
    m = &m->GetReflection()->GetMessage(*m, f);
  }
  *holder = m;
  return m->GetDescriptor()->FindFieldByName(path.substr(from));
}

// A bare number (3, 0.1, 1e-3, 2/7), true/false or an enum value's name;
// nullopt-like false for anything else (prose, **required**, none).
bool parse_value(std::string text, double& number, std::string& word) {
  text.erase(std::remove(text.begin(), text.end(), '`'), text.end());
  if (text.empty()) return false;
  char* end = nullptr;
  number = std::strtod(text.c_str(), &end);
  if (end != text.c_str() && *end == '/') {
    const char* den = end + 1;
    const double d = std::strtod(den, &end);
    if (end == den || *end) return false;
    number /= d;
    word.clear();
    return true;
  }
  if (end != text.c_str() && !*end) {
    word.clear();
    return true;
  }
  for (char c : text)
    if (!(std::isupper(static_cast<unsigned char>(c)) || std::islower(static_cast<unsigned char>(c)) || c == '_'))
      return false;
  word = text;
  return true;
}

TEST(ReadmeSpecTable, DefaultsAreWhatAFilledSpecHolds) {
  const JobSpec filled = chute::job::filled_spec(minimal_spec());
  int checked = 0;
  for (const Row& row : readme_table(CHUTE_README)) {
    std::vector<std::string> values{row.default_cell};
    if (row.fields.size() == 2) {  // "0.2, 0.8"
      const auto comma = row.default_cell.find(", ");
      if (comma == std::string::npos) continue;
      values = {row.default_cell.substr(0, comma), row.default_cell.substr(comma + 2)};
    }
    for (std::size_t k = 0; k < row.fields.size() && k < values.size(); ++k) {
      double number = 0;
      std::string word;
      if (!parse_value(values[k], number, word)) continue;
      const google::protobuf::Message* m = nullptr;
      const FieldDescriptor* f = leaf(filled, row.fields[k], &m);
      if (!f) continue;
      const auto* r = m->GetReflection();
      // Only with what it depends on (lammps_frozen_type: with a file).
      if (f->has_presence() && !r->HasField(*m, f)) continue;
      SCOPED_TRACE(row.fields[k] + ", README default " + values[k]);
      switch (f->cpp_type()) {
        case FieldDescriptor::CPPTYPE_DOUBLE:
          EXPECT_NEAR(r->GetDouble(*m, f), number, 1e-12 * std::max(1.0, std::abs(number)));
          break;
        case FieldDescriptor::CPPTYPE_INT32:
          EXPECT_EQ(r->GetInt32(*m, f), number);
          break;
        case FieldDescriptor::CPPTYPE_UINT32:
          EXPECT_EQ(r->GetUInt32(*m, f), number);
          break;
        case FieldDescriptor::CPPTYPE_BOOL:
          EXPECT_EQ(r->GetBool(*m, f) ? "true" : "false", word);
          break;
        case FieldDescriptor::CPPTYPE_ENUM:
          EXPECT_EQ(r->GetEnum(*m, f)->name(), word);
          break;
        default:
          continue;
      }
      ++checked;
    }
  }
  // Most rows state a plain default; a table this test no longer reads
  // would pass it vacuously.
  EXPECT_GE(checked, 25);
}

// Converts the minimal spec with `path` set to `value`: "" if it converts,
// else the field the ValidationError names (or the other error's text).
std::string refusal(const std::string& path, const std::string& value) {
  JobSpec spec = minimal_spec();
  chute::job::set_spec_field(spec, path, value);
  try {
    (void)chute::job::to_run_config(spec);
    return "";
  } catch (const chute::ValidationError& e) {
    return e.field();
  } catch (const std::exception& e) {
    return std::string("not a ValidationError: ") + e.what();
  }
}

std::string number_text(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

TEST(ReadmeSpecTable, RangesAreWhereTheConversionRefuses) {
  int checked = 0;
  for (const Row& row : readme_table(CHUTE_README)) {
    if (row.fields.size() != 1) continue;
    const std::string& a = row.allowed_cell;
    // "[lo, hi]" with numbers or inf at its start; others are prose.
    if (a.empty() || (a[0] != '[' && a[0] != '(')) continue;
    const auto comma = a.find(", "), close = a.find_first_of("])");
    if (comma == std::string::npos || close == std::string::npos || close < comma) continue;
    double lo = 0, hi = 0;
    std::string word;
    const std::string lo_text = a.substr(1, comma - 1), hi_text = a.substr(comma + 2, close - comma - 2);
    if (!parse_value(lo_text, lo, word) || !word.empty()) continue;
    const bool hi_inf = hi_text == "inf";
    if (!hi_inf && (!parse_value(hi_text, hi, word) || !word.empty())) continue;
    const std::string& path = row.fields[0];
    const google::protobuf::Message* m = nullptr;
    const JobSpec spec = minimal_spec();
    const FieldDescriptor* f = leaf(spec, path, &m);
    ASSERT_NE(f, nullptr) << path;
    const bool integral = f->cpp_type() != FieldDescriptor::CPPTYPE_DOUBLE;
    const auto beyond = [&](double bound, double direction) {
      return integral ? bound + direction : bound + direction * 1e-6 * std::max(1.0, std::abs(bound));
    };
    SCOPED_TRACE(path + " allowed " + a.substr(0, close + 1) + " in README.md");
    const bool lo_closed = a[0] == '[', hi_closed = a[close] == ']';
    EXPECT_EQ(refusal(path, number_text(lo)), lo_closed ? "" : path) << "at " << number_text(lo);
    EXPECT_EQ(refusal(path, number_text(beyond(lo, -1))), path) << "below " << number_text(lo);
    if (!hi_inf) {
      EXPECT_EQ(refusal(path, number_text(hi)), hi_closed ? "" : path) << "at " << number_text(hi);
      EXPECT_EQ(refusal(path, number_text(beyond(hi, +1))), path) << "above " << number_text(hi);
    }
    ++checked;
  }
  EXPECT_GE(checked, 15);
}

}  // namespace
