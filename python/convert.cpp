#include "python/convert.hpp"

#include <climits>
#include <cmath>

#include "core/error.hpp"

namespace liftopt::python {
namespace {

template <class Json>
py::object json_to_python(const Json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.template get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.template get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.template get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: {
      const double x = j.template get<double>();
      return std::isfinite(x) ? py::object(py::float_(x)) : py::object(py::none());
    }
    case nlohmann::json::value_t::string:
      return py::str(j.template get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& e : j) l.append(json_to_python(e));
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = json_to_python(v);
      return d;
    }
    case nlohmann::json::value_t::binary:
      break;
  }
  throw std::logic_error("liftopt: a binary JSON value has no Python form");
}

std::string type_name(py::handle value) { return py::str(py::type::handle_of(value).attr("__name__")); }

}  // namespace

py::object to_python(const nlohmann::json& j) { return json_to_python(j); }
py::object to_python(const nlohmann::ordered_json& j) { return json_to_python(j); }

study::Node to_node(py::handle value, const std::string& where) {
  PyObject* o = value.ptr();
  if (PyBool_Check(o)) return study::Node::boolean(o == Py_True);
  if (PyLong_Check(o) || (!PyFloat_Check(o) && PyIndex_Check(o))) {  // int, or an integer type such as numpy.int64
    const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(o));
    int overflow = 0;
    const long long x = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
    if (overflow != 0)
      throw core::InputError(where + ": " + std::string(py::str(value)) + " is beyond a 64-bit integer (allowed: -2^63 .. 2^63-1)");
    return study::Node::integer(static_cast<std::int64_t>(x));
  }
  if (PyFloat_Check(o)) return study::Node::number(PyFloat_AsDouble(o));
  if (PyUnicode_Check(o)) return study::Node::text(value.cast<std::string>());
  if (PyList_Check(o) || PyTuple_Check(o)) {
    study::Array a;
    std::size_t k = 0;
    for (py::handle e : value) a.push_back(to_node(e, where + "[" + std::to_string(k++) + "]"));
    return study::Node(std::move(a));
  }
  // numpy.float64 is a float; numpy.float32 and similar give their value through __float__
  if (!PyUnicode_Check(o) && py::hasattr(value, "__float__") && !py::hasattr(value, "__len__"))
    return study::Node::number(py::reinterpret_borrow<py::object>(value).cast<double>());
  throw core::InputError(where + ": a Python " + type_name(value) +
                         " is no setting value (allowed: int, float, str, bool, or a list of them)");
}

std::string path_text(py::handle path) {
  const py::object text = py::module_::import("os").attr("fspath")(path);
  if (!py::isinstance<py::str>(text))
    throw py::type_error("liftopt: a path is a str or an os.PathLike giving one (got " + type_name(text) + ")");
  return text.cast<std::string>();
}

void apply_overrides(study::SpecSource& source, py::handle overrides) {
  if (overrides.is_none()) return;
  if (!py::hasattr(overrides, "items"))
    throw py::type_error("liftopt: overrides is a dict of \"section.key\": value (got a " + type_name(overrides) + ")");
  for (py::handle item : overrides.attr("items")()) {
    const py::tuple kv = py::reinterpret_borrow<py::tuple>(item);
    if (!py::isinstance<py::str>(kv[0]))
      throw core::InputError("overrides: the key " + std::string(py::repr(kv[0])) + " is no \"section.key\" string (e.g. \"lifters.count\")");
    const std::string key = kv[0].cast<std::string>();
    const study::Node value = to_node(kv[1], "overrides " + key);
    study::set_value(source, key, value, "overrides " + key + "=" + value.literal());
  }
}

void warn(const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings)
    if (PyErr_WarnEx(PyExc_UserWarning, ("liftopt: " + w).c_str(), 1) != 0) throw py::error_already_set();  // warnings as errors
}

}  // namespace liftopt::python
