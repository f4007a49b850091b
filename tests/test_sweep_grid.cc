// The one grid expansion (jobs/sweep_grid.h) that chuted, `chute
// sweep` and `chute run --set` share, and the one rule for results
// directory names (client/results_dir.h).
#include <gtest/gtest.h>

#include "client/results_dir.h"
#include "jobs/sweep_grid.h"
#include "tests/service_specs.h"

namespace chute {
namespace {

using job::SweepGrid;

SweepGrid grid_of(std::vector<std::string> sets) {
  SweepGrid g;
  g.base = test_support::quick_spec();
  for (const auto& s : sets) g.axes.push_back(job::parse_axis(s));
  return g;
}

TEST(SweepGrid, TheFirstAxisIsSlowestAndNamesCarryTheValues) {
  const auto points = job::expand_sweep(grid_of({"angle_deg=22,24", "contact.kn_mg_per_d=1e5,2e5"}));
  ASSERT_EQ(points.size(), 4u);
  EXPECT_EQ(points[0].name, "quick-angle_deg=22-kn_mg_per_d=1e5");
  EXPECT_EQ(points[1].name, "quick-angle_deg=22-kn_mg_per_d=2e5");
  EXPECT_EQ(points[2].name, "quick-angle_deg=24-kn_mg_per_d=1e5");
  EXPECT_EQ(points[3].name, "quick-angle_deg=24-kn_mg_per_d=2e5");
  EXPECT_EQ(points[3].spec.angle_deg(), 24.0);
  EXPECT_EQ(points[3].spec.contact().kn_mg_per_d(), 2e5);
  EXPECT_EQ(points[3].spec.name(), points[3].name);
}

TEST(SweepGrid, ARangeIsReplicas) {
  const auto points = job::expand_sweep(grid_of({"angle_deg=22", "geometry.seed=1..4"}));
  ASSERT_EQ(points.size(), 4u);
  for (unsigned k = 0; k < 4; ++k) EXPECT_EQ(points[k].spec.geometry().seed(), k + 1);
  EXPECT_EQ(points[3].name, "quick-angle_deg=22-seed=4");
  EXPECT_THROW(job::parse_axis("geometry.seed=4..1"), job::SweepGridError);
  EXPECT_THROW(job::parse_axis("geometry.seed=1..x"), job::SweepGridError);
  EXPECT_THROW(job::parse_axis("geometry.seed=1..100000"), job::SweepGridError);
  EXPECT_THROW(job::parse_axis("geometry.seed="), job::SweepGridError);
  EXPECT_THROW(job::parse_axis("angle_deg=22,,24"), job::SweepGridError);
}

TEST(SweepGrid, AFieldThatIsNotThereNamesThePointAndTheField) {
  try {
    (void)job::expand_sweep(grid_of({"angle_deg=22,24", "contact.kn_per_d=1e5"}));
    FAIL() << "expanded";
  } catch (const job::SweepPointError& e) {
    EXPECT_NE(std::string(e.what()).find("point 1 of 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("contact.kn_per_d: no such spec field"), std::string::npos) << e.what();
  }
  try {
    (void)job::expand_sweep(grid_of({"contact.model=HOOKE,SPRINGY"}));
    FAIL() << "expanded";
  } catch (const job::SweepPointError& e) {
    EXPECT_NE(std::string(e.what()).find("point 2 of 2 (contact.model=SPRINGY)"), std::string::npos) << e.what();
  }
  EXPECT_THROW(job::expand_sweep(grid_of({"geometry.seed=-1"})), job::SweepPointError);
  EXPECT_THROW(job::expand_sweep(grid_of({"angle_deg=nan"})), job::SweepPointError);
  EXPECT_THROW(job::expand_sweep(grid_of({"geometry=1"})), job::SweepPointError);  // a section
  EXPECT_THROW(job::expand_sweep(grid_of({"angle_deg=22", "angle_deg=24"})), job::SweepGridError);
  EXPECT_THROW(job::expand_sweep(grid_of({"angle_deg=22,22"})), job::SweepGridError);  // the same job twice
}

TEST(SweepGrid, AValueOutOfRangeIsFoundWhenThePointsAreFilled) {
  const auto points = job::expand_sweep(grid_of({"contact.restitution=0.5,1.5,0.7"}));
  try {
    (void)job::filled_points(points);
    FAIL() << "filled";
  } catch (const job::SweepPointError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("point 2 of 3 (contact.restitution=1.5)"), std::string::npos) << m;
    EXPECT_NE(m.find("contact.restitution"), std::string::npos) << m;
  }
  const auto good = job::filled_points(job::expand_sweep(grid_of({"contact.restitution=0.5,0.7"})));
  ASSERT_EQ(good.size(), 2u);
  EXPECT_TRUE(good[1].spec.has_run());  // filled: defaults written
}

TEST(SweepGrid, PointsFromCsv) {
  std::vector<std::string> fields;
  std::vector<std::vector<std::string>> rows;
  job::parse_points_csv("# kn and angle\nangle_deg, contact.kn_mg_per_d\r\n22,1e5\n\n\"24\",2e5\n", fields, rows);
  ASSERT_EQ(fields, (std::vector<std::string>{"angle_deg", "contact.kn_mg_per_d"}));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1], (std::vector<std::string>{"24", "2e5"}));
  SweepGrid g;
  g.base = test_support::quick_spec();
  g.point_fields = fields;
  g.points = rows;
  const auto points = job::expand_sweep(g);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[1].name, "quick-angle_deg=24-kn_mg_per_d=2e5");
  try {
    job::parse_points_csv("angle_deg,run.sample_tau\n22,1\n24\n", fields, rows);
    FAIL() << "parsed";
  } catch (const job::SweepGridError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(job::parse_points_csv("angle_deg\n", fields, rows), job::SweepGridError);
  EXPECT_THROW(job::parse_points_csv("angle_deg\n\"22\n", fields, rows), job::SweepGridError);
  // A grid and a list at once, or neither.
  g.axes.push_back(job::parse_axis("angle_deg=22"));
  EXPECT_THROW(job::expand_sweep(g), job::SweepGridError);
}

TEST(ResultsDirName, BoundedReadableAndSafe) {
  EXPECT_EQ(cli::results_dir_name("quick-angle_deg=22-kn_mg_per_d=1e5"), "quick-angle_deg=22-kn_mg_per_d=1e5");
  EXPECT_EQ(cli::results_dir_name("a/b c\x1b[2J", "-j12"), "a_b_c__2J-j12");
  EXPECT_EQ(cli::results_dir_name(".."), "_.");
  EXPECT_EQ(cli::results_dir_name(""), "job");
  const std::string long_name(250, 'x');
  const std::string cut = cli::results_dir_name(long_name, "-j0123456789");
  EXPECT_LE(cut.size(), cli::kMaxDirNameBytes + 9 + 12);
  EXPECT_EQ(cut.substr(0, 10), "xxxxxxxxxx");
  // Two long names that differ only past the cut stay apart.
  EXPECT_NE(cli::results_dir_name(long_name + "a"), cli::results_dir_name(long_name + "b"));
  // CJK stays readable and is cut at a character boundary (3 bytes each).
  std::string cjk;
  for (int i = 0; i < 90; ++i) cjk += "\xe6\xb5\x81";  // 流
  const std::string c = cli::results_dir_name(cjk);
  EXPECT_EQ(c.substr(0, 6), "\xe6\xb5\x81\xe6\xb5\x81");
  EXPECT_LE(c.size(), cli::kMaxDirNameBytes + 9);
  EXPECT_EQ(c.find('~') % 3, 0u);
  // Invalid UTF-8 and C1 controls are not kept.
  EXPECT_EQ(cli::results_dir_name("a\xff\xc2\x85z"), "a___z");
}

}  // namespace
}  // namespace chute
