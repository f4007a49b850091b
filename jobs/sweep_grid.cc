#include "jobs/sweep_grid.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>

#include "core/validation_error.h"
#include "jobs/spec_convert.h"
#include "jobs/spec_error.h"

namespace chute::job {

namespace {

using google::protobuf::FieldDescriptor;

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

bool parse_int(const std::string& s, long long& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::string describe(const SweepPointSpec& p) {
  std::string s;
  for (const auto& [field, value] : p.values) s += (s.empty() ? "" : ", ") + field + "=" + value;
  return s;
}


// The name's part for one field: its last path component, so that names
// stay short ("kn_mg_per_d=2e4").
std::string name_part(const std::string& field, const std::string& value) {
  const auto dot = field.rfind('.');
  return field.substr(dot == std::string::npos ? 0 : dot + 1) + "=" + value;
}

}  // namespace

std::string sweep_point_label(std::size_t i, std::size_t n, const SweepPointSpec& p) {
  return "point " + std::to_string(i + 1) + " of " + std::to_string(n) + " (" + describe(p) + ")";
}

void set_spec_field(v1::JobSpec& spec, const std::string& path, const std::string& text) {
  google::protobuf::Message* m = &spec;
  const auto parts = split(path, '.');
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const FieldDescriptor* f = m->GetDescriptor()->FindFieldByName(parts[i]);
    if (!f || f->is_repeated() || (i + 1 < parts.size() && f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE))
      throw std::invalid_argument(path + ": no such spec field");
    const auto* r = m->GetReflection();
    if (i + 1 < parts.size()) {
      m = r->MutableMessage(m, f);
      continue;
    }
    const auto bad = [&](const std::string& what) {
      return std::invalid_argument(path + " = " + text + ": " + what);
    };
    char* end = nullptr;
    switch (f->cpp_type()) {
      case FieldDescriptor::CPPTYPE_DOUBLE:
      case FieldDescriptor::CPPTYPE_FLOAT: {
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || *end || !std::isfinite(v) || errno == ERANGE) throw bad("not a finite number");
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) r->SetDouble(m, f, v);
        else r->SetFloat(m, f, static_cast<float>(v));
        break;
      }
      case FieldDescriptor::CPPTYPE_INT32:
      case FieldDescriptor::CPPTYPE_INT64:
      case FieldDescriptor::CPPTYPE_UINT32:
      case FieldDescriptor::CPPTYPE_UINT64: {
        long long v = 0;
        if (!parse_int(text, v)) throw bad("not an integer");
        const bool is_unsigned = f->cpp_type() == FieldDescriptor::CPPTYPE_UINT32 ||
                                 f->cpp_type() == FieldDescriptor::CPPTYPE_UINT64;
        if (is_unsigned && v < 0) throw bad("must not be negative");
        const bool is32 = f->cpp_type() == FieldDescriptor::CPPTYPE_INT32 || f->cpp_type() == FieldDescriptor::CPPTYPE_UINT32;
        if (is32 && (v > (is_unsigned ? std::numeric_limits<std::uint32_t>::max() : std::numeric_limits<std::int32_t>::max()) ||
                     v < std::numeric_limits<std::int32_t>::min()))
          throw bad("out of the 32-bit range");
        if (f->cpp_type() == FieldDescriptor::CPPTYPE_INT32) r->SetInt32(m, f, static_cast<std::int32_t>(v));
        else if (f->cpp_type() == FieldDescriptor::CPPTYPE_INT64) r->SetInt64(m, f, v);
        else if (f->cpp_type() == FieldDescriptor::CPPTYPE_UINT32) r->SetUInt32(m, f, static_cast<std::uint32_t>(v));
        else r->SetUInt64(m, f, static_cast<std::uint64_t>(v));
        break;
      }
      case FieldDescriptor::CPPTYPE_BOOL:
        if (text != "true" && text != "false") throw bad("expected true or false");
        r->SetBool(m, f, text == "true");
        break;
      case FieldDescriptor::CPPTYPE_STRING:
        r->SetString(m, f, text);
        break;
      case FieldDescriptor::CPPTYPE_ENUM: {
        const auto* v = f->enum_type()->FindValueByName(text);
        if (!v) {
          std::string names;
          for (int k = 0; k < f->enum_type()->value_count(); ++k)
            if (f->enum_type()->value(k)->number() != 0)
              names += (names.empty() ? "" : ", ") + f->enum_type()->value(k)->name();
          throw bad("expected one of " + names);
        }
        r->SetEnum(m, f, v);
        break;
      }
      default:
        throw std::invalid_argument(path + ": not a single value (a section of the spec)");
    }
  }
}

std::vector<std::string> expand_value(const std::string& field, const std::string& text) {
  const auto dots = text.find("..");
  if (dots == std::string::npos) return {text};
  long long lo = 0, hi = 0;
  if (!parse_int(text.substr(0, dots), lo) || !parse_int(text.substr(dots + 2), hi) || hi < lo)
    throw SweepGridError(field + "=" + text + ": a range is two integers LO..HI with LO <= HI");
  if (static_cast<unsigned long long>(hi - lo) >= kMaxSweepPoints)
    throw SweepGridError(field + "=" + text + ": more than " + std::to_string(kMaxSweepPoints) + " values");
  std::vector<std::string> out;
  for (long long v = lo; v <= hi; ++v) out.push_back(std::to_string(v));
  return out;
}

SweepAxisValues parse_axis(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw SweepGridError(text + ": expected FIELD=V1,V2,... (or FIELD=LO..HI)");
  SweepAxisValues axis{text.substr(0, eq), split(text.substr(eq + 1), ',')};
  for (const auto& v : axis.values) {
    if (v.empty()) throw SweepGridError(text + ": an empty value");
    (void)expand_value(axis.field, v);  // a bad range is found here
  }
  return axis;
}

void parse_points_csv(const std::string& text, std::vector<std::string>& fields,
                      std::vector<std::vector<std::string>>& rows) {
  fields.clear();
  rows.clear();
  std::size_t i = 0, line = 1;
  while (i < text.size()) {
    const std::size_t row_line = line;
    // Comment and blank lines.
    if (text[i] == '#' || text[i] == '\n' || text[i] == '\r') {
      while (i < text.size() && text[i] != '\n') ++i;
      ++i;
      ++line;
      continue;
    }
    std::vector<std::string> row;
    std::string cell;
    bool quoted = false, was_quoted = false;
    for (;; ++i) {
      if (i >= text.size()) {
        if (quoted) throw SweepGridError("line " + std::to_string(row_line) + ": a quote is not closed");
        break;
      }
      const char c = text[i];
      if (quoted) {
        if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') cell += text[++i];
        else if (c == '"') quoted = false;
        else {
          if (c == '\n') ++line;
          cell += c;
        }
      } else if (c == '"' && cell.empty() && !was_quoted) quoted = was_quoted = true;
      else if (c == ',') {
        row.push_back(std::move(cell));
        cell.clear();
        was_quoted = false;
      } else if (c == '\n') break;
      else if (c != '\r') cell += c;
    }
    ++i;
    ++line;
    // Surrounding spaces are not part of a value ("2e4, 1").
    const auto trim = [](std::string s) {
      const auto a = s.find_first_not_of(" \t");
      const auto b = s.find_last_not_of(" \t");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    row.push_back(std::move(cell));
    for (auto& c : row) c = trim(c);
    const std::string where = "line " + std::to_string(row_line);
    if (fields.empty()) {
      for (const auto& f : row)
        if (f.empty()) throw SweepGridError(where + " (the header): an empty field path");
      fields = std::move(row);
      continue;
    }
    if (row.size() != fields.size())
      throw SweepGridError(where + ": " + std::to_string(row.size()) + " values for the header's " +
                           std::to_string(fields.size()) + " fields");
    for (std::size_t k = 0; k < row.size(); ++k)
      if (row[k].empty()) throw SweepGridError(where + ": no value for " + fields[k]);
    if (rows.size() == kMaxSweepPoints)
      throw SweepGridError(where + ": more than " + std::to_string(kMaxSweepPoints) + " points");
    rows.push_back(std::move(row));
  }
  if (fields.empty()) throw SweepGridError("no header line (the field paths)");
  if (rows.empty()) throw SweepGridError("a header but no points");
}

std::vector<SweepPointSpec> expand_sweep(const SweepGrid& grid) {
  const bool is_grid = !grid.axes.empty();
  if (is_grid == !grid.point_fields.empty())
    throw SweepGridError(is_grid ? "a sweep is a grid or a list of points, not both"
                                 : "a sweep needs a grid (axes) or a list of points");
  std::vector<std::string> fields;
  std::vector<std::vector<std::string>> rows;
  if (is_grid) {
    std::size_t n = 1;
    std::vector<SweepAxisValues> axes;
    for (const auto& raw : grid.axes) {
      SweepAxisValues a{raw.field, {}};
      for (const auto& v : raw.values)
        for (auto& e : expand_value(a.field, v)) a.values.push_back(std::move(e));
      if (a.values.empty()) throw SweepGridError(a.field + ": no values");
      fields.push_back(a.field);
      n *= a.values.size();
      axes.push_back(std::move(a));
      if (n > kMaxSweepPoints)
        throw SweepGridError("the grid has more than " + std::to_string(kMaxSweepPoints) + " points");
    }
    std::vector<std::size_t> index(axes.size(), 0);
    for (std::size_t p = 0; p < n; ++p) {
      std::vector<std::string> row;
      for (std::size_t a = 0; a < axes.size(); ++a) row.push_back(axes[a].values[index[a]]);
      rows.push_back(std::move(row));
      // The last axis fastest.
      for (std::size_t a = axes.size(); a-- > 0;) {
        if (++index[a] < axes[a].values.size()) break;
        index[a] = 0;
      }
    }
  } else {
    fields = grid.point_fields;
    rows = grid.points;
    if (rows.empty()) throw SweepGridError("a list of points with no points");
    if (rows.size() > kMaxSweepPoints)
      throw SweepGridError("more than " + std::to_string(kMaxSweepPoints) + " points");
  }
  std::set<std::string> seen;
  for (const auto& f : fields)
    if (!seen.insert(f).second) throw SweepGridError(f + ": given twice");
  std::vector<SweepPointSpec> out;
  std::set<std::string> names;
  for (std::size_t p = 0; p < rows.size(); ++p) {
    SweepPointSpec point;
    point.spec = grid.base;
    point.name = grid.base.name().empty() ? "sweep" : grid.base.name();
    if (rows[p].size() != fields.size())
      throw SweepGridError("point " + std::to_string(p + 1) + ": " + std::to_string(rows[p].size()) +
                           " values for " + std::to_string(fields.size()) + " fields");
    for (std::size_t k = 0; k < fields.size(); ++k) point.values.emplace_back(fields[k], rows[p][k]);
    for (std::size_t k = 0; k < fields.size(); ++k) {
      if (fields[k] == "name") throw SweepGridError("name: a point's name is made from its values");
      try {
        set_spec_field(point.spec, fields[k], rows[p][k]);
      } catch (const std::invalid_argument& e) {
        throw SweepPointError(sweep_point_label(p, rows.size(), point) + ": " + e.what());
      }
      point.name += "-" + name_part(fields[k], rows[p][k]);
    }
    if (!names.insert(point.name).second)
      throw SweepGridError(sweep_point_label(p, rows.size(), point) + ": the same point as an earlier one (" +
                           point.name + ")");
    point.spec.set_name(point.name);
    out.push_back(std::move(point));
  }
  return out;
}

std::vector<FilledJob> filled_points(const std::vector<SweepPointSpec>& points) {
  std::vector<FilledJob> out;
  for (std::size_t p = 0; p < points.size(); ++p) {
    try {
      out.push_back(fill_job(points[p].spec));
    } catch (const std::exception& e) {
      // ValidationError and MissingFieldError name the field; a spec
      // error of another kind says what is wrong.
      throw SweepPointError(sweep_point_label(p, points.size(), points[p]) + ": " + e.what());
    }
  }
  return out;
}

}  // namespace chute::job
