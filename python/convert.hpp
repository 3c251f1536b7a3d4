#pragma once
#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>
#include <string>

#include "study/document.hpp"

/// Values between Python and liftopt: JSON documents out, typed setting values in.
namespace liftopt::python {

namespace py = pybind11;

/// A JSON document as Python objects (dict, list, str, int, float, bool, None), as json.load reads the file the
/// command line writes: a number that is not finite is None, as nlohmann::json writes it (null).
py::object to_python(const nlohmann::json& j);
py::object to_python(const nlohmann::ordered_json& j);

/// A Python value as a setting value, typed as a config file types it: bool, int (a 64-bit integer), float, str,
/// a list or tuple of them. Throws core::InputError starting with `where` for anything else.
study::Node to_node(py::handle value, const std::string& where);

/// A path given as str or os.PathLike (pathlib.Path), as text.
std::string path_text(py::handle path);

/// Sets `overrides` (a mapping of "section.key" to a Python value; None for none) on `source`, each as a typed
/// value, as `--set KEY=VALUE` sets it: messages name it "overrides KEY=VALUE".
void apply_overrides(study::SpecSource& source, py::handle overrides);

/// Issues each of `warnings` as a Python UserWarning (the command line prints them on stderr).
void warn(const std::vector<std::string>& warnings);

}  // namespace liftopt::python
