// `liftopt trajectory` on every config shipped in configs/, with the command's defaults (charge incline 35 deg,
// the config's largest ball, speed and lifter): each must run. A config with a charge too small for the default
// incline once stopped with "charge toe_angle_deg must be in (90, 270)".
#include <gtest/gtest.h>

#include <filesystem>

#include "run_liftopt.hpp"

TEST(TrajectoryCommand, RunsEveryShippedConfigWithItsDefaults) {
  int configs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(LIFTOPT_SOURCE_DIR) + "/configs")) {
    if (entry.path().extension() != ".toml") continue;
    ++configs;
    const cli_testing::Result r = cli_testing::run("trajectory " + entry.path().string());
    EXPECT_EQ(r.status, 0) << entry.path() << ":\n" << r.output;
    EXPECT_NE(r.output.find("outcome\n"), std::string::npos) << entry.path() << ":\n" << r.output;  // the table's header
    EXPECT_NE(r.output.find("shoulder"), std::string::npos) << entry.path() << ":\n" << r.output;
  }
  EXPECT_GE(configs, 3) << "the shipped configs were not found";
}

// Seed 001's slice holds 1.7 % bulk fill: at the default 35 deg its charge spans 50 deg of shell, all on the
// rising side, and the command says so.
TEST(TrajectoryCommand, SaysWhenTheChargeLiesWhollyOnTheRisingSide) {
  const cli_testing::Result r = cli_testing::run("trajectory " + std::string(LIFTOPT_SOURCE_DIR) + "/configs/li2018_slice.toml");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(toe 280 deg, shoulder 330 deg)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("it lies wholly on the rising side, its toe past the bottom (270 deg)"), std::string::npos) << r.output;
}

// Every column's header names its unit; the speed is a fraction of the critical speed (the header said only
// "speed", a bare number beside "flight s" and "v impact m/s").
TEST(TrajectoryCommand, EveryColumnHeaderNamesItsUnit) {
  const cli_testing::Result r =
      cli_testing::run("trajectory " + std::string(LIFTOPT_SOURCE_DIR) + "/configs/tehran_lab_mill.toml --face-angle 10 --speed 0.7");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("  face deg  speed of crit. release     from vertical flight s    impact     v impact m/s  outcome\n"
                          "  10        0.7            "),
            std::string::npos)
      << r.output;
}
