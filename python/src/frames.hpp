#pragma once
// Python depth images / intrinsics / poses -> idmp::DepthFrame, and point clouds -> depth images.
// Runs with the GIL held (it reads Python objects); the mapper update that follows releases it.
#include <idmp/camera.hpp>
#include <idmp/types.hpp>

#include <vector>

#include "convert.hpp"

namespace idmp_py {

struct FrameOptions {
  py::object depth_scale = py::none();  ///< units per metre of integer images (None = 1000, like PNGs)
  py::object depth_min_m = py::none();  ///< None = idmp::PinholeIntrinsics default; number or one per camera
  py::object depth_max_m = py::none();
};

/// depth: (H,W) array, stacked (C,H,W) array or list of (H,W) arrays (one per camera). K: (3,3) shared by
/// every camera or (C,3,3). T_W_C: (4,4) for one camera or (C,4,4). Throws InvalidInput (ValueError)
/// naming the argument and camera index on bad shapes, skew, a non-rigid bottom row or a bad dtype.
std::vector<idmp::DepthFrame> frames_from_py(const py::object& depth, const py::object& K, const py::object& T_W_C,
                                             const FrameOptions& opt);

/// Z-buffer rendering of camera-frame points into K's image: each point lands on its nearest pixel,
/// the nearest point per pixel wins, empty pixels are 0 (no return). Points at z <= 0 or outside the
/// image are dropped.
idmp::DepthImage render_points(const idmp::PointsRef& points_C, const idmp::PinholeIntrinsics& K);

}  // namespace idmp_py
