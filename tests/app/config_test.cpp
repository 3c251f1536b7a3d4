// Config reading: the shipped configs load, overrides work, and every kind of bad input gives its own message
// naming the file, line and column, the key, the bad value and what is allowed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <unistd.h>

#include "app/config.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

using liftopt::app::Config;
using liftopt::app::load_config;
using liftopt::core::InputError;

namespace {

std::string config_path(const std::string& name) { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/" + name; }

/// A scratch TOML file for one test.
std::string write_temp(const std::string& name, const std::string& text) {
  // One folder per process: ctest -j runs these tests as parallel processes, which must not share a file.
  const auto dir = std::filesystem::temp_directory_path() / ("liftopt_config_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

const char* kMinimal = R"([mill]
diameter_m = 0.25
length_m = 0.2
speed_rpm = 60
shell_material = "steel"

[lifters]
count = 4
profile = "rectangular"
height_m = 0.006
width_m = 0.02
material = "steel"

[[media]]
diameter_m = 0.02
count = 100
material = "steel"

[materials.steel]
density_kg_m3 = 7800
youngs_modulus_Pa = 1e8
poisson_ratio = 0.3
)";

/// All problems of loading `text` (empty when it loads).
std::vector<std::string> problems_of(const std::string& text, const std::vector<std::string>& overrides = {},
                                     const std::string& name = "case.toml") {
  try {
    load_config(write_temp(name, text), overrides);
  } catch (const InputError& e) {
    return e.problems();
  }
  return {};
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

::testing::AssertionResult has_problem(const std::vector<std::string>& problems, const std::string& pattern) {
  const std::regex re(pattern);
  for (const auto& p : problems)
    if (std::regex_search(p, re)) return ::testing::AssertionSuccess();
  auto r = ::testing::AssertionFailure() << "no problem matches /" << pattern << "/; got:";
  for (const auto& p : problems) r << "\n  " << p;
  return r;
}

}  // namespace

TEST(ShippedConfigs, LoadWithoutProblems) {
  for (const char* name : {"tehran_lab_mill.toml", "li2018_slice.toml", "bian_573.toml"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(load_config(config_path(name)));
  }
}

TEST(ShippedConfigs, TehranLabMillMatchesSeed000Table1) {
  const Config c = load_config(config_path("tehran_lab_mill.toml"));
  EXPECT_DOUBLE_EQ(c.mill.diameter_m, 0.25);
  EXPECT_DOUBLE_EQ(c.mill.length_m, 0.20);
  EXPECT_DOUBLE_EQ(c.mill.speed_rpm, 71);
  ASSERT_EQ(c.media.size(), 2u);
  EXPECT_EQ(c.media[0].count.value(), 90);
  EXPECT_EQ(c.media[1].count.value(), 500);
  // Nc = 42.3 / sqrt(0.25 - 0.025) = 89.18 rpm, so 71 rpm is 0.796 of critical.
  EXPECT_NEAR(c.mill.speed_fraction_critical, 71 / (42.3 / std::sqrt(0.225)), 1e-12);
  EXPECT_EQ(c.contact.model, "linear");
  // Table 4: walls and lids 4e5 N/m, balls Kn 6e5 / Ks 8e6 N/m, friction 0.25 (big) and 0.45 (small). The
  // lifters' published 1500 N/m is replaced by the wall value (see the comment in the config).
  EXPECT_DOUBLE_EQ(c.materials.at("plexiglas").kn_N_m.value(), 4e5);
  EXPECT_DOUBLE_EQ(c.materials.at("glass_big").ks_N_m.value(), 8e6);
  EXPECT_DOUBLE_EQ(c.materials.at("glass_big").friction, 0.25);
  EXPECT_DOUBLE_EQ(c.materials.at("glass_small").friction, 0.45);
  EXPECT_DOUBLE_EQ(c.materials.at("plastic").kn_N_m.value(), 4e5);
  EXPECT_EQ(c.search.objectives.size(), 4u);
}

TEST(ShippedConfigs, ShearModulusGivesYoungsModulus) {
  // E = 2 G (1 + nu) = 2 * 7e10 * 1.3 = 1.82e11 Pa for the steel of seed 001 Table 1.
  const Config c = load_config(config_path("li2018_slice.toml"));
  EXPECT_NEAR(c.materials.at("steel").youngs_modulus_Pa.value(), 1.82e11, 1e3);
  EXPECT_TRUE(c.mill.periodic_axial);
}

TEST(Overrides, SetChangesValuesWithTheSameChecks) {
  const std::string path = write_temp("ok.toml", kMinimal);
  const Config c = load_config(path, {"lifters.count=8", "lifters.profile=triangular", "media.0.count=50",
                                      "materials.steel.friction=0.3", "mill.speed_rpm=45.5"});
  EXPECT_EQ(c.lifters.count, 8);
  EXPECT_EQ(c.lifters.profile, "triangular");
  EXPECT_EQ(c.media[0].count.value(), 50);
  EXPECT_DOUBLE_EQ(c.materials.at("steel").friction, 0.3);
  EXPECT_DOUBLE_EQ(c.mill.speed_rpm, 45.5);

  try {
    load_config(path, {"lifters.count=-3"});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(has_problem(e.problems(), R"(^--set lifters.count=-3: lifters.count: out of range \(got -3; allowed 0 to 360\))"));
  }
  EXPECT_THROW(load_config(path, {"nonsense"}), InputError);
  EXPECT_THROW(load_config(path, {"media.7.count=3"}), InputError);
}

TEST(BadInput, MissingFile) {
  try {
    load_config("/nonexistent/mill.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.problems().at(0), "/nonexistent/mill.toml: no such file");
  }
}

TEST(BadInput, MalformedTomlNamesLineAndColumn) {
  const auto p = problems_of("[mill]\ndiameter_m = = 0.25\n", {}, "malformed.toml");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE(has_problem(p, R"(malformed\.toml:2:\d+: malformed TOML)"));
}

TEST(BadInput, UnknownKeyNamesTheKnownOnes) {
  const auto p = problems_of(replace(kMinimal, "speed_rpm = 60", "speed_rpm = 60\nspeeed_rpm = 61"));
  EXPECT_TRUE(has_problem(p, R"(case\.toml:5:\d+: mill\.speeed_rpm: unknown key \(known: diameter_m, length_m, speed_rpm)"));
}

TEST(BadInput, UnknownTopLevelTable) {
  const auto p = problems_of(std::string(kMinimal) + "\n[contct]\nmodel = \"linear\"\n");
  EXPECT_TRUE(has_problem(p, R"(contct: unknown key \(known: mill, lifters, media, materials, contact, run, search\))"));
}

TEST(BadInput, MissingRequiredKey) {
  const auto p = problems_of(replace(kMinimal, "diameter_m = 0.25\n", ""));
  EXPECT_TRUE(has_problem(p, R"(case\.toml: mill\.diameter_m: missing required key \[m\])"));
}

TEST(BadInput, WrongType) {
  const auto p = problems_of(replace(kMinimal, "count = 4", "count = \"four\""));
  EXPECT_TRUE(has_problem(p, R"(case\.toml:8:9: lifters\.count: must be an integer \(got a string "four"\))"));
}

TEST(BadInput, ValueOutOfRange) {
  const auto p = problems_of(replace(kMinimal, "diameter_m = 0.25", "diameter_m = -1"));
  EXPECT_TRUE(has_problem(p, R"(case\.toml:2:14: mill\.diameter_m: out of range \(got -1; allowed \[0\.02, 20\] m\))"));
}

TEST(BadInput, UnknownProfileNamesTheKnownOnes) {
  const auto p = problems_of(replace(kMinimal, "\"rectangular\"", "\"hexagonal\""));
  EXPECT_TRUE(has_problem(p, R"(lifters\.profile: unknown value \(got "hexagonal"; allowed: rectangular, trapezoidal, triangular, ladder, semicircle, tilted_roof\))"));
}

TEST(BadInput, KeyOfAnotherProfile) {
  const auto p = problems_of(replace(kMinimal, "width_m = 0.02", "width_m = 0.02\nstep_count = 3"));
  EXPECT_TRUE(has_problem(p, R"(lifters\.step_count: not used by profile 'rectangular' \(used by: ladder\))"));
}

TEST(BadInput, BothAlternativesGiven) {
  const auto p = problems_of(replace(kMinimal, "speed_rpm = 60", "speed_rpm = 60\nspeed_fraction_critical = 0.7"));
  EXPECT_TRUE(has_problem(p, R"(give either mill\.speed_rpm or mill\.speed_fraction_critical, not both)"));
}

TEST(BadInput, UnknownMaterial) {
  const auto p = problems_of(replace(kMinimal, "shell_material = \"steel\"", "shell_material = \"stell\""));
  EXPECT_TRUE(has_problem(p, R"(mill\.shell_material: unknown material "stell" \(defined: steel\))"));
}

TEST(BadInput, ModelParametersMissing) {
  const auto p = problems_of(std::string(kMinimal) + "\n[contact]\nmodel = \"linear\"\n");
  EXPECT_TRUE(has_problem(p, R"(materials\.steel\.kn_N_m: missing \(required by contact\.model = "linear"\))"));
}

TEST(BadInput, EveryProblemIsReportedAtOnce) {
  std::string text = replace(kMinimal, "diameter_m = 0.25", "diameter_m = -1");
  text = replace(text, "count = 4", "count = 4.5");
  text = replace(text, "density_kg_m3 = 7800", "density_kg_m3 = 7800\ncolour = \"grey\"");
  EXPECT_GE(problems_of(text).size(), 3u);
}

TEST(BadInput, BadObjective) {
  const auto p = problems_of(std::string(kMinimal) + "\n[search]\nobjectives = [\"net_power:up\"]\n");
  EXPECT_TRUE(has_problem(p, R"(search\.objectives: bad objective \(got "net_power:up"; allowed NAME:min or NAME:max)"));
}

TEST(BadInput, SuspiciousValuesWarn) {
  const std::string path = write_temp("warn.toml", replace(kMinimal, "speed_rpm = 60", "speed_rpm = 200"));
  const Config c = load_config(path);
  ASSERT_FALSE(c.warnings.empty());
  EXPECT_NE(c.warnings[0].find("above the critical speed"), std::string::npos);
}

// A media class can be left out with count = 0 (seed 000 Table 3 runs big balls only and small balls only); the
// critical speed then comes from the balls that remain, and a mill with no ball at all is an error.
TEST(Overrides, MediaCountZeroLeavesTheClassOut) {
  const Config c = load_config(config_path("tehran_lab_mill.toml"), {"media.big.count=0"});
  EXPECT_EQ(c.media[0].count.value(), 0);
  EXPECT_DOUBLE_EQ(c.largest_ball_diameter_m(), 0.016);
  try {
    load_config(config_path("tehran_lab_mill.toml"), {"media.big.count=0", "media.small.count=0"});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(has_problem(e.problems(), R"(media: every class has count = 0; the mill needs at least one ball)")) << e.what();
  }
}
