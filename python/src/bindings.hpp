#pragma once
// One bind_* function per binding unit; module.cpp calls them in dependency order.
#include <pybind11/pybind11.h>

namespace idmp_py {
namespace py = pybind11;
void bind_config(py::module_& m);
void bind_field(py::module_& m);
void bind_mapper(py::module_& m);
void bind_snapshot(py::module_& m);
/// idmp.plan (libplan), only in builds with IDMP_BUILD_PLAN.
void bind_plan(py::module_& m);
}  // namespace idmp_py
