// idmp.Mapper: depth frames (or point clouds rendered into depth frames) in, distance queries out.
#include <idmp/io/map_file.hpp>
#include <idmp/io/png.hpp>
#include <idmp/mapper.hpp>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <mutex>

#include "bindings.hpp"
#include "convert.hpp"
#include "frames.hpp"
#include "py_objects.hpp"

namespace idmp_py {
namespace {

// Every UpdateStats field under its C++ name (the visitor lists them all, so none is left out).
py::dict update_stats(const idmp::UpdateStats& s) {
  py::dict d;
  s.for_each_field([&](const char* name, const auto& v) { d[name] = v; });
  return d;
}

// (M, 4) rows x, y, z, radius (world frame, metres) -> the mapper's robot spheres; None = none. Checked
// here so the error names the Python argument and row.
std::vector<idmp::RobotSphere> robot_spheres_from_py(const py::object& obj) {
  if (obj.is_none()) return {};
  const DoubleArray a = DoubleArray::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 4) {
    std::string shape = "(";
    for (py::ssize_t i = 0; a && i < a.ndim(); ++i) {
      if (i) shape.append(", ");  // append, not "" + string: GCC 12's LTO warns falsely on the latter
      shape.append(std::to_string(a.shape(i)));
    }
    throw idmp::InvalidInput("robot_spheres: expected an (M, 4) array of rows x, y, z, radius, got " +
                             (a ? "shape " + shape + (a.ndim() == 1 ? ",)" : ")") : std::string("a non-numeric value")));
  }
  std::vector<idmp::RobotSphere> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    const double* r = a.data() + 4 * i;
    const std::string row = "robot_spheres[" + std::to_string(i) + "]";
    if (!std::isfinite(r[0]) || !std::isfinite(r[1]) || !std::isfinite(r[2]))
      throw idmp::InvalidInput(row + ": centre is not finite");
    if (!std::isfinite(r[3]) || !(r[3] >= 0))  // as Mapper::update: radius 0 still filters the margin
      throw idmp::InvalidInput(row + ": radius " + std::to_string(r[3]) + " is not a finite number >= 0");
    out[static_cast<std::size_t>(i)] = {Eigen::Vector3d(r[0], r[1], r[2]), r[3]};
  }
  return out;
}

py::dict run_update(PyMapper& m, const std::vector<idmp::DepthFrame>& frames,
                    const std::vector<idmp::RobotSphere>& robot_W) {
  idmp::UpdateStats s;
  {
    py::gil_scoped_release release;
    std::lock_guard lock(m.mutation);
    s = m.mapper->update(frames, robot_W);
  }
  return update_stats(s);
}

constexpr const char* kUpdateDoc = R"(update(depth, K, T_W_C, *, depth_scale=None, depth_min_m=None, depth_max_m=None, robot_spheres=None) -> dict

Integrates one multi-camera update (frame i of every camera) and publishes a new snapshot.
  depth: (H, W) image, a stacked (C, H, W) array or a list of C images. float = metres,
         integer (e.g. uint16) = units of depth_scale (default 1000 per metre, like PNGs). 0/NaN = no return.
  K:     3x3 [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], one shared by all cameras or (C, 3, 3).
  T_W_C: 4x4 camera(optical)-to-world pose, or (C, 4, 4) for C cameras.
  depth_min_m / depth_max_m: readings outside are dropped; None = the C++ PinholeIntrinsics defaults.
  robot_spheres: (M, 4) rows x, y, z, radius (world frame, m) of the robot's collision spheres at this
         update's joint state (idmp.plan.Robot.spheres(q)): depth points within radius +
         config.self_filter_margin_m of a sphere are dropped before fusion and removal, so a robot in
         view is not mapped as an obstacle. None = no robot.
Returns the UpdateStats as a dict. ValueError (nothing changed) naming the camera on bad input.
Releases the GIL; concurrent update() calls are serialised, query() never waits for them.)";

constexpr const char* kUpdatePointsDoc = R"(update_points(points, T_W_C, K, width, height, *, frame='world', depth_min_m=None, depth_max_m=None) -> dict

Integrates a point cloud seen by one pinhole camera. The C++ Mapper takes depth frames only (its
visibility-checked removal needs to know which rays were observed), so the points are rendered into a
width x height depth image for K at pose T_W_C: each point goes to its nearest pixel, the nearest point
per pixel wins, pixels without a point are 'no return' (so nothing is removed behind them), points
behind the camera or outside the image are dropped. Lateral positions are therefore quantised to the
pixel grid (<= half a pixel, i.e. 0.5 z / fx metres): choose K as fine as the cloud.
  points: (N, 3) in the world frame (frame='world') or the camera optical frame (frame='camera').
  robot_spheres: as in update().)";

}  // namespace

void bind_mapper(py::module_& m) {
  py::class_<PyMapper>(m, "Mapper",
                       "Incremental IDMP mapper over one or several depth cameras.\n\n"
                       "Thread safety: update()/update_points()/reset_points() are serialised internally and release\n"
                       "the GIL; query() reads the last published snapshot and may run from any thread at any time,\n"
                       "also during an update (it then answers from the previous complete map).\n\n"
                       "Units and frames: points are (N,3) float64 in metres in the world frame W (points_W);\n"
                       "T_W_C is the 4x4 camera(optical: x right, y down, z forward)-to-world pose; depth is metres\n"
                       "(float) or depth_scale units per metre (integer); distances are metres.")
      .def(py::init([](const py::object& cfg) {
             return std::make_unique<PyMapper>(cfg.is_none() ? idmp::MapperConfig{} : cfg.cast<idmp::MapperConfig>());
           }),
           py::arg("config") = py::none(), "config: idmp.Config or None (C++ defaults). ValueError if invalid.")
      .def(
          "update",
          [](PyMapper& self, const py::object& depth, const py::object& K, const py::object& T_W_C,
             const py::object& depth_scale, const py::object& depth_min_m, const py::object& depth_max_m,
             const py::object& robot_spheres) {
            const auto frames = frames_from_py(depth, K, T_W_C, {depth_scale, depth_min_m, depth_max_m});
            return run_update(self, frames, robot_spheres_from_py(robot_spheres));
          },
          py::arg("depth"), py::arg("K"), py::arg("T_W_C"), py::kw_only(), py::arg("depth_scale") = py::none(),
          py::arg("depth_min_m") = py::none(), py::arg("depth_max_m") = py::none(),
          py::arg("robot_spheres") = py::none(), kUpdateDoc)
      .def(
          "update_points",
          [](PyMapper& self, const py::object& points, const py::object& T_W_C, const py::object& K, int width, int height,
             const std::string& frame, const py::object& depth_min_m, const py::object& depth_max_m,
             const py::object& robot_spheres) {
            const std::vector<idmp::RobotSphere> robot_W = robot_spheres_from_py(robot_spheres);
            if (frame != "world" && frame != "camera")
              throw idmp::InvalidInput("frame: expected 'world' or 'camera', got '" + frame + "'");
            // Before the width x height image is allocated: 100000 x 100000 is a ValueError, not a bad_alloc.
            idmp::require_image_size(width, height, "update_points");
            PointsView pts = points_view(points, "points");
            idmp::require_finite(pts.map(), "points");
            idmp::DepthFrame f;
            f.intrinsics.width = width;
            f.intrinsics.height = height;
            intrinsics_from_K(fixed_array(K, {3, 3}, "K").data(), f.intrinsics, "K");
            f.T_W_C = pose_from_4x4(fixed_array(T_W_C, {4, 4}, "T_W_C").data(), "T_W_C");
            const idmp::PinholeIntrinsics defaults;
            f.intrinsics.depth_min_m = depth_min_m.is_none() ? defaults.depth_min_m : depth_min_m.cast<double>();
            f.intrinsics.depth_max_m = depth_max_m.is_none() ? defaults.depth_max_m : depth_max_m.cast<double>();
            // Validate before the pose transforms the points (a non-rigid pose would render garbage).
            f.depth = {width, height, std::vector<float>(static_cast<std::size_t>(width) * static_cast<std::size_t>(height))};
            idmp::validate_frame(f, "camera 0");
            {
              py::gil_scoped_release release;
              if (frame == "world") {
                const Eigen::Matrix3Xd points_C = f.T_W_C.inverse() * pts.map();
                f.depth = render_points(points_C, f.intrinsics);
              } else {
                f.depth = render_points(pts.map(), f.intrinsics);
              }
            }
            return run_update(self, {f}, robot_W);
          },
          py::arg("points"), py::arg("T_W_C"), py::arg("K"), py::arg("width"), py::arg("height"), py::kw_only(),
          py::arg("frame") = "world", py::arg("depth_min_m") = py::none(), py::arg("depth_max_m") = py::none(),
          py::arg("robot_spheres") = py::none(), kUpdatePointsDoc)
      .def(
          "query",
          [](PyMapper& self, const py::object& points, bool gradient, bool variance) {
            return query_snapshot(self.mapper->snapshot(), points, gradient, variance);
          },
          py::arg("points"), py::kw_only(), py::arg("gradient") = true, py::arg("variance") = true,
          kQueryDoc)
      .def(
          "query_signed", [](PyMapper& self, const py::object& points) { return query_signed(self.mapper->snapshot(), points); },
          py::arg("points"), kQuerySignedDoc)
      .def(
          "observed",
          [](PyMapper& self, const py::object& points) {
            PointsView pts = points_view(points, "points");
            const auto snap = self.mapper->observed();
            const auto n = static_cast<std::size_t>(pts.map().cols());
            py::array_t<std::uint8_t> out(static_cast<py::ssize_t>(n));
            std::uint8_t* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              snap->observed(pts.map(), std::span<std::uint8_t>(o, n));
            }
            return out;
          },
          py::arg("points"),
          "observed(points (N,3)) -> (N,) uint8: 1 where a camera has seen the space at the point (free or "
          "surface), 0 in unknown space (occluded, outside every view, beyond the no-return clearing range). "
          "A map loaded from a file without an observed record answers 0 everywhere. Safe concurrently with "
          "update().")
      .def(
          "reset_points",
          [](PyMapper& self, const py::object& points) {
            PointsView pts = points_view(points, "points");
            py::gil_scoped_release release;
            std::lock_guard lock(self.mutation);
            self.mapper->reset_points(pts.map());
          },
          py::arg("points"), "Replaces the map by these (N,3) training points (metres, world frame) and refits.")
      .def(
          "training_points",
          [](PyMapper& self) {
            Eigen::Matrix3Xd p;
            {
              py::gil_scoped_release release;
              std::lock_guard lock(self.mutation);
              p = self.mapper->training_points();
            }
            return points_to_numpy(p);
          },
          "All training points as an (N,3) array (metres, world frame W), in id order.")
      .def(
          "save",
          [](PyMapper& self, const std::string& path) {
            py::gil_scoped_release release;
            std::lock_guard lock(self.mutation);
            idmp::save_map(path, self.mapper->config(), self.mapper->training_points(), self.mapper->training_normals(),
                           self.mapper->observed().get());
          },
          py::arg("path"), "Writes config + training points + observed record as an idmp map file (atomic; io/map_file).")
      .def_static(
          "load",
          [](const std::string& path) {
            idmp::LoadedMap loaded;
            {
              py::gil_scoped_release release;
              loaded = idmp::load_map(path);
            }
            auto self = std::make_unique<PyMapper>(loaded.config);
            {
              py::gil_scoped_release release;
              self->mapper->reset_points(loaded.points_W, loaded.normals_W);  // deterministic refit: same answers as saved
              self->mapper->reset_observed(loaded.observed);  // no record in the file: observed 0 everywhere
            }
            return self;
          },
          py::arg("path"), "Mapper restored from a map file; it answers queries exactly as the saved one did.")
      .def_property_readonly("config", [](PyMapper& self) { return self.mapper->config(); }, "A copy of the Config.")
      .def_property_readonly(
          "num_training_points", [](PyMapper& self) { return self.mapper->snapshot()->num_training_points(); },
          "Training points of the last published snapshot.");
}

}  // namespace idmp_py
