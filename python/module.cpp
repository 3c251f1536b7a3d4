// The Python module `liftopt`: liftopt's commands for notebooks, as functions returning plain dicts and lists.
#include <pybind11/pybind11.h>

#include "optimizer/archive.hpp"
#include "python/archive.hpp"
#include "python/errors.hpp"
#include "python/mill.hpp"
#include "python/search.hpp"

namespace py = pybind11;

PYBIND11_MODULE(liftopt, m) {
  m.doc() = R"(liftopt: lifter design for tumbling ball mills (DEM + Bayesian optimization), from Python.

evaluate(config_path, overrides=None, seed=None, threads=0, progress=False)
                                                             one design's DEM run, the dict of `evaluate --json`
geometry(config_path, overrides=None)                        the layout `liftopt geometry` prints, as a dict
load_archive(path)                                           an archive's evaluations, one flat dict each
archive_info(path)                                           an archive's objectives, variables and identity
Search(archive, config=None, overrides=None, seed=None)      ask() for designs, tell() their results
version()                                                    liftopt's version and git commit

Errors: liftopt.InputError (a ValueError) for input the user can fix, liftopt.RunError (a RuntimeError) for a
run that went numerically wrong.)";
  m.attr("__version__") = liftopt::optimizer::liftopt_version();
  m.def("version", &liftopt::optimizer::liftopt_build,
        "liftopt's version and the git commit it was built from, as every evaluation and archive row records it: "
        "\"0.2.0+3894d39abcd1\" (\".modified\" after it when the tree had uncommitted changes).");
  liftopt::python::register_errors(m);
  liftopt::python::register_mill(m);
  liftopt::python::register_archive(m);
  liftopt::python::register_search(m);
}
