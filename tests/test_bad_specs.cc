// Every way a job spec can be wrong, through the real `chute run`: exit
// status 2, exactly one line on stderr that names the field (and for a
// value out of range the value and the allowed range), and no results
// directory left behind, because the spec is validated before it is made.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "jobs/job_spec_json.h"
#include "jobs/spec_convert.h"
#include "tests/subprocess.h"
#include "tests/temp_dir.h"
#include "tests/tiny_spec.h"

namespace {

using chute::test_support::lines_of;
using chute::test_support::run_process;
using chute::test_support::TempDir;
using chute::test_support::tiny_spec;
using chute::v1::JobSpec;

struct Rejection {
  std::string name;
  std::string json;
  std::vector<std::string> must_mention;  // substrings of the error line
};

std::string edited(const std::function<void(JobSpec&)>& edit) {
  JobSpec spec = tiny_spec();
  edit(spec);
  return chute::job::job_spec_to_json(spec);
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<Rejection> rejections() {
  return {
      {"MalformedJson", R"({"name": "tiny", "geometry": {"flowing_particles": 100)", {"invalid JSON"}},
      {"NotAnObject", "[1, 2]", {"JSON object"}},
      {"UnknownField", R"({"geometry": {"flowing_particle": 100}})",
       {"unknown field", "geometry.flowing_particle"}},
      {"UnknownTopLevelField", R"({"angle": 24})", {"unknown field", "angle"}},
      {"WrongType", R"({"geometry": {"flowing_particles": "many"}})",
       {"geometry.flowing_particles", "\"many\"", "integer"}},
      {"UnknownModel", R"({"contact": {"model": "HOOK"}})", {"contact.model", "HOOKE", "HERTZ"}},
      {"UnknownSpringFrame", R"({"contact": {"spring_frame": "ROLL"}})",
       {"contact.spring_frame", "ROTATE", "PROJECT"}},
      {"BothDampings", R"({"contact": {"restitution": 0.9, "gamma_n_per_tau": 50}})",
       {"contact.gamma_n_per_tau", "damping"}},
      {"MissingFlowingParticles",
       edited([](JobSpec& s) { s.mutable_geometry()->clear_flowing_particles(); }),
       {"geometry.flowing_particles is required"}},
      {"MissingKn", edited([](JobSpec& s) { s.mutable_contact()->clear_kn_mg_per_d(); }),
       {"contact.kn_mg_per_d is required"}},
      {"MissingDamping", edited([](JobSpec& s) { s.mutable_contact()->clear_damping(); }),
       {"contact.restitution", "contact.gamma_n_per_tau", "is required"}},
      {"MissingAngle", edited([](JobSpec& s) { s.clear_angle_deg(); }), {"angle_deg is required"}},
      {"MissingSampleTime", edited([](JobSpec& s) { s.mutable_run()->clear_sample_tau(); }),
       {"run.sample_tau is required"}},
      {"KnZero", edited([](JobSpec& s) { s.mutable_contact()->set_kn_mg_per_d(0.0); }),
       {"contact.kn_mg_per_d = 0 ", "allowed (0, inf)"}},
      {"KnNegative", edited([](JobSpec& s) { s.mutable_contact()->set_kn_mg_per_d(-5.0); }),
       {"contact.kn_mg_per_d = -5 ", "allowed (0, inf)"}},
      {"FlowingParticlesZero",
       edited([](JobSpec& s) { s.mutable_geometry()->set_flowing_particles(0); }),
       {"geometry.flowing_particles = 0 ", "allowed [1, "}},
      {"FlowingParticlesNegative",
       edited([](JobSpec& s) { s.mutable_geometry()->set_flowing_particles(-5); }),
       {"geometry.flowing_particles = -5 ", "allowed [1, "}},
      {"RestitutionZero", edited([](JobSpec& s) { s.mutable_contact()->set_restitution(0.0); }),
       {"contact.restitution = 0 ", "allowed (0, 1]"}},
      {"RestitutionAboveOne", edited([](JobSpec& s) { s.mutable_contact()->set_restitution(1.5); }),
       {"contact.restitution = 1.5 ", "allowed (0, 1]"}},
      {"FrictionNegative", edited([](JobSpec& s) { s.mutable_contact()->set_friction(-0.1); }),
       {"contact.friction = -0.1 ", "allowed [0, inf)"}},
      {"AngleNegative", edited([](JobSpec& s) { s.set_angle_deg(-1.0); }),
       {"angle_deg = -1 ", "allowed [0, 90)"}},
      {"AngleNinety", edited([](JobSpec& s) { s.set_angle_deg(90.0); }),
       {"angle_deg = 90 ", "allowed [0, 90)"}},
      // protobuf JSON writes and reads non-finite doubles as strings.
      {"KnNaN", edited([](JobSpec& s) { s.mutable_contact()->set_kn_mg_per_d(kNaN); }),
       {"contact.kn_mg_per_d = nan "}},
      {"RestitutionNaN", edited([](JobSpec& s) { s.mutable_contact()->set_restitution(kNaN); }),
       {"contact.restitution = nan "}},
      {"AngleNaN", edited([](JobSpec& s) { s.set_angle_deg(kNaN); }), {"angle_deg = nan "}},
      {"SampleTimeInfinite", edited([](JobSpec& s) { s.mutable_run()->set_sample_tau(kInf); }),
       {"run.sample_tau = inf "}},
      {"OneSteadyWindow", edited([](JobSpec& s) { s.mutable_run()->set_steady_windows(1); }),
       {"run.steady_windows = 1 ", "allowed [2, 64]"}},
      {"OneRheologyStretch", edited([](JobSpec& s) { s.mutable_output()->set_rheology_stretches(1); }),
       {"output.rheology_stretches = 1 ", "allowed [2, 64]"}},
      {"BaseLengthNaN", edited([](JobSpec& s) { s.mutable_geometry()->set_base_length_d(kNaN); }),
       {"geometry.base_length_d = nan "}},
  };
}

// Names the case in test listings instead of dumping its bytes.
void PrintTo(const Rejection& r, std::ostream* os) { *os << r.name; }

class BadSpec : public ::testing::TestWithParam<Rejection> {};

TEST_P(BadSpec, IsRejectedWithOneLineNamingTheFieldAndNoOutput) {
  const Rejection& r = GetParam();
  const TempDir dir;
  const std::filesystem::path spec = dir / "spec.json", out = dir / "out";
  std::ofstream(spec) << r.json;

  const auto result = run_process({CHUTE_BIN, "run", spec.string(), "--out", out.string()});

  EXPECT_EQ(result.exit_status, 2) << result.err;
  const auto lines = lines_of(result.err);
  ASSERT_EQ(lines.size(), 1u) << result.err;
  EXPECT_TRUE(lines[0].starts_with("chute: error: ")) << lines[0];
  for (const std::string& text : r.must_mention)
    EXPECT_NE(lines[0].find(text), std::string::npos) << "'" << text << "' not in: " << lines[0];
  EXPECT_TRUE(result.out.empty()) << result.out;
  EXPECT_FALSE(std::filesystem::exists(out));
}

INSTANTIATE_TEST_SUITE_P(Rejections, BadSpec, ::testing::ValuesIn(rejections()),
                         [](const auto& test) { return test.param.name; });

// The rejections above must fail for their own reason, not the base's.
TEST(BadSpecBase, TinySpecIsValid) { EXPECT_NO_THROW(chute::job::to_run_config(tiny_spec())); }

TEST(BadSpecBase, NonFiniteNumbersReachTheBinaryAsStrings) {
  const std::string json = edited([](JobSpec& s) { s.set_angle_deg(kNaN); });
  EXPECT_NE(json.find("\"NaN\""), std::string::npos) << json;
}

TEST(BadCommandLine, ThreadsZeroIsRejected) {
  const TempDir dir;
  const std::filesystem::path spec = dir / "spec.json", out = dir / "out";
  std::ofstream(spec) << chute::job::job_spec_to_json(tiny_spec());
  const auto result =
      run_process({CHUTE_BIN, "run", spec.string(), "--out", out.string(), "--threads", "0"});
  EXPECT_EQ(result.exit_status, 2);
  const auto lines = lines_of(result.err);
  ASSERT_EQ(lines.size(), 1u) << result.err;
  EXPECT_NE(lines[0].find("--threads"), std::string::npos) << lines[0];
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(BadCommandLine, MissingSpecFileIsRejected) {
  const TempDir dir;
  const auto result = run_process(
      {CHUTE_BIN, "run", (dir / "nope.json").string(), "--out", (dir / "out").string()});
  EXPECT_EQ(result.exit_status, 2);
  const auto lines = lines_of(result.err);
  ASSERT_EQ(lines.size(), 1u) << result.err;
  EXPECT_NE(lines[0].find("nope.json"), std::string::npos) << lines[0];
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST(BadCommandLine, UnknownCommandAndMissingOutAreUsageErrors) {
  EXPECT_EQ(run_process({CHUTE_BIN, "frobnicate"}).exit_status, 2);
  const auto result = run_process({CHUTE_BIN, "run", "spec.json"});
  EXPECT_EQ(result.exit_status, 2);
  EXPECT_EQ(lines_of(result.err).size(), 1u) << result.err;
}

}  // namespace
