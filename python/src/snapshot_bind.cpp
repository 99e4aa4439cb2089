// idmp.Snapshot: an immutable published map, taken from a Mapper or DistanceField at one moment. A
// planner (or any reader) holding it sees one consistent map however many updates follow.
#include <pybind11/numpy.h>
#include <idmp/field_snapshot.hpp>

#include "bindings.hpp"
#include "convert.hpp"
#include "py_objects.hpp"

namespace idmp_py {

std::shared_ptr<const idmp::FieldSnapshot> snapshot_of(const py::handle& obj, const char* what) {
  if (py::isinstance<PySnapshot>(obj)) return obj.cast<PySnapshot&>().snap;
  if (py::isinstance<PyMapper>(obj)) return obj.cast<PyMapper&>().mapper->snapshot();
  if (py::isinstance<PyField>(obj)) return obj.cast<PyField&>().field.snapshot();
  throw idmp::InvalidInput(std::string(what) + ": expected an idmp.Mapper, idmp.DistanceField or idmp.Snapshot, got " +
                           py_type_name(obj));
}

namespace {
constexpr const char* kSnapshotDoc = R"(An immutable map published by Mapper.update() or DistanceField.refit().

Taken with Mapper.snapshot() or DistanceField.snapshot(); later updates never change it, so a planner
holding it sees one consistent map. Points are (N,3) in metres in the world frame W (points_W); distances
are metres, gradients are in the world frame. Thread safety: every method may run from any number of
threads; queries release the GIL.)";
}  // namespace

void bind_snapshot(py::module_& m) {
  py::class_<PySnapshot>(m, "Snapshot", kSnapshotDoc)
      .def(
          "query",
          [](const PySnapshot& s, const py::object& points, bool gradient, bool variance) {
            return query_snapshot(s.snap, points, gradient, variance);
          },
          py::arg("points"), py::kw_only(), py::arg("gradient") = true, py::arg("variance") = true,
          kQueryDoc)
      .def(
          "query_signed",
          [](const PySnapshot& s, const py::object& points) { return query_signed(s.snap, points); },
          py::arg("points"), kQuerySignedDoc)
      .def_property_readonly(
          "num_training_points", [](const PySnapshot& s) { return s.snap->num_training_points(); },
          "Training points of this map.");

  // Added here rather than in mapper_bind/field_bind so the Snapshot type exists before the methods.
  py::reinterpret_borrow<py::class_<PyMapper>>(m.attr("Mapper"))
      .def(
          "snapshot", [](PyMapper& self) { return PySnapshot{self.mapper->snapshot()}; },
          "The last published map as an immutable idmp.Snapshot (safe during update()).");
  py::reinterpret_borrow<py::class_<PyField>>(m.attr("DistanceField"))
      .def(
          "snapshot", [](PyField& self) { return PySnapshot{self.field.snapshot()}; },
          "The map of the last refit() as an immutable idmp.Snapshot.");
}

}  // namespace idmp_py
