// Python module `idmp`: a thin numpy layer over libidmp. Nothing here holds defaults or algorithms of
// its own; see config_bind.cpp (Config), field_bind.cpp (DistanceField), mapper_bind.cpp (Mapper).
#include <idmp/types.hpp>

#include "bindings.hpp"

PYBIND11_MODULE(idmp, m) {
  m.doc() =
      "libidmp: Gaussian-process Euclidean distance fields from depth frames (IDMP).\n\n"
      "Arrays: points are (N, 3) float64 in metres, world frame unless named otherwise; poses T_W_C are 4x4\n"
      "camera(optical: x right, y down, z forward)-to-world; K is 3x3. Bad input raises ValueError with the\n"
      "library's one-line message naming the culprit. update() and query() release the GIL.";
  // Every caller mistake the library reports is an InvalidInput; Python code expects ValueError for those.
  // The message is passed through unchanged (one line naming the culprit).
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const idmp::InvalidInput& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  idmp_py::bind_config(m);
  idmp_py::bind_field(m);
  idmp_py::bind_mapper(m);
  idmp_py::bind_snapshot(m);
  idmp_py::bind_plan(m);  // without_plan.cpp in builds without libplan
}
