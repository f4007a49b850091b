// A sweep's points: a base spec and either a grid (the product of axes, the
// first axis slowest) or a list of points (a CSV file's rows), turned into
// one named spec per point. The one expansion used by chuted's CreateSweep,
// `chute sweep` and `chute run SPEC --set ... --out DIR`, so that a point
// has the same name (and results directory) wherever it runs.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "chute/v1/job_spec.pb.h"
#include "core/chute_run.h"
#include "jobs/spec_convert.h"

namespace chute::job {

struct SweepAxisValues {
  std::string field;                // a spec field path, "contact.kn_mg_per_d"
  std::vector<std::string> values;  // as written; "1..4" is 1, 2, 3, 4 (expand_value)
};

struct SweepGrid {
  chute::v1::JobSpec base;
  std::vector<SweepAxisValues> axes;               // a grid, or
  std::vector<std::string> point_fields;           // a list of points
  std::vector<std::vector<std::string>> points;    // (one value per field)
};

struct SweepPointSpec {
  std::string name;  // BASE-FIELD=V-..., the job's name
  std::vector<std::pair<std::string, std::string>> values;  // field, value
  chute::v1::JobSpec spec;  // the base with the point's values set (not filled)
};

// A point that cannot be made: what() names the point (its 1-based number
// and its values) and the field, e.g. "point 3 of 4 (angle_deg=24,
// contact.restitution=1.5): contact.restitution = 1.5: must be ...".
class SweepPointError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A grid or list that cannot be expanded at all (no axes, a field given
// twice, a row of the wrong length, too many points): names what is wrong.
class SweepGridError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// At most this many points per sweep: every job of a sweep is created in
// one transaction and listed in one message.
inline constexpr std::size_t kMaxSweepPoints = 1000;

// "1..4" -> 1 2 3 4 (integers, ascending, at most kMaxSweepPoints);
// anything else is one value. Throws SweepGridError for a bad range.
std::vector<std::string> expand_value(const std::string& field, const std::string& text);

// "FIELD=V1,V2,..." as --set writes it; the values as written (ranges
// checked, expanded by expand_sweep). Throws SweepGridError.
SweepAxisValues parse_axis(const std::string& text);

// CSV (RFC 4180 quoting, '#' comment lines and blank lines skipped): the
// header is the field paths, each further row one point. Throws
// SweepGridError naming the line.
void parse_points_csv(const std::string& text, std::vector<std::string>& fields,
                      std::vector<std::vector<std::string>>& rows);

// Every point with its name and spec. Throws SweepGridError or
// SweepPointError (a field that does not exist, a value its type cannot
// hold).
std::vector<SweepPointSpec> expand_sweep(const SweepGrid& grid);

// Each point's spec filled and checked as a job's would be (fill_job,
// which gives the core's config with it, so that a local sweep need not
// convert it again); the first bad point throws SweepPointError naming it
// and the field. Returns the filled points in point order.
std::vector<FilledJob> filled_points(const std::vector<SweepPointSpec>& points);

// "point 3 of 4 (angle_deg=24, contact.restitution=1.5)": how errors name
// a point (i counts from 0).
std::string sweep_point_label(std::size_t i, std::size_t n, const SweepPointSpec& point);

// Sets the scalar field at `path` (dot-separated, the JSON spec's names)
// from text. Throws std::invalid_argument naming the path.
void set_spec_field(chute::v1::JobSpec& spec, const std::string& path, const std::string& text);

}  // namespace chute::job
