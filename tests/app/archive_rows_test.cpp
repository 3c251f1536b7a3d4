// An archive as a table (study/archive_rows): what the Python module's load_archive() returns, row by row.
#include <gtest/gtest.h>

#include <cmath>

#include "study/archive_rows.hpp"

namespace {

namespace opt = liftopt::optimizer;
namespace study = liftopt::study;

opt::EvaluationRecord record(std::int64_t id, const std::string& design, std::vector<double> means, std::vector<double> stderrs,
                             opt::Status status = opt::Status::ok) {
  opt::EvaluationRecord r;
  r.id = id;
  r.design_json = design;
  r.means = std::move(means);
  r.stderrs = std::move(stderrs);
  r.status = status;
  r.wall_s = 2.5;
  r.seed = 18446744073709551615ull;  // all 64 bits
  r.version = "0.2.0+abc";
  return r;
}

/// A mill search maximising the kinetic energy and minimising the net power, over a count and a profile whose
/// face angle is active for the trapezoid only.
opt::ArchiveContents mill_search() {
  opt::ArchiveContents a;
  a.objectives = {"net_power:min", "kinetic_energy:max"};
  a.variables = {"lifters.count", "lifters.profile", "lifters.face_angle_deg"};
  a.evaluations.push_back(record(1, R"({"lifters.count": 6, "lifters.profile": "trapezoidal", "lifters.face_angle_deg": 20.5})",
                                 {40.0, -3.5}, {0.5, 0.125}));
  a.evaluations.push_back(record(2, R"({"lifters.count": 4, "lifters.profile": "rectangular"})", {38.0, -2.0}, {NAN, 0.25}));
  a.evaluations.push_back(record(3, R"({"lifters.count": 8, "lifters.profile": "rectangular"})", {}, {}, opt::Status::failed));
  a.evaluations.back().error = "ball 3 left the mill";
  return a;
}

}  // namespace

TEST(ArchiveRows, AMaximisedObjectiveIsGivenInItsReportedSense) {
  // the archive holds -kinetic energy, the minimised value the search saw; the table gives the energy
  const auto rows = study::archive_rows(mill_search());
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["kinetic_energy_J"], 3.5);
  EXPECT_EQ(rows[0]["kinetic_energy_stderr_J"], 0.125);  // a standard error has no sign to flip
  EXPECT_EQ(rows[0]["net_power_W"], 40.0);
  EXPECT_EQ(rows[1]["kinetic_energy_J"], 2.0);
  const study::ArchivedObjective k = study::archived_objective("kinetic_energy:max");
  EXPECT_TRUE(k.maximize);
  EXPECT_EQ(k.unit, "J");
  EXPECT_EQ(k.reported(-3.5), 3.5);
  EXPECT_FALSE(study::archived_objective("net_power").maximize);  // no direction: minimised, as the search takes it
}

TEST(ArchiveRows, EveryRowHasTheSameColumnsInOrder) {
  const auto rows = study::archive_rows(mill_search());
  const std::vector<std::string> columns = {"id", "status", "lifters.count", "lifters.profile", "lifters.face_angle_deg",
                                            "net_power_W", "net_power_stderr_W", "kinetic_energy_J", "kinetic_energy_stderr_J",
                                            "wall_s", "seed", "version", "error"};
  for (const auto& row : rows) {
    std::vector<std::string> keys;
    for (const auto& [k, v] : row.items()) keys.push_back(k);
    EXPECT_EQ(keys, columns) << row.dump();
  }
  EXPECT_EQ(rows[0]["seed"].get<std::uint64_t>(), 18446744073709551615ull);
  EXPECT_EQ(rows[0]["lifters.count"], 6);
  EXPECT_TRUE(rows[0]["lifters.count"].is_number_integer());
  EXPECT_EQ(rows[0]["lifters.profile"], "trapezoidal");
}

TEST(ArchiveRows, WhatIsUnknownInactiveOrNotOkIsNull) {
  const auto rows = study::archive_rows(mill_search());
  EXPECT_TRUE(rows[1]["lifters.face_angle_deg"].is_null());  // inactive for a rectangular bar
  EXPECT_TRUE(rows[1]["net_power_stderr_W"].is_null());      // NaN: unknown
  EXPECT_TRUE(rows[0]["error"].is_null());
  EXPECT_EQ(rows[2]["status"], "failed");
  EXPECT_EQ(rows[2]["error"], "ball 3 left the mill");
  EXPECT_TRUE(rows[2]["net_power_W"].is_null());
  EXPECT_TRUE(rows[2]["kinetic_energy_stderr_J"].is_null());
}

TEST(ArchiveRows, ASweepsRowsHoldItsSweptKeysAndItsFigures) {
  // a sweep stores no objectives and keys its rows by a hash: the columns are the swept keys and the figures of
  // each design's stored evaluation JSON
  opt::ArchiveContents a;
  a.variables = {"design_hash"};
  a.evaluations.push_back(record(1, R"({"lifters.count": 4, "lifters.profile": "\"rectangular\""})", {}, {}));
  a.evaluations.back().extra_json = R"({"net_power_W": 12.5, "net_power_stderr_W": 0.5, "kinetic_energy_J": null, "regime": "cascading"})";
  a.evaluations.push_back(record(2, R"({"lifters.count": 6, "lifters.profile": "\"rectangular\""})", {}, {}, opt::Status::invalid));
  const auto rows = study::archive_rows(a);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_FALSE(rows[0].contains("design_hash"));
  EXPECT_EQ(rows[0]["lifters.count"], 4);
  EXPECT_EQ(rows[0]["lifters.profile"], "rectangular");  // the bare choice, as pareto.csv gives it
  EXPECT_EQ(rows[0]["net_power_W"], 12.5);
  EXPECT_EQ(rows[0]["net_power_stderr_W"], 0.5);
  EXPECT_FALSE(rows[0].contains("kinetic_energy_J"));  // no design holds it: no column
  EXPECT_TRUE(rows[1]["net_power_W"].is_null());
}

TEST(ArchiveRows, TheSummaryNamesObjectivesWithTheirDirectionAndUnit) {
  opt::ArchiveContents a = mill_search();
  a.identity = {{"search.seed", "1"}, {"config.mill.speed_rpm", "71.5"}, {"evaluator.kind", "\"DEM\""}};
  a.reference_point = {50, -1};
  const auto j = study::archive_summary("s.db", a);
  EXPECT_EQ(j["objectives"][1]["name"], "kinetic_energy");
  EXPECT_EQ(j["objectives"][1]["direction"], "max");
  EXPECT_EQ(j["objectives"][1]["unit"], "J");
  EXPECT_EQ(j["objectives"][1]["mean_key"], "kinetic_energy_J");
  EXPECT_EQ(j["identity"]["config.mill.speed_rpm"], 71.5);  // the stored JSON text, read
  EXPECT_EQ(j["identity"]["evaluator.kind"], "DEM");
  EXPECT_EQ(j["evaluations"], 3);
  EXPECT_EQ(j["ok"], 2);
  EXPECT_EQ(j["reference_point"][1], -1.0);
}
