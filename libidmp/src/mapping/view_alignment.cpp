#include "view_alignment.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

#include "frustum.hpp"
#include "map_rules.hpp"

namespace idmp::detail {
namespace {
constexpr int kIterations = 6;       // reweighting rounds of the robust fit
constexpr int kAnneal = 3;           // the first rounds widen the robust scale 8x, 4x, 2x
constexpr double kPrior = 0.01;      // ridge on each unknown, relative to the total weight: keeps the
                                     // directions the view does not constrain (a single plane) at zero
constexpr double kLever_m = 1.0;     // rotation unknowns are scaled to a 1 m lever
constexpr std::size_t kMaxPoints = 2000;
}  // namespace

std::vector<ViewCorrection> estimate_view_corrections(std::span<const DepthFrame> frames, const ViewPoints& view,
                                                      const AlignmentParams& p) {
  std::vector<ViewCorrection> out(frames.size());
  std::vector<std::size_t> sel;
  for (std::size_t c = 0; c < frames.size(); ++c) {
    ViewCorrection& vc = out[c];
    vc.c = frames[c].T_W_C.translation();
    sel.clear();
    // Six unknowns need a few thousand points, not the whole view: a fixed stride keeps the cost flat
    // (and deterministic). With one camera every view point is in its frustum already.
    const std::size_t stride = std::max<std::size_t>(1, view.ids.size() / kMaxPoints);
    for (std::size_t i = 0; i < view.ids.size(); i += stride)
      if (view.d_m[i] < p.band_m &&
          (frames.size() == 1 || in_view(frames[c], view.points_W.col(static_cast<Eigen::Index>(i)), 0.0)))
        sel.push_back(i);
    if (sel.size() < p.min_points) continue;
    using Vec6 = Eigen::Matrix<double, 6, 1>;
    auto jac = [&](std::size_t i) {
      const Eigen::Vector3d g(view.grad[3 * i], view.grad[3 * i + 1], view.grad[3 * i + 2]);
      const Eigen::Vector3d q = (view.points_W.col(static_cast<Eigen::Index>(i)) - vc.c) / kLever_m;
      Vec6 J;
      J << g, q.cross(g);
      return J;
    };
    Vec6 x = Vec6::Zero();  // [t; w * lever]
    double sw = 0, r2_before = 0, r2_after = 0;
    for (int it = 0; it <= kIterations; ++it) {
      Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
      Vec6 b = Vec6::Zero();
      sw = r2_before = r2_after = 0;
      for (std::size_t i : sel) {
        const Vec6 J = jac(i);
        const double d = view.d_m[i], r = d + J.dot(x);
        // Annealed: wide first, so a large offset (a misregistered frame) is found, then tight.
        const double sc = p.scale_m * std::max(1.0, std::ldexp(1.0, kAnneal - it));
        const double w = 1.0 / (1.0 + (r / sc) * (r / sc));
        H.noalias() += w * J * J.transpose();
        b.noalias() += w * d * J;
        sw += w, r2_before += w * d * d, r2_after += w * r * r;
      }
      if (it == kIterations) break;  // the last round only scores x
      H.diagonal().array() += kPrior * sw;
      x = -H.ldlt().solve(b);
    }
    vc.t = x.head<3>();
    vc.w = x.tail<3>() / kLever_m;
    vc.used = sel.size();
    vc.rms_before_m = std::sqrt(r2_before / std::max(sw, 1e-12));
    vc.rms_after_m = std::sqrt(r2_after / std::max(sw, 1e-12));
    double max_shift = 0;
    for (std::size_t i : sel) max_shift = std::max(max_shift, vc.shift(view.points_W.col(static_cast<Eigen::Index>(i))).norm());
    vc.max_shift_m = max_shift;
    vc.valid = x.allFinite() && max_shift <= p.max_shift_m && vc.rms_after_m < vc.rms_before_m;
    if (!vc.valid) vc.t.setZero(), vc.w.setZero();
  }
  return out;
}

}  // namespace idmp::detail
