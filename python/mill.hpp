#pragma once
#include <pybind11/pybind11.h>

namespace liftopt::python {

/// evaluate() and geometry(): a mill config with typed overrides.
void register_mill(pybind11::module_& m);

}  // namespace liftopt::python
