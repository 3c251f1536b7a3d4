#pragma once
#include <pybind11/pybind11.h>
#include <string>

/// liftopt's errors in Python: core::InputError is liftopt.InputError (a ValueError) and core::RunError is
/// liftopt.RunError (a RuntimeError), as the command line's exit statuses 2 and 3.
namespace liftopt::python {

namespace py = pybind11;

/// Creates the exception classes in `m` and translates core::InputError and core::RunError into them.
void register_errors(py::module_& m);

/// Raises liftopt.RunError with `message` and the attribute `result` (the figures of the run that went wrong).
[[noreturn]] void raise_run_error(const std::string& message, py::object result);

}  // namespace liftopt::python
