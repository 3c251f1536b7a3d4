#pragma once
#include <pybind11/pybind11.h>

namespace liftopt::python {

/// load_archive() and archive_info(): a stored search, sweep or calibration.
void register_archive(pybind11::module_& m);

}  // namespace liftopt::python
