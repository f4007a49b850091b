// LAMMPS data files and dumps: exact round trips, the benchmark state, the
// errors a bad file gets, the dump layout, and (where Debian's `lmp` is
// installed) LAMMPS itself reading and rewriting a file chute wrote.
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/chute_builder.h"
#include "core/lammps_data.h"
#include "core/lammps_dump.h"
#include "core/simulation.h"
#include "core/units.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"

namespace chute {
namespace {

using test_support::TempDir;

// Same bits, so that -0.0 != 0.0 and a last-digit rounding would fail.
bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double u[3] = {a[i].x, a[i].y, a[i].z}, w[3] = {b[i].x, b[i].y, b[i].z};
    for (int k = 0; k < 3; ++k)
      if (std::bit_cast<std::uint64_t>(u[k]) != std::bit_cast<std::uint64_t>(w[k])) return false;
  }
  return true;
}

void expect_same_state(const Particles& a, const Particles& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(same_bits(a.x, b.x));
  EXPECT_TRUE(same_bits(a.v, b.v));
  EXPECT_TRUE(same_bits(a.omega, b.omega));
  EXPECT_EQ(a.frozen, b.frozen);
}

// A small chute that has flowed a little, so that velocities and spins are
// all non-trivial doubles.
ChuteState flowing_chute() {
  ChuteGeometry g;
  g.base_length = 6.0;
  g.base_width = 5.0;
  g.flowing_particles = 150;
  g.seed = 3;
  ChuteState s = build_chute(g);
  ContactParams c;
  c.gamma_n = 50.0;
  SimulationOptions o;
  o.gravity = chute_gravity(23.0);
  Simulation sim(s.particles, s.box, c, o);
  sim.run(300);
  s.particles = sim.particles();
  return s;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The message of the runtime_error that reading `path` throws ("" if none).
std::string read_error(const std::filesystem::path& path) {
  try {
    read_lammps_data(path.string(), 2);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(LammpsData, BuiltChuteRoundTripsBitForBit) {
  const ChuteState s = flowing_chute();
  TempDir dir;
  for (const char* name : {"state.data", "state.data.gz"}) {
    const std::string path = (dir / name).string();
    write_lammps_data(path, s.box, s.particles);
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
    const LammpsData d = read_lammps_data(path, 2);
    EXPECT_EQ(d.box.lx, s.box.lx);
    EXPECT_EQ(d.box.ly, s.box.ly);
    EXPECT_EQ(d.x_origin, 0.0);
    expect_same_state(s.particles, d.particles);
    // chute_builder numbers from 0; LAMMPS ids start at 1.
    for (std::size_t i = 0; i < d.particles.size(); ++i)
      EXPECT_EQ(d.particles.id[i], s.particles.id[i] + 1);
  }
}

TEST(LammpsData, ReadsTheBenchmarkState) {
  const LammpsData d = read_lammps_data(CHUTE_BENCH_DATA, 2);
  const Particles& p = d.particles;
  EXPECT_EQ(p.size(), 36319u);
  EXPECT_EQ(p.flowing_count(), 35900u);
  EXPECT_EQ(d.box.lx, 20.0);
  EXPECT_EQ(d.box.ly, 20.0);
  EXPECT_EQ(d.atom_types, 2);
  double vx = 0.0, zmax = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.id[i], static_cast<std::int64_t>(i) + 1);  // sorted, 1..N
    EXPECT_GE(p.x[i].x, 0.0);
    EXPECT_LT(p.x[i].x, 20.0);
    if (p.frozen[i]) {
      EXPECT_LE(p.x[i].z, 0.5);
      EXPECT_EQ(p.v[i], Vec3{});
    } else {
      vx += p.v[i].x;
      zmax = std::max(zmax, p.x[i].z);
    }
  }
  // bench/README.md: flowing at mean vx ~ 1.4, top near z = 83.
  EXPECT_NEAR(vx / 35900.0, 1.38, 0.01);
  EXPECT_NEAR(zmax, 83.1, 0.1);
}

TEST(LammpsData, BenchmarkStateRoundTripsBitForBit) {
  const LammpsData a = read_lammps_data(CHUTE_BENCH_DATA, 2);
  TempDir dir;
  const std::string path = (dir / "again.data").string();
  write_lammps_data(path, a.box, a.particles);
  const LammpsData b = read_lammps_data(path, 2);
  expect_same_state(a.particles, b.particles);
  EXPECT_EQ(a.particles.id, b.particles.id);
}

// A valid two-atom file; tests break one thing in it.
std::string two_atoms(const std::string& atom2 = "2 1 1 1.909859317102744 2.5 3 4",
                      const std::string& extra_header = "") {
  return "a test file\n\n2 atoms\n2 atom types\n" + extra_header +
         "0 10 xlo xhi\n0 10 ylo yhi\n-1 10 zlo zhi\n\nAtoms # sphere\n\n"
         "1 2 1 1.909859317102744 1 1 0.2 0 0 0\n" +
         atom2 + "\n\nVelocities\n\n1 0 0 0 0 0 0\n2 0.5 0 0 0 1 0\n";
}

TEST(LammpsData, AcceptsTheHandWrittenFile) {
  TempDir dir;
  write_text(dir / "ok.data", two_atoms());
  const LammpsData d = read_lammps_data((dir / "ok.data").string(), 2);
  ASSERT_EQ(d.particles.size(), 2u);
  EXPECT_TRUE(d.particles.frozen[0]);
  EXPECT_EQ(d.particles.x[1], (Vec3{2.5, 3.0, 4.0}));
  EXPECT_EQ(d.particles.omega[1], (Vec3{0.0, 1.0, 0.0}));
}

// LAMMPS' read_data starts atoms without a Velocities section at rest; so
// does chute, spins included.
TEST(LammpsData, AFileWithoutVelocitiesStartsAtRest) {
  TempDir dir;
  std::string text = two_atoms();
  text.erase(text.find("\nVelocities"));
  write_text(dir / "still.data", text);
  const LammpsData d = read_lammps_data((dir / "still.data").string(), 2);
  ASSERT_EQ(d.particles.size(), 2u);
  EXPECT_EQ(d.particles.x[1], (Vec3{2.5, 3.0, 4.0}));
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(d.particles.v[i], Vec3{}) << i;
    EXPECT_EQ(d.particles.omega[i], Vec3{}) << i;
  }
  EXPECT_TRUE(d.particles.frozen[0]);
  EXPECT_FALSE(d.particles.frozen[1]);
}

TEST(LammpsData, ShiftsTheOriginAndKeepsZ) {
  TempDir dir;
  std::string text = two_atoms();
  text.replace(text.find("0 10 xlo"), 8, "-5 5 xlo");
  write_text(dir / "shifted.data", text);
  const LammpsData d = read_lammps_data((dir / "shifted.data").string(), 2);
  EXPECT_EQ(d.x_origin, -5.0);
  EXPECT_EQ(d.particles.x[1], (Vec3{7.5, 3.0, 4.0}));
}

TEST(LammpsData, RejectsANonUnitDiameterNamingTheLine) {
  TempDir dir;
  write_text(dir / "poly.data", two_atoms("2 1 0.9 1.909859317102744 2.5 3 4"));
  const std::string e = read_error(dir / "poly.data");
  EXPECT_NE(e.find("poly.data:12: diameter 0.9 of atom 2"), std::string::npos) << e;
  EXPECT_NE(e.find("monodisperse d = 1 only"), std::string::npos) << e;
}

TEST(LammpsData, RejectsATruncatedFileNamingTheLine) {
  TempDir dir;
  const ChuteState s = flowing_chute();
  write_lammps_data((dir / "full.data").string(), s.box, s.particles);
  const std::string text = read_text(dir / "full.data");
  // Keep 31 lines: the Atoms keyword is line 10, its first atom line 12.
  std::size_t pos = 0;
  for (int line = 0; line < 31; ++line) pos = text.find('\n', pos) + 1;
  write_text(dir / "cut.data", text.substr(0, pos));
  const std::string e = read_error(dir / "cut.data");
  EXPECT_NE(e.find("cut.data:31: end of file in the Atoms section after 20 of"),
            std::string::npos) << e;

  // A gzip stream cut short is a read error, not a short file.
  write_lammps_data((dir / "full.data.gz").string(), s.box, s.particles);
  const std::string gz = read_text(dir / "full.data.gz");
  write_text(dir / "cut.data.gz", gz.substr(0, gz.size() / 2));
  const std::string egz = read_error(dir / "cut.data.gz");
  EXPECT_NE(egz.find("cut.data.gz: read error after line"), std::string::npos) << egz;
  EXPECT_NE(egz.find("truncated or corrupt"), std::string::npos) << egz;
}

TEST(LammpsData, RejectsWhatChuteCannotRepresent) {
  TempDir dir;
  struct Case {
    std::string text, expected;
  };
  const std::string ok_atom = "2 1 1 1.909859317102744 2.5 3 4";
  const std::vector<Case> cases = {
      {two_atoms("2 1 1 1.0 2.5 3 4"), ":12: density 1 of atom 2 gives mass 0.52"},
      {two_atoms("2 1 1 1.909859317102744 2.5 3"), ":12: Atoms line has 6 columns"},
      {two_atoms("1 1 1 1.909859317102744 2.5 3 4"), ":12: duplicate atom id 1"},
      {two_atoms("2 3 1 1.909859317102744 2.5 3 4"), ":12: type 3 of atom 2 is outside [1, 2]"},
      {two_atoms("2 1 1 1.909859317102744 2.5 3 4 0 0 1"), ":12: image flag iz = 1"},
      {two_atoms("2 1 1 1.909859317102744 2.5 3 x"), ":12: z 'x' is not a number"},
      {two_atoms(ok_atom, "0.5 0 0 xy xz yz\n"), ":5: triclinic box"},
      {two_atoms(ok_atom, "3 bonds\n"), ":5: 3 bonds: atom_style sphere has no bonds"},
      {two_atoms(ok_atom, "7 widgets\n"), ":5: unknown header line '7 widgets'"},
      {"t\n\n1 atoms\n1 atom types\n0 10 xlo xhi\n0 10 ylo yhi\n\nAtoms # atomic\n\n1 1 0 0 0\n",
       ":8: Atoms section of atom_style atomic"},
      {"t\n\n1 atoms\n1 atom types\n0 10 xlo xhi\n\nAtoms\n\n", ":7: Atoms section before the 'xlo"},
      {"t\n\n1 atoms\n1 atom types\n0 10 xlo xhi\n0 10 ylo yhi\n\nBonds\n\n1 1 1 2\n",
       ":8: unsupported section or line 'Bonds'"},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto path = dir / ("bad" + std::to_string(k) + ".data");
    write_text(path, cases[k].text);
    const std::string e = read_error(path);
    EXPECT_NE(e.find(path.string() + cases[k].expected), std::string::npos)
        << "case " << k << ": " << e;
  }
  // A base sphere that moves.
  std::string moving = two_atoms();
  moving.replace(moving.find("1 0 0 0 0 0 0"), 13, "1 0 0 0.1 0 0 0");
  write_text(dir / "moving.data", moving);
  EXPECT_NE(read_error(dir / "moving.data").find(":16: atom 1 of the frozen type 2 moves"),
            std::string::npos)
      << read_error(dir / "moving.data");
  EXPECT_NE(read_error(dir / "absent.data").find("absent.data: cannot open"), std::string::npos);
}

TEST(LammpsDump, SnapshotsHaveTheDumpCustomLayout) {
  const ChuteState s = flowing_chute();
  TempDir dir;
  const auto path = dir / "traj.dump";
  {
    LammpsDumpWriter w(path.string());
    w.write(0, s.box, s.particles);
    w.write(100, s.box, s.particles);
    // Flushed: the file holds both snapshots before the writer closes.
    std::ifstream in(path);
    int items = 0;
    for (std::string l; std::getline(in, l);) items += l.rfind("ITEM: TIMESTEP", 0) == 0;
    EXPECT_EQ(items, 2);
  }
  std::ifstream in(path);
  const Particles& p = s.particles;
  double zmin = 1e9, zmax = -1e9;
  for (const Vec3& x : p.x) {
    zmin = std::min(zmin, x.z);
    zmax = std::max(zmax, x.z);
  }
  for (std::int64_t step : {0, 100}) {
    std::string l;
    std::getline(in, l);
    EXPECT_EQ(l, "ITEM: TIMESTEP");
    std::getline(in, l);
    EXPECT_EQ(std::stoll(l), step);
    std::getline(in, l);
    EXPECT_EQ(l, "ITEM: NUMBER OF ATOMS");
    std::getline(in, l);
    ASSERT_EQ(std::stoul(l), p.size());
    std::getline(in, l);
    EXPECT_EQ(l, "ITEM: BOX BOUNDS pp pp ff");
    double lo = 0, hi = 0;
    in >> lo >> hi;
    EXPECT_EQ(lo, 0.0);
    EXPECT_EQ(hi, s.box.lx);
    in >> lo >> hi;
    EXPECT_EQ(hi, s.box.ly);
    in >> lo >> hi;
    EXPECT_DOUBLE_EQ(lo, zmin - 0.5);
    EXPECT_DOUBLE_EQ(hi, zmax + 0.5);
    std::getline(in, l);
    std::getline(in, l);
    EXPECT_EQ(l, "ITEM: ATOMS id type x y z vx vy vz wx wy wz");
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::getline(in, l);
      std::istringstream row(l);
      std::int64_t id = 0;
      int type = 0;
      double c[9];
      row >> id >> type;
      for (double& x : c) row >> x;
      ASSERT_FALSE(row.fail()) << l;
      EXPECT_EQ(id, p.id[i]);
      EXPECT_EQ(type, p.frozen[i] ? 2 : 1);
      const Vec3 want[3] = {p.x[i], p.v[i], p.omega[i]};
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(c[3 * k], want[k].x, 1e-8 * (1.0 + std::abs(want[k].x)));
        EXPECT_NEAR(c[3 * k + 1], want[k].y, 1e-8 * (1.0 + std::abs(want[k].y)));
        EXPECT_NEAR(c[3 * k + 2], want[k].z, 1e-8 * (1.0 + std::abs(want[k].z)));
      }
    }
  }
  std::string rest;
  EXPECT_FALSE(std::getline(in, rest) && !rest.empty());
}

// Debian's LAMMPS, if installed (not a CI dependency).
std::string find_lmp() {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');) {
    const std::filesystem::path exe = std::filesystem::path(d) / "lmp";
    if (!d.empty() && ::access(exe.c_str(), X_OK) == 0) return exe.string();
  }
  return "";
}

TEST(LammpsData, LammpsReadsOurFileAndWritesItBackUnchanged) {
  const std::string lmp = find_lmp();
  if (lmp.empty()) GTEST_SKIP() << "lmp (Debian package lammps) is not installed";
  const ChuteState s = flowing_chute();
  TempDir dir;
  write_lammps_data((dir / "ours.data").string(), s.box, s.particles);
  write_text(dir / "in.rewrite",
             "units lj\natom_style sphere\nboundary p p f\nread_data " +
                 (dir / "ours.data").string() + "\nwrite_data " +
                 (dir / "theirs.data").string() + " nocoeff\n");
  const auto r = test_support::run_process(
      {lmp, "-in", (dir / "in.rewrite").string(), "-log", (dir / "log.lammps").string(),
       "-screen", "none"});
  ASSERT_EQ(r.exit_status, 0) << r.out << r.err << read_text(dir / "log.lammps");
  const LammpsData theirs = read_lammps_data((dir / "theirs.data").string(), 2);
  expect_same_state(s.particles, theirs.particles);
  EXPECT_EQ(theirs.box.lx, s.box.lx);
  EXPECT_EQ(theirs.box.ly, s.box.ly);
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    EXPECT_EQ(theirs.particles.id[i], s.particles.id[i] + 1);
}

}  // namespace
}  // namespace chute
