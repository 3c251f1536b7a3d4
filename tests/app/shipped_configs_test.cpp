// Every shipped config (configs/*.toml) runs every shipped command: geometry and trajectory with its defaults,
// evaluate and sweep with a short run. A config added to configs/ is tested without touching this file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <unistd.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/config.hpp"
#include "run_liftopt.hpp"

namespace {

std::vector<std::string> shipped_configs() {
  std::vector<std::string> out;
  for (const auto& f : std::filesystem::directory_iterator(std::string(LIFTOPT_SOURCE_DIR) + "/configs"))
    if (f.path().extension() == ".toml") out.push_back(f.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::filesystem::path scratch(const std::string& config, const std::string& what) {
  auto d = std::filesystem::temp_directory_path() / ("liftopt_shipped_configs_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  const auto p = d / (std::filesystem::path(config).stem().string() + "_" + what);
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + suffix);
  return p;
}

/// A short run that still passes through every phase: a twentieth of each media class (at least 2 balls),
/// no spin-up and a twentieth of a revolution measured. The full charges settle for minutes (the 573 mm mill's
/// 3,400 stiff steel balls), which is validation work, not what this test is for: that the command runs. A
/// window that short, straight after settling, is all transient (the 573 mm mill's books miss by about 7 %), so
/// the energy-balance flag is allowed here; what it guards is tested in cli_test.cpp.
std::string short_run(const std::string& path) {
  const liftopt::study::MillSpec c = liftopt::app::load_config(path);
  std::ostringstream os;
  for (std::size_t i = 0; i < c.media.size(); ++i) {
    const auto& m = c.media[i];
    if (m.count) os << "--set media." << i << ".count=" << (*m.count == 0 ? 0 : std::max(2, *m.count / 20)) << " ";
    else if (m.fill_fraction) os << "--set media." << i << ".fill_fraction=" << *m.fill_fraction / 20 << " ";
    else if (m.mass_kg) os << "--set media." << i << ".mass_kg=" << *m.mass_kg / 20 << " ";
    else if (m.ball_filling_fraction) os << "--set media." << i << ".ball_filling_fraction=" << *m.ball_filling_fraction / 20 << " ";
    // interstitial_filling: a share of the (smaller) ball bed's voids, so the ore shrinks with it
  }
  os << "--set run.spinup_revolutions=0 --set run.measured_revolutions=0.05 --set run.allow_energy_mismatch=true";
  return os.str();
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class ShippedConfig : public testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(ShippedConfig, Geometry) {
  const cli_testing::Result r = cli_testing::run("geometry " + GetParam());
  EXPECT_EQ(r.status, 0) << r.output;
}

TEST_P(ShippedConfig, Trajectory) {
  const cli_testing::Result r = cli_testing::run("trajectory " + GetParam());
  EXPECT_EQ(r.status, 0) << r.output;
}

TEST_P(ShippedConfig, EvaluateShortRun) {
  const auto json = scratch(GetParam(), "evaluate.json");
  const cli_testing::Result r = cli_testing::run("evaluate " + GetParam() + " " + short_run(GetParam()) + " --quiet --json " + json.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read(json));
  EXPECT_TRUE(j["net_power_W"].is_number()) << j.dump();
}

TEST_P(ShippedConfig, SweepShortRun) {
  const auto json = scratch(GetParam(), "sweep.json");
  const cli_testing::Result r =
      cli_testing::run("sweep " + GetParam() + " " + short_run(GetParam()) + " --grid run.seed=1 --json " + json.string() +
                       " --csv " + scratch(GetParam(), "sweep.csv").string() + " --archive " + scratch(GetParam(), "sweep.db").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read(json));
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["status"], "ok") << j.dump();
}

// The config's own [search] table, two designs of the short run, then pareto on the archive it left: the front's
// CSV and plot are written by both.
TEST_P(ShippedConfig, OptimizeAndParetoShortRun) {
  const auto archive = scratch(GetParam(), "search.db");
  const auto csv = scratch(GetParam(), "pareto.csv");
  const cli_testing::Result r =
      cli_testing::run("optimize " + GetParam() + " " + short_run(GetParam()) + " --budget 2 --archive " + archive.string() +
                       " --csv " + csv.string() + " --plot " + scratch(GetParam(), "pareto.svg").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("hypervolume"), std::string::npos) << r.output;
  std::filesystem::remove(csv);
  const cli_testing::Result p = cli_testing::run("pareto " + archive.string() + " --csv " + csv.string() + " --plot " +
                                                 scratch(GetParam(), "front.svg").string());
  ASSERT_EQ(p.status, 0) << p.output;
  EXPECT_TRUE(std::filesystem::exists(csv));
}

INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfig, testing::ValuesIn(shipped_configs()),
                         [](const testing::TestParamInfo<std::string>& i) { return std::filesystem::path(i.param).stem().string(); });
