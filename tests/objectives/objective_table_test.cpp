#include "objectives/objective_table.hpp"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <stdexcept>
#include <string>

namespace lo = liftopt::objectives;

namespace {

/// Objectives with a different mean and standard error in every figure, so a row reading the wrong member shows.
lo::MillObjectives distinct_objectives() {
  lo::MillObjectives o;
  double x = 1;
  for (lo::Estimate* e : {&o.net_power_W, &o.net_power_work_W, &o.kinetic_energy_J, &o.milling_rate_J_per_contact,
                          &o.impact_energy_rate_W, &o.cataracting_fraction, &o.rigid_fraction, &o.shoulder_angle_deg,
                          &o.toe_angle_deg, &o.charge_angle_deg, &o.relative_lifting_height,
                          &o.grinding_rate_t_h, &o.specific_energy_kWh_t}) {
    *e = {x, x + 0.5, 3};
    x += 1;
  }
  return o;
}

}  // namespace

// Each row reads its own member of MillObjectives: the one evaluation JSON has always written under its key.
TEST(ObjectiveTable, EachRowReadsItsOwnFigure) {
  const lo::MillObjectives o = distinct_objectives();
  const std::map<std::string, lo::Estimate> expected = {
      {"net_power", o.net_power_W},
      {"kinetic_energy", o.kinetic_energy_J},
      {"milling_rate", o.milling_rate_J_per_contact},
      {"cataracting_fraction", o.cataracting_fraction},
      {"impact_energy_rate", o.impact_energy_rate_W},
      {"grinding_rate", o.grinding_rate_t_h},
      {"specific_energy", o.specific_energy_kWh_t}};
  ASSERT_EQ(lo::objective_table().size(), expected.size());
  for (const lo::ObjectiveInfo& row : lo::objective_table()) {
    SCOPED_TRACE(std::string(row.name));
    ASSERT_TRUE(expected.count(std::string(row.name)));
    const lo::Estimate want = expected.at(std::string(row.name));
    const lo::Estimate got = row.value(o);
    EXPECT_EQ(got.mean, want.mean);
    EXPECT_EQ(got.stderr_, want.stderr_);
  }
}

// The order is part of the output: the [search] message, the sweep table and its CSV columns list the rows in it.
TEST(ObjectiveTable, KeepsTheOrderOfTheSweepColumns) {
  std::string names;
  for (const lo::ObjectiveInfo& row : lo::objective_table()) names += std::string(row.name) + " ";
  EXPECT_EQ(names, "net_power kinetic_energy milling_rate cataracting_fraction impact_energy_rate grinding_rate specific_energy ");
}

// Names and JSON keys are unique; the JSON keys are the name with the unit's suffix, and the standard error's key
// puts "_stderr" before that suffix (net_power_W, net_power_stderr_W), as evaluation JSON has always named them.
TEST(ObjectiveTable, NamesAndKeysAreUniqueAndFollowTheJsonPattern) {
  std::set<std::string_view> names, keys;
  for (const lo::ObjectiveInfo& row : lo::objective_table()) {
    SCOPED_TRACE(std::string(row.name));
    EXPECT_TRUE(names.insert(row.name).second);
    EXPECT_TRUE(keys.insert(row.json_key).second);
    EXPECT_TRUE(keys.insert(row.json_stderr_key).second);
    ASSERT_TRUE(row.json_key.starts_with(row.name));
    const std::string_view suffix = row.json_key.substr(row.name.size());
    EXPECT_TRUE(suffix.empty() || suffix.front() == '_');
    EXPECT_EQ(std::string(row.json_stderr_key), std::string(row.name) + "_stderr" + std::string(suffix));
    EXPECT_FALSE(row.unit.empty());
    EXPECT_FALSE(row.label.empty());
    EXPECT_FALSE(row.report_label.empty());
    EXPECT_FALSE(row.report_unit.empty());
    EXPECT_FALSE(row.description.empty());
    EXPECT_GE(row.table_digits, 2);
    EXPECT_EQ(lo::find_objective(row.name), &row);
  }
}

// A name that is no objective finds nothing: a typo, a direction left on, a diagnostic that is not searchable.
TEST(ObjectiveTable, UnknownNameFindsNothing) {
  EXPECT_EQ(lo::find_objective("net_powr"), nullptr);
  EXPECT_EQ(lo::find_objective("net_power:min"), nullptr);
  EXPECT_EQ(lo::find_objective("net_power_W"), nullptr);
  EXPECT_EQ(lo::find_objective("rigid_fraction"), nullptr);
  EXPECT_EQ(lo::find_objective(""), nullptr);
  EXPECT_THROW(lo::objective("net_powr"), std::out_of_range);
  EXPECT_EQ(&lo::objective("milling_rate"), lo::find_objective("milling_rate"));
}
