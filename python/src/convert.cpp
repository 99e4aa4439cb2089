#include "convert.hpp"

#include <cmath>
#include <sstream>

namespace idmp_py {

std::string shape_str(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

std::string py_type_name(const py::handle& obj) { return py::str(py::type::of(obj).attr("__name__")); }

namespace {

// Caller mistakes are reported as idmp::InvalidInput so they reach Python as ValueError through the
// same translator as the library's own errors.
[[noreturn]] void bad(const std::string& msg) { throw idmp::InvalidInput(msg); }

}  // namespace

PointsView points_view(const py::handle& obj, const char* what) {
  PointsView v;
  v.array = DoubleArray::ensure(obj);
  if (!v.array) bad(std::string(what) + ": expected a numeric (N, 3) array");
  if (v.array.ndim() != 2 || v.array.shape(1) != 3)
    bad(std::string(what) + ": expected an (N, 3) array, got shape " + shape_str(v.array));
  // (N,3) C-order is x y z per point, i.e. exactly the column-major 3xN layout Eigen expects, so
  // map() views it without a copy.
  return v;
}

DoubleArray fixed_array(const py::handle& obj, const std::vector<py::ssize_t>& shape, const char* what) {
  DoubleArray a = DoubleArray::ensure(obj);
  if (!a) bad(std::string(what) + ": expected a numeric array");
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = a.shape(static_cast<py::ssize_t>(i)) == shape[i];
  if (!ok) {
    std::ostringstream s;
    s << what << ": expected shape (";
    for (std::size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
    s << "), got " << shape_str(a);
    bad(s.str());
  }
  return a;
}

void intrinsics_from_K(const double* k, idmp::PinholeIntrinsics& intr, const std::string& what) {
  // The library's camera model is a skew-free pinhole; anything else would be silently mis-projected.
  for (int i = 0; i < 9; ++i)
    if (!std::isfinite(k[i])) bad(what + ": not finite");
  if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0)
    bad(what + ": expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (pinhole without skew)");
  intr.fx = k[0];
  intr.fy = k[4];
  intr.cx = k[2];
  intr.cy = k[5];
}

Eigen::Isometry3d pose_from_4x4(const double* m, const std::string& what) {
  constexpr double kTol = 1e-9;
  if (!(std::abs(m[12]) <= kTol && std::abs(m[13]) <= kTol && std::abs(m[14]) <= kTol && std::abs(m[15] - 1.0) <= kTol))
    bad(what + ": bottom row must be 0 0 0 1");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = m[4 * r + c];
  return T;
}

idmp::QueryOutputs QueryResult::outputs() {
  idmp::QueryOutputs o;
  auto span = [](py::array_t<double>& a) { return std::span<double>(a.mutable_data(), static_cast<std::size_t>(a.size())); };
  o.distance = span(distance);
  if (gradient) o.gradient = span(*gradient);
  if (variance) o.variance = span(*variance);
  return o;
}

py::tuple QueryResult::to_tuple() const {
  auto or_none = [](const std::optional<py::array_t<double>>& a) -> py::object {
    return a ? py::object(*a) : py::object(py::none());
  };
  return py::make_tuple(distance, or_none(gradient), or_none(variance));
}

QueryResult make_query_result(Eigen::Index n, bool gradient, bool variance) {
  const auto N = static_cast<py::ssize_t>(n);
  QueryResult r;
  r.distance = py::array_t<double>(N);
  if (gradient) r.gradient = py::array_t<double>({N, py::ssize_t{3}});
  if (variance) r.variance = py::array_t<double>(N);
  return r;
}

py::tuple query_signed(std::shared_ptr<const idmp::FieldSnapshot> snap, const py::handle& points_obj) {
  PointsView pts = points_view(points_obj, "points");
  const auto n = static_cast<py::ssize_t>(pts.size());
  py::array_t<double> sd(n), grad({n, py::ssize_t{3}});
  {
    py::gil_scoped_release release;
    std::vector<double> d(static_cast<std::size_t>(n));
    std::span<double> s(sd.mutable_data(), static_cast<std::size_t>(n)), g(grad.mutable_data(), 3 * static_cast<std::size_t>(n));
    snap->query(pts.map(), {d, g, {}, s});
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s[i] < 0.0) g[3 * i] = -g[3 * i], g[3 * i + 1] = -g[3 * i + 1], g[3 * i + 2] = -g[3 * i + 2];
  }
  return py::make_tuple(sd, grad);
}

py::tuple query_snapshot(std::shared_ptr<const idmp::FieldSnapshot> snap, const py::handle& points_obj, bool gradient,
                         bool variance) {
  PointsView pts = points_view(points_obj, "points");
  QueryResult r = make_query_result(pts.size(), gradient, variance);
  const idmp::QueryOutputs out = r.outputs();
  {
    // The snapshot is immutable and the buffers are ours: nothing here touches Python objects.
    py::gil_scoped_release release;
    snap->query(pts.map(), out);
  }
  return r.to_tuple();
}

py::array_t<double> points_to_numpy(const Eigen::Matrix3Xd& points) {
  py::array_t<double> a({static_cast<py::ssize_t>(points.cols()), py::ssize_t{3}});
  std::copy(points.data(), points.data() + points.size(), a.mutable_data());
  return a;
}

}  // namespace idmp_py
