// idmp.DistanceField: the GP field over a static (caller-managed) point set.
#include <idmp/distance_field.hpp>
#include <idmp/mapper.hpp>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <mutex>

#include "bindings.hpp"
#include "convert.hpp"
#include "py_objects.hpp"

namespace idmp_py {
namespace {

py::dict refit_stats(const idmp::RefitStats& s) {
  py::dict d;
  d["dirty_leaves"] = s.dirty_leaves;
  d["fitted_leaves"] = s.fitted_leaves;
  d["train_points"] = s.train_points;
  d["fit_ms"] = s.fit_ms;
  d["index_ms"] = s.index_ms;
  return d;
}

std::vector<idmp::PointId> ids_from(const py::handle& obj) {
  auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) throw idmp::InvalidInput("ids: expected a 1-D integer array");
  std::vector<idmp::PointId> ids(static_cast<std::size_t>(a.size()));
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    const std::int64_t v = a.at(i);
    // Negative or huge values cannot be ids; reject them here instead of letting them wrap around.
    if (v < 0 || v > static_cast<std::int64_t>(UINT32_MAX))
      throw idmp::InvalidInput("ids[" + std::to_string(i) + "] = " + std::to_string(v) + " is not a point id");
    ids[static_cast<std::size_t>(i)] = static_cast<idmp::PointId>(v);
  }
  return ids;
}

}  // namespace

void bind_field(py::module_& m) {
  py::class_<PyField>(m, "DistanceField",
                      "GP Euclidean distance field over points you insert / remove / move yourself.\n\n"
                      "Changes take effect at refit(), which retrains only the changed leaves and publishes a new\n"
                      "immutable snapshot. Thread safety: query() may run from any number of threads, also while\n"
                      "another thread mutates or refits (it reads the last published snapshot); mutations are\n"
                      "serialised internally. Both release the GIL.\n\n"
                      "Units and frames: points and normals are (N,3) float64 in metres in the world frame W\n"
                      "(points_W); distances are metres; gradients are in the world frame.")
      .def(py::init([](const py::object& cfg) {
             if (cfg.is_none()) return std::make_unique<PyField>(idmp::FieldConfig{});
             if (py::isinstance<idmp::MapperConfig>(cfg))
               return std::make_unique<PyField>(cfg.cast<idmp::MapperConfig&>().field);
             return std::make_unique<PyField>(cfg.cast<idmp::FieldConfig>());
           }),
           py::arg("config") = py::none(), "config: FieldConfig, Config (its .field is used) or None (defaults).")
      .def(
          "insert",
          [](PyField& f, const py::object& points, const py::object& normals) {
            PointsView pts = points_view(points, "points");
            std::optional<PointsView> nrm;
            if (!normals.is_none()) nrm.emplace(points_view(normals, "normals"));
            std::vector<idmp::PointId> ids;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(f.mutation);
              ids = nrm ? f.field.insert(pts.map(), nrm->map()) : f.field.insert(pts.map());
            }
            return py::array_t<std::uint32_t>(static_cast<py::ssize_t>(ids.size()), ids.data());
          },
          py::arg("points"), py::arg("normals") = py::none(),
          "Inserts (N,3) points (metres, world frame), optionally with (N,3) unit normals towards the free side (they sign query_signed); returns their ids (uint32). ValueError naming the first non-finite point, "
          "inserting none. Call refit() to see them in queries.")
      .def(
          "remove",
          [](PyField& f, const py::object& ids_obj) {
            const auto ids = ids_from(ids_obj);
            py::gil_scoped_release release;
            std::lock_guard lock(f.mutation);
            f.field.remove(ids);
          },
          py::arg("ids"), "Removes points by id (all or none: ValueError naming the first id that is not live).")
      .def(
          "move",
          [](PyField& f, const py::object& ids_obj, const py::object& points) {
            const auto ids = ids_from(ids_obj);
            PointsView pts = points_view(points, "points");
            if (static_cast<Eigen::Index>(ids.size()) != pts.size())
              throw idmp::InvalidInput("move: " + std::to_string(ids.size()) + " ids but " + std::to_string(pts.size()) +
                                       " points");
            py::gil_scoped_release release;
            std::lock_guard lock(f.mutation);
            f.field.move(ids, pts.map());
          },
          py::arg("ids"), py::arg("points"), "Moves ids[i] to points[i] (all or none).")
      .def(
          "refit",
          [](PyField& f) {
            idmp::RefitStats s;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(f.mutation);
              s = f.field.refit();
            }
            return refit_stats(s);
          },
          "Retrains changed leaves and publishes a new snapshot; returns a dict of RefitStats.")
      .def(
          "query",
          [](PyField& f, const py::object& points, bool gradient, bool variance) {
            return query_snapshot(f.field.snapshot(), points, gradient, variance);
          },
          py::arg("points"), py::kw_only(), py::arg("gradient") = true, py::arg("variance") = true,
          kQueryDoc)
      .def(
          "query_signed", [](PyField& f, const py::object& points) { return query_signed(f.field.snapshot(), points); },
          py::arg("points"), kQuerySignedDoc)
      .def_property_readonly(
          "num_points",
          [](PyField& f) {
            std::lock_guard lock(f.mutation);
            return f.field.num_points();
          },
          "Live points (including ones not yet refitted).")
      .def_property_readonly("config", [](PyField& f) { return f.field.config(); }, "A copy of the FieldConfig.")
      .def("__len__", [](PyField& f) {
        std::lock_guard lock(f.mutation);
        return f.field.num_points();
      });
}

}  // namespace idmp_py
