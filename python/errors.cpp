#include "python/errors.hpp"

#include "core/error.hpp"

namespace liftopt::python {
namespace {

// The classes live as long as the interpreter (a module is never unloaded), so they are kept without a reference
// count that would be dropped at exit after Python is gone.
PyObject* input_error = nullptr;
PyObject* run_error = nullptr;

/// Raises `type(message)` with the attributes `attributes` set on the instance.
void raise(PyObject* type, const std::string& message, const py::dict& attributes) {
  py::object instance = py::reinterpret_borrow<py::object>(type)(message);
  for (auto [k, v] : attributes) py::setattr(instance, k, v);
  PyErr_SetObject(type, instance.ptr());
}

}  // namespace

void register_errors(py::module_& m) {
  input_error = PyErr_NewExceptionWithDoc(
      "liftopt.InputError",
      "Input the user can fix (config, overrides, archive file): the command line's exit status 2. str(e) holds every "
      "problem, one a line, each naming the file and key; e.problems is the list of them.",
      PyExc_ValueError, nullptr);
  run_error = PyErr_NewExceptionWithDoc(
      "liftopt.RunError",
      "A run that went numerically wrong (NaN, a ball leaving the mill, energy books that do not close): the command "
      "line's exit status 3. e.result holds the run's figures where there are some (else None).",
      PyExc_RuntimeError, nullptr);
  if (!input_error || !run_error) throw py::error_already_set();
  m.add_object("InputError", py::reinterpret_borrow<py::object>(input_error));
  m.add_object("RunError", py::reinterpret_borrow<py::object>(run_error));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const core::InputError& e) {
      py::list problems;
      for (const std::string& s : e.problems()) problems.append(s);
      py::dict a;
      a["problems"] = problems;
      raise(input_error, e.what(), a);
    } catch (const core::RunError& e) {
      py::dict a;
      a["result"] = py::none();
      raise(run_error, e.what(), a);
    }
  });
}

void raise_run_error(const std::string& message, py::object result) {
  py::dict a;
  a["result"] = std::move(result);
  raise(run_error, message, a);
  throw py::error_already_set();
}

}  // namespace liftopt::python
