#include "objectives/objective_table.hpp"

#include <array>
#include <stdexcept>
#include <string>

namespace liftopt::objectives {
namespace {

constexpr std::array<ObjectiveInfo, 7> table = {{
    {"net_power", "W", "net_power_W", "net_power_stderr_W", "net power", "net power (torque x omega)", "W", 4,
     "power the drive puts into the charge, omega times the torque on the shell and lifters (seed 003 eq 5)",
     [](const MillObjectives& o) { return o.net_power_W; }},
    {"kinetic_energy", "J", "kinetic_energy_J", "kinetic_energy_stderr_J", "kinetic energy", "kinetic energy", "J", 3,
     "time-mean translational plus rotational kinetic energy of the charge (seed 000 eq 3)",
     [](const MillObjectives& o) { return o.kinetic_energy_J; }},
    {"milling_rate", "J/contact", "milling_rate_J_per_contact", "milling_rate_stderr_J_per_contact", "milling rate",
     "milling rate", "J/contact", 3,
     "energy dissipated in contacts in the window per contact begun in it (seed 001 eq 9)",
     [](const MillObjectives& o) { return o.milling_rate_J_per_contact; }},
    {"cataracting_fraction", "-", "cataracting_fraction", "cataracting_fraction_stderr", "cataracting fraction",
     "cataracting fraction", "of mass", 3, "time-mean fraction of the charge's mass in free flight",
     [](const MillObjectives& o) { return o.cataracting_fraction; }},
    {"impact_energy_rate", "W", "impact_energy_rate_W", "impact_energy_rate_stderr_W", "impact energy rate",
     "impact energy rate", "W", 3,
     "energy dissipated per second in collisions above the breakage threshold (ObjectiveSettings)",
     [](const MillObjectives& o) { return o.impact_energy_rate_W; }},
    {"grinding_rate", "t/h", "grinding_rate_t_h", "grinding_rate_stderr_t_h", "grinding rate",
     "grinding rate (to product size)", "t/h", 3,
     "ore made finer than [ore].product_size_um per hour at the start of a batch grind of the feed, breakage rates "
     "from the collision spectra (objectives/grinding)",
     [](const MillObjectives& o) { return o.grinding_rate_t_h; }, true},
    {"specific_energy", "kWh/t", "specific_energy_kWh_t", "specific_energy_stderr_kWh_t", "specific energy",
     "specific energy to the target P80", "kWh/t", 3,
     "net power x batch grinding time to [ore].target_P80_um / ore mass (objectives/grinding)",
     [](const MillObjectives& o) { return o.specific_energy_kWh_t; }, true},
}};

}  // namespace

std::span<const ObjectiveInfo> objective_table() { return table; }

const ObjectiveInfo* find_objective(std::string_view name) {
  for (const ObjectiveInfo& row : table)
    if (row.name == name) return &row;
  return nullptr;
}

const ObjectiveInfo& objective(std::string_view name) {
  if (const ObjectiveInfo* row = find_objective(name)) return *row;
  throw std::out_of_range("no objective named '" + std::string(name) + "'");
}

}  // namespace liftopt::objectives
