#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "run_liftopt.hpp"

// The averages of `liftopt evaluate` carry a standard error over the measured revolutions, in the report and in
// the JSON beside the mean (the rule: every average printed has one).
namespace {

struct TinyRun {
  cli_testing::Result result;
  nlohmann::json json;
};

// One tiny lab-mill run of two measured revolutions, shared by the tests below (a few seconds of DEM).
const TinyRun& tiny_run() {
  static const TinyRun run = [] {
    TinyRun r;
    const auto dir = cli_testing::scratch_folder("report_stderr");
    const std::string json = (dir / "tiny.json").string();
    r.result = cli_testing::run(std::string("evaluate ") + LIFTOPT_SOURCE_DIR + "/configs/tehran_lab_mill.toml" +
                                " --set media.big.count=0 --set media.small.count=40 --set mill.length_m=0.04"
                                " --set run.spinup_revolutions=0.5 --set run.measured_revolutions=2 --set run.threads=1"
                                " --json " + json);
    std::ifstream in(json);
    if (in) r.json = nlohmann::json::parse(in);
    return r;
  }();
  return run;
}

bool finite_positive(const nlohmann::json& x) { return x.is_number() && std::isfinite(x.get<double>()) && x.get<double>() > 0; }

}  // namespace

TEST(ReportStderr, ContactsBegunPerSecondHasAStandardErrorOverRevolutions) {
  const TinyRun& r = tiny_run();
  ASSERT_EQ(r.result.status, 0) << r.result.output;
  EXPECT_TRUE(std::regex_search(r.result.output, std::regex(R"(contacts begun +[0-9.e+-]+ ± [0-9.e+-]+ +per s)"))) << r.result.output;
  ASSERT_TRUE(r.json.contains("contacts_stderr_per_s")) << r.json.dump(1);
  EXPECT_TRUE(finite_positive(r.json["contacts_stderr_per_s"])) << r.json["contacts_stderr_per_s"];
}

TEST(ReportStderr, EachMaterialPairsCollisionRateHasAStandardErrorOverRevolutions) {
  const TinyRun& r = tiny_run();
  ASSERT_EQ(r.result.status, 0) << r.result.output;
  EXPECT_TRUE(std::regex_search(r.result.output, std::regex(R"(collisions glass_small/plexiglas: [0-9.e+-]+ ± [0-9.e+-]+ per s)"))) << r.result.output;
  const nlohmann::json& pairs = r.json["collisions_by_material_pair"];
  ASSERT_FALSE(pairs.empty()) << r.json.dump(1);
  for (const auto& [pair, m] : pairs.items()) {
    ASSERT_TRUE(m.contains("collisions_stderr_per_s")) << pair;
    EXPECT_TRUE(finite_positive(m["collisions_stderr_per_s"])) << pair << ": " << m["collisions_stderr_per_s"];
  }
}

TEST(ReportStderr, TheLifterLoadsMeanForceHasAStandardErrorOverRevolutions) {
  const TinyRun& r = tiny_run();
  ASSERT_EQ(r.result.status, 0) << r.result.output;
  EXPECT_TRUE(std::regex_search(r.result.output, std::regex(R"(lifter loads: mean force [0-9.e+-]+ ± [0-9.e+-]+ N per lifter)"))) << r.result.output;
  const nlohmann::json& lifters = r.json["lifter_loads"];
  ASSERT_EQ(lifters.size(), 4u) << r.json.dump(1);
  for (const auto& l : lifters) {
    ASSERT_TRUE(l.contains("mean_force_stderr_N")) << l;
    EXPECT_TRUE(finite_positive(l["mean_force_stderr_N"])) << l;
  }
}
