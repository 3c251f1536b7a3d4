// The liftopt command line as a user meets it: exit statuses, messages on stderr, and no half-written files.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

#include "run_liftopt.hpp"

namespace {

using cli_testing::Result;
Result liftopt(const std::string& args) { return cli_testing::run(args); }

std::string config(const std::string& name) { return std::string(LIFTOPT_SOURCE_DIR) + "/configs/" + name; }

std::filesystem::path scratch() {
  auto d = std::filesystem::temp_directory_path() / "liftopt_cli_test";
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

TEST(Cli, NoCommandIsAnInputError) {
  const Result r = liftopt("");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("A subcommand is required"), std::string::npos) << r.output;
}

TEST(Cli, MissingConfigFile) {
  const Result r = liftopt("geometry /nonexistent/mill.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("liftopt: error: /nonexistent/mill.toml: no such file"), std::string::npos) << r.output;
}

TEST(Cli, UnknownKeyFromTheCommandLine) {
  const Result r = liftopt("geometry " + config("tehran_lab_mill.toml") + " --set lifters.heigth_m=0.01");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--set lifters.heigth_m=0.01: lifters.heigth_m: unknown key"), std::string::npos) << r.output;
}

TEST(Cli, BadInputWritesNoOutputFile) {
  const auto json = scratch() / "never.json";
  std::filesystem::remove(json);
  const Result r = liftopt("evaluate " + config("tehran_lab_mill.toml") + " --set mill.speed_rpm=-5 --json " + json.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("mill.speed_rpm: out of range (got -5"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(json));
}

TEST(Cli, UnknownProfileListsTheKnownOnes) {
  const Result r = liftopt("geometry " + config("tehran_lab_mill.toml") + " --set lifters.profile=hexagonal");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("allowed: rectangular, trapezoidal, triangular, ladder, semicircle, tilted_roof"), std::string::npos)
      << r.output;
}

TEST(Cli, SweepRejectsABadGridBeforeAnyRun) {
  const Result r = liftopt("sweep " + config("tehran_lab_mill.toml") + " --grid lifters.count=4,x --csv ''");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("design [count=x]"), std::string::npos) << r.output;
}
