#include "core/lammps_data.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/units.h"

namespace chute {

namespace {

// Shortest decimal that reads back as the same double ("0.9", not
// "0.90000000000000002"), for error messages.
std::string shortest(double value) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

// Lines of a plain or gzip file (zlib reads a plain file transparently).
class LineReader {
 public:
  explicit LineReader(const std::string& path) : path_(path) {
    errno = 0;
    file_ = gzopen(path.c_str(), "rb");
    if (!file_) {
      throw std::runtime_error(path + ": cannot open: " +
                               (errno ? std::strerror(errno) : "out of memory"));
    }
    gzbuffer(file_, 1 << 17);
  }
  ~LineReader() {
    if (file_) gzclose(file_);
  }
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // The next line without its end-of-line; nullopt at the end of the file.
  std::optional<std::string_view> next() {
    for (;;) {
      const std::size_t nl = buf_.find('\n', pos_);
      if (nl != std::string::npos) {
        ++line_;
        std::string_view l(buf_.data() + pos_, nl - pos_);
        pos_ = nl + 1;
        if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
        return l;
      }
      if (eof_) {
        if (pos_ >= buf_.size()) return std::nullopt;
        ++line_;  // a last line without a newline
        std::string_view l(buf_.data() + pos_, buf_.size() - pos_);
        pos_ = buf_.size();
        if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
        return l;
      }
      fill();
    }
  }
  long line_number() const { return line_; }

 private:
  void fill() {
    buf_.erase(0, pos_);
    pos_ = 0;
    const std::size_t old = buf_.size();
    constexpr std::size_t kChunk = 1 << 16;
    buf_.resize(old + kChunk);
    const int got = gzread(file_, buf_.data() + old, static_cast<unsigned>(kChunk));
    if (got < 0) {
      int code = 0;
      const char* msg = gzerror(file_, &code);
      throw std::runtime_error(path_ + ": read error after line " + std::to_string(line_) + ": " +
                               (code == Z_ERRNO ? std::string(std::strerror(errno)) : zlib_message(msg)));
    }
    buf_.resize(old + static_cast<std::size_t>(got));
    if (got == 0) {
      // gzread returns 0 both at a clean end and at a truncated gzip stream.
      int code = 0;
      const char* msg = gzerror(file_, &code);
      if (code != Z_OK) {
        throw std::runtime_error(path_ + ": read error after line " + std::to_string(line_) +
                                 ": " + zlib_message(msg) + " (truncated or corrupt .gz file?)");
      }
      eof_ = true;
    }
  }

  // gzerror() prefixes its message with the path; ours already names it.
  std::string zlib_message(const char* msg) const {
    std::string m(msg);
    if (m.rfind(path_ + ": ", 0) == 0) m.erase(0, path_.size() + 2);
    return m;
  }

  std::string path_;
  gzFile file_ = nullptr;
  std::string buf_;
  std::size_t pos_ = 0;
  long line_ = 0;
  bool eof_ = false;
};

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

// Splits off a "# comment": {content, comment}, both trimmed.
std::pair<std::string_view, std::string_view> split_comment(std::string_view s) {
  const auto hash = s.find('#');
  if (hash == std::string_view::npos) return {trim(s), {}};
  return {trim(s.substr(0, hash)), trim(s.substr(hash + 1))};
}

std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

bool looks_numeric(std::string_view t) {
  if (t.empty()) return false;
  const char c = t[0];
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.';
}

class Parser {
 public:
  Parser(const std::string& path, int frozen_type) : path_(path), in_(path), frozen_type_(frozen_type) {}

  LammpsData parse();

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path_ + ":" + std::to_string(in_.line_number()) + ": " + what);
  }
  [[noreturn]] void fail_file(const std::string& what) const {
    throw std::runtime_error(path_ + ": " + what);
  }

  double number(std::string_view t, const char* what) const {
    double v = 0.0;
    const char* b = t.data();
    const char* e = t.data() + t.size();
    if (!t.empty() && *b == '+') ++b;  // from_chars takes no leading '+'
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e)
      fail(std::string(what) + " '" + std::string(t) + "' is not a number");
    if (!std::isfinite(v)) fail(std::string(what) + " '" + std::string(t) + "' is not finite");
    return v;
  }
  std::int64_t integer(std::string_view t, const char* what) const {
    std::int64_t v = 0;
    const char* b = t.data();
    const char* e = t.data() + t.size();
    if (!t.empty() && *b == '+') ++b;
    const auto r = std::from_chars(b, e, v);
    if (r.ec != std::errc() || r.ptr != e)
      fail(std::string(what) + " '" + std::string(t) + "' is not an integer");
    return v;
  }

  void parse_header_line(std::string_view content);
  // The blank line LAMMPS requires after a section keyword.
  void expect_blank(const std::string& section);
  std::vector<std::string_view> section_line(const std::string& section, std::int64_t done,
                                             std::int64_t total);
  void read_atoms(std::string_view hint);
  void read_velocities();
  void skip_lines(const std::string& section, std::int64_t count);

  std::string path_;
  LineReader in_;
  int frozen_type_;

  std::optional<std::int64_t> atoms_, atom_types_;
  std::optional<std::pair<double, double>> xb_, yb_, zb_;

  struct Atom {
    std::int64_t id;
    bool frozen;
    Vec3 x, v, omega;
  };
  std::vector<Atom> atoms_read_;
  std::unordered_map<std::int64_t, std::size_t> index_of_;  // id -> atoms_read_ index
  bool have_atoms_ = false, have_velocities_ = false;
};

void Parser::parse_header_line(std::string_view content) {
  const auto t = tokens(content);
  auto keyword_is = [&](std::size_t first, std::initializer_list<std::string_view> words) {
    if (t.size() != first + words.size()) return false;
    std::size_t k = first;
    for (auto w : words)
      if (t[k++] != w) return false;
    return true;
  };
  if (keyword_is(1, {"atoms"})) {
    atoms_ = integer(t[0], "atom count");
    if (*atoms_ < 0) fail("negative atom count");
  } else if (keyword_is(1, {"atom", "types"})) {
    atom_types_ = integer(t[0], "atom type count");
    if (*atom_types_ < 1) fail("atom types must be at least 1");
  } else if (keyword_is(2, {"xlo", "xhi"})) {
    xb_ = {number(t[0], "xlo"), number(t[1], "xhi")};
  } else if (keyword_is(2, {"ylo", "yhi"})) {
    yb_ = {number(t[0], "ylo"), number(t[1], "yhi")};
  } else if (keyword_is(2, {"zlo", "zhi"})) {
    zb_ = {number(t[0], "zlo"), number(t[1], "zhi")};
  } else if (keyword_is(3, {"xy", "xz", "yz"})) {
    if (number(t[0], "xy") != 0.0 || number(t[1], "xz") != 0.0 || number(t[2], "yz") != 0.0)
      fail("triclinic box (non-zero tilt xy xz yz): chute's box is orthogonal, periodic in x "
           "and y");
  } else if (keyword_is(1, {"bonds"}) || keyword_is(1, {"angles"}) ||
             keyword_is(1, {"dihedrals"}) || keyword_is(1, {"impropers"}) ||
             keyword_is(1, {"ellipsoids"}) || keyword_is(1, {"lines"}) ||
             keyword_is(1, {"triangles"}) || keyword_is(1, {"bodies"})) {
    if (integer(t[0], std::string(t[1]).c_str()) != 0)
      fail(std::string(content) + ": atom_style sphere has no " + std::string(t[1]));
  } else if (t.size() >= 3 && (t[1] == "bond" || t[1] == "angle" || t[1] == "dihedral" ||
                               t[1] == "improper" || t[1] == "extra")) {
    // Type counts and per-atom extras of molecular styles: no data follow.
    integer(t[0], "count");
  } else {
    fail("unknown header line '" + std::string(content) + "'");
  }
}

void Parser::expect_blank(const std::string& section) {
  const auto l = in_.next();
  if (!l) fail("end of file right after the " + section + " keyword");
  if (!trim(*l).empty()) fail("expected a blank line after the " + section + " keyword");
}

std::vector<std::string_view> Parser::section_line(const std::string& section, std::int64_t done,
                                                   std::int64_t total) {
  const auto l = in_.next();
  if (!l) {
    fail("end of file in the " + section + " section after " + std::to_string(done) + " of " +
         std::to_string(total) + " lines (truncated file?)");
  }
  const auto t = tokens(split_comment(*l).first);
  if (t.empty()) {
    fail("blank line in the " + section + " section after " + std::to_string(done) + " of " +
         std::to_string(total) + " lines");
  }
  return t;
}

void Parser::read_atoms(std::string_view hint) {
  if (have_atoms_) fail("second Atoms section");
  if (!hint.empty() && hint != "sphere") {
    fail("Atoms section of atom_style " + std::string(hint) +
         ": chute reads atom_style sphere only");
  }
  if (!atoms_ || !atom_types_) fail("Atoms section before the 'atoms' and 'atom types' header lines");
  if (!xb_ || !yb_) fail("Atoms section before the 'xlo xhi' and 'ylo yhi' header lines");
  expect_blank("Atoms");
  const double lx = xb_->second - xb_->first, ly = yb_->second - yb_->first;
  const Box box{lx, ly};
  atoms_read_.reserve(static_cast<std::size_t>(*atoms_));
  index_of_.reserve(static_cast<std::size_t>(*atoms_));
  for (std::int64_t k = 0; k < *atoms_; ++k) {
    const auto t = section_line("Atoms", k, *atoms_);
    if (t.size() != 7 && t.size() != 10) {
      fail("Atoms line has " + std::to_string(t.size()) +
           " columns; atom_style sphere has 7 (id type diameter density x y z) or 10 "
           "(with image flags ix iy iz)");
    }
    Atom a;
    a.id = integer(t[0], "atom id");
    if (a.id < 1) fail("atom id " + std::to_string(a.id) + " is not positive");
    const std::int64_t type = integer(t[1], "atom type");
    if (type < 1 || type > *atom_types_) {
      fail("type " + std::to_string(type) + " of atom " + std::to_string(a.id) +
           " is outside [1, " + std::to_string(*atom_types_) + "]");
    }
    const double diameter = number(t[2], "diameter");
    if (std::abs(diameter - units::kDiameter) > 1e-12) {
      fail("diameter " + shortest(diameter) + " of atom " + std::to_string(a.id) +
           ": chute supports monodisperse d = 1 only");
    }
    const double density = number(t[3], "density");
    if (std::abs(density - units::kSolidDensity) > 1e-6 * units::kSolidDensity) {
      fail("density " + shortest(density) + " of atom " + std::to_string(a.id) +
           " gives mass " + shortest(density * units::kSphereVolume) +
           ": chute supports m = 1 only (density 6/pi = 1.9098593...)");
    }
    a.x = {number(t[4], "x") - xb_->first, number(t[5], "y") - yb_->first, number(t[6], "z")};
    if (a.x.x < 0.0 || a.x.x >= lx || a.x.y < 0.0 || a.x.y >= ly) a.x = box.wrap(a.x);
    if (t.size() == 10) {
      integer(t[7], "image flag ix");
      integer(t[8], "image flag iy");
      const std::int64_t iz = integer(t[9], "image flag iz");
      if (iz != 0) {
        fail("image flag iz = " + std::to_string(iz) + " of atom " + std::to_string(a.id) +
             ": z is not periodic in chute");
      }
    }
    a.frozen = type == frozen_type_;
    const auto [it, inserted] = index_of_.emplace(a.id, atoms_read_.size());
    if (!inserted) fail("duplicate atom id " + std::to_string(a.id));
    atoms_read_.push_back(a);
  }
  have_atoms_ = true;
}

void Parser::read_velocities() {
  if (have_velocities_) fail("second Velocities section");
  if (!have_atoms_) fail("Velocities section before the Atoms section");
  expect_blank("Velocities");
  std::vector<char> seen(atoms_read_.size(), 0);
  for (std::int64_t k = 0; k < *atoms_; ++k) {
    const auto t = section_line("Velocities", k, *atoms_);
    if (t.size() != 7) {
      fail("Velocities line has " + std::to_string(t.size()) +
           " columns; atom_style sphere has 7 (id vx vy vz wx wy wz)");
    }
    const std::int64_t id = integer(t[0], "atom id");
    const auto it = index_of_.find(id);
    if (it == index_of_.end()) fail("velocity of atom " + std::to_string(id) + ", which is not in the Atoms section");
    if (seen[it->second]) fail("second velocity of atom " + std::to_string(id));
    seen[it->second] = 1;
    Atom& a = atoms_read_[it->second];
    a.v = {number(t[1], "vx"), number(t[2], "vy"), number(t[3], "vz")};
    a.omega = {number(t[4], "wx"), number(t[5], "wy"), number(t[6], "wz")};
    if (a.frozen && (a.v != Vec3{} || a.omega != Vec3{})) {
      fail("atom " + std::to_string(id) + " of the frozen type " + std::to_string(frozen_type_) +
           " moves: frozen base spheres must have zero velocity and angular velocity");
    }
  }
  have_velocities_ = true;
}

void Parser::skip_lines(const std::string& section, std::int64_t count) {
  expect_blank(section);
  for (std::int64_t k = 0; k < count; ++k) section_line(section, k, count);
}

LammpsData Parser::parse() {
  LammpsData out;
  const auto title = in_.next();
  if (!title) fail_file("empty file");
  out.title = std::string(trim(*title));

  // Header: lines that start with a number, up to the first section keyword.
  std::optional<std::string_view> line;
  for (;;) {
    line = in_.next();
    if (!line) break;
    const auto content = split_comment(*line).first;
    if (content.empty()) continue;
    if (!looks_numeric(content)) break;
    parse_header_line(content);
  }
  // Sections.
  while (line) {
    const auto [content, comment] = split_comment(*line);
    if (!content.empty()) {
      const std::string keyword(content);
      if (keyword == "Atoms") {
        read_atoms(comment);
      } else if (keyword == "Velocities") {
        read_velocities();
      } else if (keyword == "Masses") {
        if (!atom_types_) fail("Masses section before the 'atom types' header line");
        skip_lines(keyword, *atom_types_);
      } else if (keyword == "Pair Coeffs") {
        if (!atom_types_) fail("Pair Coeffs section before the 'atom types' header line");
        skip_lines(keyword, *atom_types_);
      } else if (keyword == "PairIJ Coeffs") {
        if (!atom_types_) fail("PairIJ Coeffs section before the 'atom types' header line");
        skip_lines(keyword, *atom_types_ * (*atom_types_ + 1) / 2);
      } else if (looks_numeric(content)) {
        fail("unexpected line '" + keyword + "' after the sections began");
      } else {
        fail("unsupported section or line '" + keyword + "': chute reads atom_style sphere files "
             "(sections Atoms and Velocities; Masses and Pair Coeffs are skipped)");
      }
    }
    line = in_.next();
  }

  if (!atoms_) fail_file("no 'atoms' header line");
  if (!atom_types_) fail_file("no 'atom types' header line");
  if (!xb_) fail_file("no 'xlo xhi' header line");
  if (!yb_) fail_file("no 'ylo yhi' header line");
  if (!(xb_->second > xb_->first) || !(yb_->second > yb_->first))
    fail_file("empty box: xhi must exceed xlo and yhi must exceed ylo");
  if (zb_ && !(zb_->second > zb_->first)) fail_file("empty box: zhi must exceed zlo");
  if (!have_atoms_) fail_file("no Atoms section");
  // No Velocities section: every sphere starts at rest, as LAMMPS' read_data
  // leaves v and omega zero (atoms_read_ holds zero vectors until then).

  std::sort(atoms_read_.begin(), atoms_read_.end(),
            [](const Atom& a, const Atom& b) { return a.id < b.id; });
  out.box = Box{xb_->second - xb_->first, yb_->second - yb_->first};
  out.x_origin = xb_->first;
  out.y_origin = yb_->first;
  if (zb_) {
    out.zlo = zb_->first;
    out.zhi = zb_->second;
  }
  out.atom_types = static_cast<int>(*atom_types_);
  Particles& p = out.particles;
  const std::size_t n = atoms_read_.size();
  p.x.reserve(n); p.v.reserve(n); p.omega.reserve(n); p.force.reserve(n); p.torque.reserve(n);
  p.frozen.reserve(n); p.id.reserve(n);
  for (const Atom& a : atoms_read_) {
    p.add(a.x, a.v, a.frozen, a.id);
    p.omega.back() = a.omega;
  }
  return out;
}

void append_double(std::string& s, double v) {
  char buf[40];
  const int k = std::snprintf(buf, sizeof buf, "%.17g", v);
  s.append(buf, static_cast<std::size_t>(k));
}

void append_int(std::string& s, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

// Writes `text` to path (gzip when the name ends in ".gz") via path.tmp.
void write_whole_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  const bool gz = path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
  auto fail = [&](const std::string& what) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": " + what);
  };
  if (gz) {
    errno = 0;
    gzFile f = gzopen(tmp.c_str(), "wb6");
    if (!f) fail(std::string("cannot create ") + tmp + ": " + std::strerror(errno));
    std::size_t done = 0;
    while (done < text.size()) {
      const unsigned chunk = static_cast<unsigned>(std::min<std::size_t>(text.size() - done, 1 << 26));
      if (gzwrite(f, text.data() + done, chunk) != static_cast<int>(chunk)) {
        int code = 0;
        const std::string msg = gzerror(f, &code);
        gzclose(f);
        fail("write error: " + (code == Z_ERRNO ? std::string(std::strerror(errno)) : msg));
      }
      done += chunk;
    }
    if (gzclose(f) != Z_OK) fail("write error on closing " + tmp);
  } else {
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) fail(std::string("cannot create ") + tmp + ": " + std::strerror(errno));
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    const int err = errno;
    if (std::fclose(f) != 0 || !ok) fail(std::string("write error: ") + std::strerror(ok ? errno : err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    fail(std::string("cannot rename ") + tmp + ": " + std::strerror(errno));
}

}  // namespace

LammpsData read_lammps_data(const std::string& path, int frozen_type) {
  if (frozen_type < 1) throw std::invalid_argument("read_lammps_data: frozen_type must be >= 1");
  Parser parser(path, frozen_type);
  return parser.parse();
}

void write_lammps_data(const std::string& path, const Box& box, const Particles& particles,
                       int flowing_type, int frozen_type) {
  if (flowing_type < 1 || frozen_type < 1 || flowing_type == frozen_type)
    throw std::invalid_argument("write_lammps_data: types must be distinct and >= 1");
  const Particles& p = particles;
  const std::size_t n = p.size();
  std::int64_t id_shift = 0;
  if (n > 0) {
    const std::int64_t lo = *std::min_element(p.id.begin(), p.id.end());
    const std::int64_t hi = *std::max_element(p.id.begin(), p.id.end());
    if (lo < 1) id_shift = 1 - lo;
    // Debian's LAMMPS stores ids as 32-bit ints (the "smallbig" build).
    if (hi > std::numeric_limits<std::int32_t>::max() - id_shift)
      throw std::invalid_argument("write_lammps_data: atom ids exceed 2^31 - 1");
    std::vector<std::int64_t> sorted = p.id;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
      throw std::invalid_argument("write_lammps_data: duplicate atom ids");
  }
  double zmin = 0.0, zmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    zmin = i == 0 ? p.x[i].z : std::min(zmin, p.x[i].z);
    zmax = i == 0 ? p.x[i].z : std::max(zmax, p.x[i].z);
  }

  std::string s;
  s.reserve(256 + n * 200);
  s += "LAMMPS data file written by chute " CHUTE_VERSION " (atom_style sphere, type ";
  append_int(s, flowing_type);
  s += " flowing, type ";
  append_int(s, frozen_type);
  s += " frozen base)\n\n";
  append_int(s, static_cast<std::int64_t>(n));
  s += " atoms\n";
  append_int(s, std::max(flowing_type, frozen_type));
  s += " atom types\n\n0 ";
  append_double(s, box.lx);
  s += " xlo xhi\n0 ";
  append_double(s, box.ly);
  s += " ylo yhi\n";
  append_double(s, zmin - 1.0);
  s += ' ';
  append_double(s, zmax + 1.0);
  s += " zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < n; ++i) {
    append_int(s, p.id[i] + id_shift);
    s += ' ';
    append_int(s, p.frozen[i] ? frozen_type : flowing_type);
    s += " 1 ";
    append_double(s, units::kSolidDensity);
    for (double c : {p.x[i].x, p.x[i].y, p.x[i].z}) {
      s += ' ';
      append_double(s, c);
    }
    s += " 0 0 0\n";
  }
  s += "\nVelocities\n\n";
  for (std::size_t i = 0; i < n; ++i) {
    append_int(s, p.id[i] + id_shift);
    for (double c : {p.v[i].x, p.v[i].y, p.v[i].z, p.omega[i].x, p.omega[i].y, p.omega[i].z}) {
      s += ' ';
      append_double(s, c);
    }
    s += '\n';
  }
  write_whole_file(path, s);
}

}  // namespace chute
