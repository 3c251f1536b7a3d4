// load_archive() and archive_info(): the archive read as `liftopt pareto` reads it (no lock: a running search's
// archive can be read).
#include "python/archive.hpp"

#include "optimizer/archive.hpp"
#include "python/convert.hpp"
#include "study/archive_rows.hpp"

namespace liftopt::python {
namespace {

py::list load_archive(const py::object& path) { return to_python(study::archive_rows(optimizer::read_archive(path_text(path)))); }

py::dict archive_info(const py::object& path) {
  const std::string p = path_text(path);
  return to_python(study::archive_summary(p, optimizer::read_archive(p)));
}

}  // namespace

void register_archive(py::module_& m) {
  m.def("load_archive", &load_archive, py::arg("path"),
        R"(Every evaluation of a search, sweep or calibration archive (SQLite), one flat dict each, in order of completion.

pandas.DataFrame(liftopt.load_archive(path)) gives one row per evaluation with the columns:
id, status ("ok", "failed", "invalid"); each design variable by name (None where inactive); each objective's
mean and standard error in the reported sense (a ":max" objective is stored negated and given back as it is,
under the evaluation JSON's keys, e.g. net_power_W and net_power_stderr_W, or NAME and NAME_stderr for a test
problem's), then the other objective figures a mill evaluation stored (a sweep's); wall_s, seed, version,
error (None when none). A value that is unknown, or belongs to a design that did not finish ok, is None.

Raises liftopt.InputError for a missing, foreign or damaged archive.)");
  m.def("archive_info", &archive_info, py::arg("path"),
        R"(What an archive is about, as a dict: path, definition, objectives (name, direction, unit, archive_name,
mean_key, stderr_key), variables, identity (what decides its results, key -> value), reference_point (of the
hypervolume, in the minimised sense; [] until the search fixed one), evaluations and ok (counts).)");
}

}  // namespace liftopt::python
