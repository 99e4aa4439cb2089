// idmp.Config / idmp.FieldConfig: every attribute, its type and its default come from the C++ structs'
// for_each_field visitors, so a field added in C++ appears here (and in to_dict) without a Python edit.
#include <idmp/io/config_json.hpp>
#include <idmp/mapper.hpp>
#include <pybind11/pybind11.h>

#include <string>

#include "bindings.hpp"
#include "convert.hpp"

namespace idmp_py {
namespace {
using idmp::CullMethod;
using idmp::FieldConfig;
using idmp::KernelType;
using idmp::MapperConfig;

py::object to_py(double v) { return py::float_(v); }
py::object to_py(int v) { return py::int_(v); }
py::object to_py(bool v) { return py::bool_(v); }
py::object to_py(KernelType v) { return py::str(idmp::to_string(v)); }
py::object to_py(CullMethod v) { return py::str(idmp::to_string(v)); }

const char* type_name(double) { return "float"; }
const char* type_name(int) { return "int"; }
const char* type_name(bool) { return "bool"; }
const char* type_name(KernelType) { return "str ('se' | 'matern32')"; }
const char* type_name(CullMethod) { return "str ('octree' | 'embree')"; }

[[noreturn]] void wrong_type(const std::string& key, const char* expected, const py::handle& v) {
  throw py::type_error("config key '" + key + "': expected " + expected + ", got " +
                       py_type_name(v));
}

// bool is an int subclass in Python; accepting it for a length would hide mistakes like `noise_var=True`.
void from_py(double& m, const py::handle& v, const std::string& key) {
  if (PyBool_Check(v.ptr()) || !(PyFloat_Check(v.ptr()) || PyIndex_Check(v.ptr()))) wrong_type(key, "a number", v);
  m = v.cast<double>();
}
void from_py(int& m, const py::handle& v, const std::string& key) {
  if (PyBool_Check(v.ptr()) || !PyIndex_Check(v.ptr())) wrong_type(key, "an integer", v);
  const long long x = py::int_(py::reinterpret_borrow<py::object>(v)).cast<long long>();
  if (x < INT32_MIN || x > INT32_MAX) throw idmp::InvalidInput("config key '" + key + "': out of range");
  m = static_cast<int>(x);
}
void from_py(bool& m, const py::handle& v, const std::string& key) {
  if (!PyBool_Check(v.ptr())) wrong_type(key, "True or False", v);
  m = v.cast<bool>();
}
void from_py(KernelType& m, const py::handle& v, const std::string& key) {
  if (!py::isinstance<py::str>(v)) wrong_type(key, "a string", v);
  m = idmp::kernel_from_string(v.cast<std::string>());
}
void from_py(CullMethod& m, const py::handle& v, const std::string& key) {
  if (!py::isinstance<py::str>(v)) wrong_type(key, "a string", v);
  m = idmp::cull_from_string(v.cast<std::string>());
}

// Sets one key of `s` by name; false if the struct has no such key.
template <class S>
bool set_key(S& s, const std::string& name, const py::handle& v, const std::string& full_key) {
  bool found = false;
  s.for_each_field([&](const char* n, auto& m) {
    if (!found && name == n) from_py(m, v, full_key), found = true;
  });
  return found;
}

template <class S>
py::dict fields_dict(S& s) {
  py::dict d;
  s.for_each_field([&](const char* n, auto& m) { d[n] = to_py(m); });
  return d;
}

py::dict config_dict(MapperConfig& c) {
  py::dict d;
  d["field"] = fields_dict(c.field);  // nested, mirroring the struct and the JSON shape
  for (auto item : fields_dict(c)) d[item.first] = item.second;
  return d;
}

[[noreturn]] void unknown_key(const std::string& key) { throw idmp::InvalidInput("unknown config key '" + key + "'"); }

void apply_field_dict(FieldConfig& f, const py::dict& d, const std::string& prefix) {
  for (auto item : d) {
    const std::string k = py::str(item.first);
    if (!set_key(f, k, item.second, prefix + k)) unknown_key(prefix + k);
  }
}

void apply_config_dict(MapperConfig& c, const py::dict& d) {
  for (auto item : d) {
    const std::string k = py::str(item.first);
    if (k == "field") {
      if (py::isinstance<FieldConfig>(item.second)) {
        c.field = item.second.cast<FieldConfig>();
      } else if (py::isinstance<py::dict>(item.second)) {
        apply_field_dict(c.field, item.second.cast<py::dict>(), "field.");
      } else {
        wrong_type("field", "a dict or idmp.FieldConfig", item.second);
      }
    } else if (!set_key(c, k, item.second, k)) {
      unknown_key(k);
    }
  }
}

// One property per visited field; the docstring states type and C++ default.
template <class S, class Cls>
void def_fields(Cls& cls) {
  S defaults;
  defaults.for_each_field([&](const char* n, auto& m) {
    const std::string name = n;
    const std::string doc = std::string(type_name(m)) + ", default " + std::string(py::repr(to_py(m))) +
                            " (from the C++ struct " + (std::is_same_v<S, FieldConfig> ? "FieldConfig" : "MapperConfig") + ")";
    cls.def_property(
        n,
        [name](S& s) {
          py::object out;
          s.for_each_field([&](const char* k, auto& member) {
            if (name == k) out = to_py(member);
          });
          return out;
        },
        [name](S& s, const py::object& v) { set_key(s, name, v, name); }, doc.c_str());
  });
}

template <class S>
bool fields_equal(S a, S b) {
  // Compare through the visitor so equality also follows new fields.
  return fields_dict(a).equal(fields_dict(b));
}

}  // namespace

void bind_config(py::module_& m) {
  auto fc = py::class_<FieldConfig>(m, "FieldConfig",
                                    "GP field parameters (C++ idmp::FieldConfig). Units are in the key names: *_m metres "
                                    "(lengths in the world frame W), *_s seconds, *_rad radians; others are dimensionless.\n"
                                    "Plain value object: not shared between threads by the library; copy before mutating "
                                    "from several threads.");
  fc.def(py::init<>())
      .def("to_dict", [](FieldConfig& f) { return fields_dict(f); }, "All keys with their current values.")
      .def_static(
          "from_dict",
          [](const py::dict& d) {
            FieldConfig f;
            apply_field_dict(f, d, "");
            f.validate();
            return f;
          },
          py::arg("d"), "Defaults overridden by d's keys; ValueError naming an unknown key or a bad value.")
      .def("at_resolution", &FieldConfig::at_resolution, py::arg("resolution_m"),
           "Copy with resolution_m and every length derived from it scaled (see C++ FieldConfig::at_resolution).")
      .def("validate", &FieldConfig::validate, "ValueError naming the first bad field.")
      .def("keys", [](FieldConfig& f) { return py::list(fields_dict(f).attr("keys")()); })
      .def("__eq__", [](const FieldConfig& a, const FieldConfig& b) { return fields_equal(a, b); })
      .def("__copy__", [](const FieldConfig& f) { return f; })
      .def("__deepcopy__", [](const FieldConfig& f, const py::dict&) { return f; })
      .def("__repr__", [](FieldConfig& f) { return "idmp.FieldConfig(" + std::string(py::repr(fields_dict(f))) + ")"; });
  def_fields<FieldConfig>(fc);

  auto mc = py::class_<MapperConfig>(m, "Config",
                                     "Mapper parameters (C++ idmp::MapperConfig) with the nested field config as "
                                     "`.field`. Defaults are the C++ ones. Units are in the key names: *_m metres "
                                     "(world frame W), *_s seconds, *_rad radians, *_m_per_m2 metres of depth noise "
                                     "per squared metre of range.\nPlain value object (not thread safe).");
  mc.def(py::init([](const py::kwargs& kw) {
           MapperConfig c;
           apply_config_dict(c, kw);
           return c;
         }),
         "Config(**keys): defaults overridden by keys (field=dict or FieldConfig for the nested ones).")
      .def_property(
          "field", [](MapperConfig& c) -> FieldConfig& { return c.field; },
          [](MapperConfig& c, const FieldConfig& f) { c.field = f; }, py::return_value_policy::reference_internal,
          "The nested FieldConfig (a live view: cfg.field.noise_var = x changes cfg).")
      .def("to_dict", &config_dict, "Nested dict {'field': {...}, mapper keys...}, the shape of the JSON config.")
      .def_static(
          "from_dict",
          [](const py::dict& d) {
            MapperConfig c;
            apply_config_dict(c, d);
            c.validate();
            return c;
          },
          py::arg("d"), "Defaults overridden by d (nested like to_dict); ValueError naming an unknown key.")
      .def("to_json", [](const MapperConfig& c, int indent) { return idmp::config_to_json(c, indent); },
           py::arg("indent") = 2, "The config as the JSON text `idmp config` prints (io/config_json).")
      .def_static(
          "from_json", [](const std::string& text, const std::string& source) { return idmp::config_from_json(text, source); },
          py::arg("text"), py::arg("source") = "<json>", "Parses a JSON config exactly like `idmp run --config`.")
      .def_static("load", &idmp::config_from_file, py::arg("path"), py::arg("base") = MapperConfig{},
                  "Reads a JSON config file on top of base (defaults).")
      .def("at_resolution", &MapperConfig::at_resolution, py::arg("resolution_m"),
           "Copy moved to another resolution: every length derived from the resolution scales with it.")
      .def("validate", &MapperConfig::validate, "ValueError naming the first bad field.")
      .def("keys", [](MapperConfig& c) {
        py::list keys;
        for (auto k : fields_dict(c.field)) keys.append("field." + std::string(py::str(k.first)));
        for (auto k : fields_dict(c)) keys.append(k.first);
        return keys;
      }, "Every key, nested ones as 'field.<name>'.")
      .def("__eq__", [](const MapperConfig& a, const MapperConfig& b) {
        return fields_equal(a, b) && fields_equal(a.field, b.field);
      })
      .def("__copy__", [](const MapperConfig& c) { return c; })
      .def("__deepcopy__", [](const MapperConfig& c, const py::dict&) { return c; })
      .def("__repr__", [](MapperConfig& c) { return "idmp.Config(" + std::string(py::repr(config_dict(c))) + ")"; });
  def_fields<MapperConfig>(mc);

  // The C++ side's own rendering of the defaults, for tests that the bindings add nothing of their own.
  m.def("_default_config_json", [] { return idmp::config_to_json(MapperConfig{}, -1); });
}

}  // namespace idmp_py
