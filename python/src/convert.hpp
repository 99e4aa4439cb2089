#pragma once
// numpy <-> libidmp conversions shared by the binding units. All of these run with the GIL held;
// the heavy C++ calls that follow them release it.
#include <idmp/camera.hpp>
#include <idmp/field_snapshot.hpp>
#include <idmp/types.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace idmp_py {
namespace py = pybind11;

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// An (N,3) float64 C-order view of a numpy array as 3xN Eigen columns, without copying when the
/// input already is float64 C-contiguous. Keeps the array alive as long as the view.
struct PointsView {
  DoubleArray array;
  Eigen::Map<const Eigen::Matrix3Xd> map() const { return {array.data(), 3, size()}; }
  Eigen::Index size() const { return static_cast<Eigen::Index>(array.shape(0)); }
};

/// Throws ValueError "<what>: expected an (N, 3) array, got shape (...)" on a wrong shape.
PointsView points_view(const py::handle& obj, const char* what);

/// A float64 array of exactly the given shape (e.g. {3,3} for K); ValueError naming `what` otherwise.
DoubleArray fixed_array(const py::handle& obj, const std::vector<py::ssize_t>& shape, const char* what);

/// K (3x3, no skew, bottom row 0 0 1) -> fx, fy, cx, cy of `intr`; ValueError naming `what` otherwise.
void intrinsics_from_K(const double* rowmajor9, idmp::PinholeIntrinsics& intr, const std::string& what);

/// A 4x4 rigid transform; ValueError naming `what` if the bottom row is not 0 0 0 1. (Orthonormality of
/// the rotation is checked by idmp::validate_frame in the mapper, which names the camera.)
Eigen::Isometry3d pose_from_4x4(const double* rowmajor16, const std::string& what);

/// Distance / gradient / variance outputs of a query of N points, allocated with the GIL held so the
/// query itself can run without it. Skipped outputs are None and cost nothing in the C++ query.
struct QueryResult {
  py::array_t<double> distance;
  std::optional<py::array_t<double>> gradient, variance;
  idmp::QueryOutputs outputs();
  py::tuple to_tuple() const;
};
QueryResult make_query_result(Eigen::Index n, bool gradient, bool variance);

/// Queries `snap` at the points of `points_obj` with the GIL released (snapshots are immutable).
py::tuple query_snapshot(std::shared_ptr<const idmp::FieldSnapshot> snap, const py::handle& points_obj, bool gradient,
                         bool variance);

/// Signed query: (signed distance (N,), gradient of the signed distance (N,3)), negative inside obstacles,
/// the gradient pointing out of them (idmp::QueryOutputs::signed_distance gives the sign rule).
py::tuple query_signed(std::shared_ptr<const idmp::FieldSnapshot> snap, const py::handle& points_obj);
inline constexpr const char* kQuerySignedDoc =
    "query_signed(points (N,3)) -> (signed_distance (N,) in m, gradient (N,3)).\npoints: metres, world frame W "
    "(points_W); the gradient is in the world frame too.\nNegative inside an obstacle: "
    "the sign comes from the orientation (towards the cameras) of the nearest observed surfaces; the "
    "gradient is that of the signed distance and points out of obstacles. Maps without normals give +distance.";

/// "(3,)" / "(N, 3)": an array's shape as Python prints it, for error messages.
std::string shape_str(const py::array& a);
/// The Python type name of obj (e.g. "str"), for "expected ..., got <type>" messages.
std::string py_type_name(const py::handle& obj);

/// query() of Mapper, DistanceField and Snapshot: one text, so the units and frames are stated once.
inline constexpr const char* kQueryDoc =
    "query(points (N,3), gradient=True, variance=True) -> (distance (N,), gradient (N,3) | None, variance (N,) | None)\n\n"
    "points: float64 (N,3), metres, in the world frame W (points_W).\n"
    "distance: unsigned Euclidean distance in metres (m) to the nearest mapped surface, finite at any range;\n"
    "  inf on an empty map (gradient 0 there).\n"
    "gradient: d distance / d points_W in the world frame (dimensionless, |g| close to 1), pointing away from\n"
    "  the nearest surface.\n"
    "variance: GP predictive variance (dimensionless; larger = less certain).\n"
    "Outputs switched off are None and not computed. ValueError naming the first non-finite point.\n"
    "Releases the GIL; safe from any thread, also while the map updates (it reads the last snapshot).";

/// (N,3) float64 copy of 3xN columns.
py::array_t<double> points_to_numpy(const Eigen::Matrix3Xd& points);

}  // namespace idmp_py
