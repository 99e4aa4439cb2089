#include "idmp/camera.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "idmp/types.hpp"

namespace idmp {

void validate_frame(const DepthFrame& f, const char* what) {
  const std::string w(what);
  const auto& K = f.intrinsics;
  if (K.width <= 0 || K.height <= 0) throw InvalidInput(w + ": intrinsics width/height must be positive");
  if (!(K.fx > 0) || !(K.fy > 0) || !std::isfinite(K.fx) || !std::isfinite(K.fy) || !std::isfinite(K.cx) ||
      !std::isfinite(K.cy))
    throw InvalidInput(w + ": intrinsics fx, fy must be positive and cx, cy finite");
  if (!(K.depth_max_m > K.depth_min_m) || !(K.depth_min_m >= 0)) throw InvalidInput(w + ": need 0 <= depth_min_m < depth_max_m");
  if (f.depth.width != K.width || f.depth.height != K.height)
    throw InvalidInput(w + ": depth image is " + std::to_string(f.depth.width) + "x" + std::to_string(f.depth.height) +
                       " but intrinsics say " + std::to_string(K.width) + "x" + std::to_string(K.height));
  if (f.depth.depth_m.size() != static_cast<std::size_t>(K.width) * static_cast<std::size_t>(K.height))
    throw InvalidInput(w + ": depth buffer size does not match width*height");
  const Eigen::Matrix4d M = f.T_W_C.matrix();
  if (!M.allFinite()) throw InvalidInput(w + ": pose T_W_C is not finite");
  if (const double far_m = M.topRightCorner<3, 1>().cwiseAbs().maxCoeff(); !(far_m <= kMaxPoseCoordinate_m)) {
    char b[96];
    std::snprintf(b, sizeof b, ": pose T_W_C position %g m is beyond the supported |coordinate| <= %g m", far_m,
                  kMaxPoseCoordinate_m);
    throw InvalidInput(w + b);
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4 || R.determinant() < 0.0)
    throw InvalidInput(w + ": pose T_W_C rotation is not orthonormal (broken pose)");
}

}  // namespace idmp
