#pragma once
#include <pybind11/pybind11.h>

/// liftopt.Search: ask / tell over a search archive from Python (optimizer/ask_tell.hpp), sharing the archive with
/// `liftopt ask`, `liftopt tell` and `liftopt optimize --resume`.
namespace liftopt::python {

namespace py = pybind11;

void register_search(py::module_& m);

}  // namespace liftopt::python
