// evaluate() and geometry(): a config, read as the command line reads it, with typed overrides on top.
#include "python/mill.hpp"

#include <nlohmann/json.hpp>

#include "app/config.hpp"
#include "core/error.hpp"
#include "python/convert.hpp"
#include "python/errors.hpp"
#include "study/evaluation.hpp"
#include "study/evaluation_json.hpp"
#include "study/geometry_summary.hpp"
#include "study/read_spec.hpp"

namespace liftopt::python {
namespace {

/// The config at `config_path` with `overrides` on top, as `liftopt CMD CONFIG --set ...` reads it.
study::SpecSource config_source(const py::object& config_path, const py::object& overrides) {
  study::SpecSource source = app::load_config_source(path_text(config_path));
  apply_overrides(source, overrides);
  return source;
}

/// A keyword argument that sets one config key: refused beside an override of that key (which would win is
/// nothing a reader of the call should have to know).
void set_from_argument(study::SpecSource& source, const py::object& overrides, const std::string& argument, const std::string& key,
                       const study::Node& value) {
  if (!overrides.is_none() && overrides.attr("__contains__")(key).cast<bool>())
    throw core::InputError(argument + "=" + value.literal() + " and overrides " + key +
                           ": both set " + key + " (allowed: one of them)");
  study::set_value(source, key, value, argument + "=" + value.literal());
}

py::dict evaluate(const py::object& config_path, const py::object& overrides, const py::object& seed, int threads, bool progress) {
  study::SpecSource source = config_source(config_path, overrides);
  if (!seed.is_none()) set_from_argument(source, overrides, "seed", "run.seed", to_node(seed, "seed"));
  // 0 keeps the config's run.threads (itself 0, automatic, by default); a negative count is the reader's to refuse
  if (threads != 0) set_from_argument(source, overrides, "threads", "run.threads", study::Node::integer(threads));
  const study::MillSpec config = study::read_spec(source);
  warn(config.warnings);
  study::ProgressOptions shown;
  shown.mode = progress ? study::ProgressOptions::Mode::lines : study::ProgressOptions::Mode::none;
  study::Evaluation e;
  {
    // the DEM run takes seconds to hours and touches no Python object: other Python threads run meanwhile
    py::gil_scoped_release release;
    e = study::evaluate_config(config, shown, 0);
  }
  py::dict result = to_python(study::evaluation_document(config, e));
  // As `evaluate` exits 3 (after writing its JSON): a run whose energy books do not close went numerically wrong.
  const study::EnergyCheck energy = study::check_energy_balance(config, e.run);
  if (!energy.ok && !energy.allowed)
    raise_run_error(config.path + ": " + energy.message() +
                        "; the figures are in this exception's .result (set run.allow_energy_mismatch = true to keep such runs)",
                    result);
  return result;
}

py::dict geometry(const py::object& config_path, const py::object& overrides) {
  const study::MillSpec config = study::read_spec(config_source(config_path, overrides));
  warn(config.warnings);
  return to_python(study::geometry_summary(config));
}

}  // namespace

void register_mill(py::module_& m) {
  m.def("evaluate", &evaluate, py::arg("config_path"), py::arg("overrides") = py::none(), py::arg("seed") = py::none(),
        py::arg("threads") = 0, py::arg("progress") = false,
        R"(Simulate one design with the DEM and return its figures.

The same as `liftopt evaluate CONFIG --set KEY=VALUE ... --json FILE` with `json.load(FILE)`: the same keys and,
for the same config, overrides and seed, the same values (net_power_W, net_power_stderr_W, regime, ...; the
wall-clock figures differ from run to run).

config_path: the mill config (TOML), str or pathlib.Path.
overrides:   {"section.key": value}, e.g. {"lifters.count": 8, "mill.speed_fraction_critical": 0.75,
             "lifters.profile": "trapezoidal"}; a value is an int, float, str, bool or a list, typed as in the
             config file. Applied in order, as --set is.
seed:        the run's seed (run.seed); None keeps the config's (default 1).
threads:     threads of the DEM run (run.threads); 0 keeps the config's (default automatic).
progress:    one plain progress line every 5 s on the process's stderr (a notebook server's terminal).

Raises liftopt.InputError (a ValueError) for a config, key or value the user can fix, before any DEM time is
spent, and liftopt.RunError (a RuntimeError) for a run that went numerically wrong; when its energy books do
not close (the command line's exit 3) the figures are in the exception's .result. The GIL is released during the
run; it cannot be interrupted with Ctrl-C.)");
  m.def("geometry", &geometry, py::arg("config_path"), py::arg("overrides") = py::none(),
        R"(Check a config's lifter layout and return what `liftopt geometry CONFIG` prints, as a dict.

Keys carry their units, in the units geometry prints: mill_diameter_mm, mill_length_mm, lifter_count, valid,
findings (severity, rule, message), lifter_rows (name, count, profile, helical, first_lifter_angle_deg and that
row's lifter_height_mm, lifter_base_width_mm, profile_area_mm2, exposed_area_mm2, leading_face_angle_deg,
trailing_face_angle_deg, mass_per_lifter_kg), the single [lifters] table's figures at the top level (None for
[[lifters]] rows), lifter_area_ratio_percent, gap_at_shell_mm, gap_chord_at_shell_mm, total_lifter_mass_kg,
lifter_mass_per_length_kg_m, open_area_mm2, open_volume_litre. An invalid layout is no error: valid is False,
findings say why, and the figures are None. A mass is None without a lifter density.

overrides: {"section.key": value} as for evaluate(). Raises liftopt.InputError for a config the user can fix.)");
}

}  // namespace liftopt::python
