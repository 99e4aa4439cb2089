#include "frames.hpp"

#include <idmp/io/png.hpp>

#include <cmath>
#include <limits>

namespace idmp_py {
namespace {

[[noreturn]] void bad(const std::string& msg) { throw idmp::InvalidInput(msg); }

std::string idx(const char* name, std::size_t c, std::size_t n) {
  return n == 1 ? std::string(name) : std::string(name) + "[" + std::to_string(c) + "]";
}

// Depth arrays: one (H,W), a stacked (C,H,W), or a list/tuple of (H,W) arrays of possibly different sizes.
std::vector<py::array> split_depth(const py::object& depth) {
  std::vector<py::array> out;
  if (py::isinstance<py::list>(depth) || py::isinstance<py::tuple>(depth)) {
    for (auto d : depth) out.push_back(py::array::ensure(d));
  } else {
    py::array a = py::array::ensure(depth);
    if (a && a.ndim() == 3) {
      for (py::ssize_t c = 0; c < a.shape(0); ++c) out.push_back(a[py::int_(c)].cast<py::array>());
    } else {
      out.push_back(a);
    }
  }
  if (out.empty()) bad("depth: no images given");
  return out;
}

idmp::DepthImage depth_image(const py::array& a, const py::object& depth_scale, const std::string& what) {
  if (!a || a.ndim() != 2) bad(what + ": expected an (H, W) array");
  idmp::require_image_size(a.shape(1), a.shape(0), what);  // the same limit as the PNG reader
  idmp::DepthImage img;
  img.height = static_cast<int>(a.shape(0));
  img.width = static_cast<int>(a.shape(1));
  img.depth_m.resize(static_cast<std::size_t>(a.size()));
  const char kind = a.dtype().kind();
  if (kind == 'f') {
    // Float images are metres already; a scale would be ambiguous (divide or not?), so refuse it.
    if (!depth_scale.is_none()) bad(what + ": depth_scale applies to integer images only (float depth is metres)");
    auto f = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
    std::copy(f.data(), f.data() + f.size(), img.depth_m.begin());
  } else if (kind == 'u' || kind == 'i') {
    // Integer images are sensor units (uint16 PNG style): v / depth_scale metres, v <= 0 = no return.
    const double scale = depth_scale.is_none() ? idmp::kDefaultDepthScale : depth_scale.cast<double>();
    if (!(scale > 0.0) || !std::isfinite(scale)) bad(what + ": depth_scale must be positive and finite");
    auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
    for (py::ssize_t i = 0; i < v.size(); ++i)
      img.depth_m[static_cast<std::size_t>(i)] = v.data()[i] > 0 ? static_cast<float>(v.data()[i] / scale) : 0.0f;
  } else {
    bad(what + ": dtype must be float (metres) or integer (units of depth_scale)");
  }
  return img;
}

// A (R,C) matrix for every camera from one broadcast (R,C) or a stacked (n,R,C) array.
const double* per_camera(const DoubleArray& a, std::size_t c, std::size_t n, py::ssize_t rows, py::ssize_t cols,
                         bool broadcast_ok, const char* what) {
  const bool single = a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols;
  const bool stacked = a.ndim() == 3 && a.shape(1) == rows && a.shape(2) == cols &&
                       static_cast<std::size_t>(a.shape(0)) == n;
  if (single && (n == 1 || broadcast_ok)) return a.data();
  if (stacked) return a.data() + c * static_cast<std::size_t>(rows * cols);
  bad(std::string(what) + ": expected " + (broadcast_ok || n == 1 ? "one " : "") + std::to_string(rows) + "x" +
      std::to_string(cols) + " matrix" + (n > 1 ? " per camera (" + std::to_string(n) + ")" : std::string()));
}

// A per-camera scalar: None (C++ default), one number, or a sequence of n numbers.
double per_camera_scalar(const py::object& v, std::size_t c, std::size_t n, double fallback, const char* what) {
  if (v.is_none()) return fallback;
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v) || py::isinstance<py::array>(v)) {
    auto a = DoubleArray::ensure(v);
    if (!a || a.ndim() > 1 || (a.ndim() == 1 && static_cast<std::size_t>(a.size()) != n))
      bad(std::string(what) + ": expected a number or one per camera (" + std::to_string(n) + ")");
    return a.ndim() == 0 ? a.data()[0] : a.data()[c];
  }
  return v.cast<double>();
}

}  // namespace

std::vector<idmp::DepthFrame> frames_from_py(const py::object& depth, const py::object& K, const py::object& T_W_C,
                                             const FrameOptions& opt) {
  const std::vector<py::array> images = split_depth(depth);
  const std::size_t n = images.size();
  const DoubleArray Ka = DoubleArray::ensure(K), Ta = DoubleArray::ensure(T_W_C);
  if (!Ka) bad("K: expected a numeric array");
  if (!Ta) bad("T_W_C: expected a numeric array");
  const idmp::PinholeIntrinsics defaults;  // depth range defaults come from the C++ struct
  std::vector<idmp::DepthFrame> frames(n);
  for (std::size_t c = 0; c < n; ++c) {
    idmp::DepthFrame& f = frames[c];
    f.depth = depth_image(images[c], opt.depth_scale, idx("depth", c, n));
    f.intrinsics.width = f.depth.width;
    f.intrinsics.height = f.depth.height;
    intrinsics_from_K(per_camera(Ka, c, n, 3, 3, true, "K"), f.intrinsics, idx("K", c, n));
    f.intrinsics.depth_min_m = per_camera_scalar(opt.depth_min_m, c, n, defaults.depth_min_m, "depth_min_m");
    f.intrinsics.depth_max_m = per_camera_scalar(opt.depth_max_m, c, n, defaults.depth_max_m, "depth_max_m");
    f.T_W_C = pose_from_4x4(per_camera(Ta, c, n, 4, 4, false, "T_W_C"), idx("T_W_C", c, n));
  }
  return frames;
}

idmp::DepthImage render_points(const idmp::PointsRef& points_C, const idmp::PinholeIntrinsics& K) {
  idmp::DepthImage img;
  img.width = K.width;
  img.height = K.height;
  img.depth_m.assign(static_cast<std::size_t>(K.width) * static_cast<std::size_t>(K.height), 0.0f);
  const float inf = std::numeric_limits<float>::infinity();
  std::fill(img.depth_m.begin(), img.depth_m.end(), inf);
  for (Eigen::Index i = 0; i < points_C.cols(); ++i) {
    const double z = points_C(2, i);
    if (!(z > 0.0)) continue;  // behind the camera: not observable by a pinhole
    // The mapper back-projects pixel (u, v) along ((u - cx) / fx, (v - cy) / fy, 1), so the nearest
    // integer pixel is the one whose ray passes closest to the point.
    const double u = std::round(K.fx * points_C(0, i) / z + K.cx);
    const double v = std::round(K.fy * points_C(1, i) / z + K.cy);
    if (!(u >= 0 && v >= 0 && u < K.width && v < K.height)) continue;
    float& px = img.depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(K.width) + static_cast<std::size_t>(u)];
    px = std::min(px, static_cast<float>(z));  // z-buffer: the nearest point occludes the rest
  }
  for (float& d : img.depth_m)
    if (d == inf) d = 0.0f;  // no point on this ray: no return
  return img;
}

}  // namespace idmp_py
