// Observed space. The update projects voxel centres into the depth image instead of casting rays: every
// voxel in the frustum is tested exactly once (rays would leave gaps between them at range or visit
// near voxels many times), and the cost is the frustum volume / voxel^3, shrinking further as bricks
// fill up (a full brick is skipped without projecting anything).
#include "idmp/observed_space.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <string>

namespace idmp {
namespace {
constexpr int kSide = ObservedBrick::kSide;

int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// One camera, prepared for the voxel test.
struct CameraView {
  const DepthFrame* f = nullptr;
  Eigen::Matrix3d R_CW;
  Eigen::Vector3d t_CW;
  std::array<Eigen::Vector4d, 6> planes_W;  // inward: n.x + d >= 0; 4 sides, near (z >= 0), far (z <= range)
  double range_m = 0;
  bool no_return_ok = false;
  Eigen::Vector3d lo_W, hi_W;  // box of the frustum up to range_m
};

bool valid_depth(const PinholeIntrinsics& K, float m) { return m > K.depth_min_m && m < K.depth_max_m; }
// No return: nothing (0, NaN) or beyond the sensor's range. A reading nearer than depth_min is not
// "no return" here: something is in front of the camera, so nothing along the ray is marked.
bool no_return(const PinholeIntrinsics& K, float m) { return !(m > 0) || m >= K.depth_max_m; }

CameraView make_view(const DepthFrame& f, bool nr_ok, double clear_range_m, double half_voxel_m) {
  CameraView c;
  c.f = &f;
  const auto& K = f.intrinsics;
  const Eigen::Isometry3d T_CW = f.T_W_C.inverse();
  c.R_CW = T_CW.linear();
  c.t_CW = T_CW.translation();
  // One pass over the image without a branch per pixel (a max and an or: the same answer in any
  // order); the branchy loop was the largest part of integrate() outside mark_brick at 2 cm.
  float zmax = 0;
  bool any_no_return = false;
  const double dmin = K.depth_min_m, dmax = K.depth_max_m;  // locals: no reload per pixel (aliasing)
  for (const float m : f.depth.depth_m) {
    const bool valid = m > dmin && m < dmax;  // valid_depth
    zmax = valid && m > zmax ? m : zmax;
    any_no_return |= !valid && (!(m > 0) || m >= dmax);  // no_return
  }
  c.no_return_ok = nr_ok && clear_range_m > 0 && any_no_return;
  c.range_m = std::max(zmax > 0 ? zmax + half_voxel_m : 0.0, c.no_return_ok ? clear_range_m : 0.0);
  const double x0 = -K.cx / K.fx, x1 = (K.width - K.cx) / K.fx, y0 = -K.cy / K.fy, y1 = (K.height - K.cy) / K.fy;
  const std::array<Eigen::Vector4d, 6> planes_C = {Eigen::Vector4d(1, 0, -x0, 0), Eigen::Vector4d(-1, 0, x1, 0),
                                                   Eigen::Vector4d(0, 1, -y0, 0), Eigen::Vector4d(0, -1, y1, 0),
                                                   Eigen::Vector4d(0, 0, 1, 0), Eigen::Vector4d(0, 0, -1, c.range_m)};
  for (std::size_t i = 0; i < planes_C.size(); ++i) {
    const Eigen::Vector3d n_C = planes_C[i].head<3>();
    c.planes_W[i] << c.R_CW.transpose() * n_C, n_C.dot(c.t_CW) + planes_C[i].w();
  }
  c.lo_W = c.hi_W = f.T_W_C.translation();
  for (double x : {x0, x1})
    for (double y : {y0, y1}) {
      const Eigen::Vector3d q = f.T_W_C * Eigen::Vector3d(x * c.range_m, y * c.range_m, c.range_m);
      c.lo_W = c.lo_W.cwiseMin(q);
      c.hi_W = c.hi_W.cwiseMax(q);
    }
  return c;
}

bool box_in_view(const CameraView& c, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  for (const auto& p : c.planes_W) {
    const Eigen::Vector3d v(p.x() >= 0 ? hi.x() : lo.x(), p.y() >= 0 ? hi.y() : lo.y(), p.z() >= 0 ? hi.z() : lo.z());
    if (p.head<3>().dot(v) + p.w() < 0) return false;
  }
  return true;
}

// The voxel test of one brick: sets the bits of voxels whose centre this camera saw. True if any changed.
bool mark_brick(const CameraView& c, const CellKey& b, double voxel_m, double clear_range_m, ObservedBrick& brick) {
  const auto& K = c.f->intrinsics;
  const double half = 0.5 * voxel_m;
  const Eigen::Vector3d origin_W((b.x * kSide + 0.5) * voxel_m, (b.y * kSide + 0.5) * voxel_m, (b.z * kSide + 0.5) * voxel_m);
  const Eigen::Vector3d o_C = c.R_CW * origin_W + c.t_CW;
  const Eigen::Vector3d ex = c.R_CW.col(0) * voxel_m, ey = c.R_CW.col(1) * voxel_m, ez = c.R_CW.col(2) * voxel_m;
  bool changed = false;
  for (int z = 0; z < kSide; ++z)
    for (int y = 0; y < kSide; ++y)
      for (int x = 0; x < kSide; ++x) {
        if (brick.test(x, y, z)) continue;
        const Eigen::Vector3d p = o_C + x * ex + y * ey + z * ez;
        if (!(p.z() > 1e-6) || p.z() > c.range_m) continue;
        const double uf = K.fx * p.x() / p.z() + K.cx, vf = K.fy * p.y() / p.z() + K.cy;
        if (!(uf >= 0 && vf >= 0 && uf < K.width && vf < K.height)) continue;
        const float m = c.f->depth.at(static_cast<int>(uf), static_cast<int>(vf));
        const bool seen = valid_depth(K, m) ? p.z() <= m + half
                                            : c.no_return_ok && no_return(K, m) && p.z() <= clear_range_m;
        if (seen) brick.set(x, y, z), changed = true;
      }
  return changed;
}
}  // namespace

ObservedConfig ObservedConfig::at_resolution(double res_m, double clear_range_m) {
  ObservedConfig c;
  c.voxel_m = kVoxelRatio * res_m;
  c.clear_range_m = clear_range_m;
  return c;
}

void ObservedConfig::validate() const {
  if (!(voxel_m > 0) || !std::isfinite(voxel_m)) throw InvalidInput("ObservedConfig.voxel_m must be positive and finite");
  if (!(clear_range_m >= 0) || !std::isfinite(clear_range_m))
    throw InvalidInput("ObservedConfig.clear_range_m must be >= 0 and finite");
}

bool ObservedBrick::full() const {
  return std::all_of(bits.begin(), bits.end(), [](std::uint64_t w) { return w == ~std::uint64_t{0}; });
}

int ObservedBrick::count() const {
  int n = 0;
  for (std::uint64_t w : bits) n += std::popcount(w);
  return n;
}

ObservedSnapshot::ObservedSnapshot(double voxel_m, BrickMap bricks, bool has_record)
    : voxel_m_(voxel_m), bricks_(std::move(bricks)), has_record_(has_record) {
  if (!(voxel_m_ > 0) || !std::isfinite(voxel_m_)) throw InvalidInput("observed space: voxel_m must be positive and finite");
  for (const auto& [k, b] : bricks_) {
    if (!b) throw InvalidInput("observed space: null brick");
    observed_voxels_ += static_cast<std::size_t>(b->count());
  }
}

CellKey ObservedSnapshot::voxel_of(const Eigen::Vector3d& p) const {
  auto idx = [&](double c) { return static_cast<std::int32_t>(std::clamp(std::floor(c / voxel_m_), -2.0e9, 2.0e9)); };
  return {idx(p.x()), idx(p.y()), idx(p.z())};
}

CellKey ObservedSnapshot::brick_of(const CellKey& v) {
  return {floor_div(v.x, kSide), floor_div(v.y, kSide), floor_div(v.z, kSide)};
}

std::array<int, 3> ObservedSnapshot::local_of(const CellKey& v) {
  auto m = [](int a) { return ((a % kSide) + kSide) % kSide; };
  return {m(v.x), m(v.y), m(v.z)};
}

bool ObservedSnapshot::observed(const Eigen::Vector3d& p_W) const {
  const CellKey v = voxel_of(p_W);
  const auto it = bricks_.find(brick_of(v));
  if (it == bricks_.end()) return false;
  const auto l = local_of(v);
  return it->second->test(l[0], l[1], l[2]);
}

void ObservedSnapshot::observed(const PointsRef& points_W, std::span<std::uint8_t> out) const {
  if (out.size() != static_cast<std::size_t>(points_W.cols()))
    throw InvalidInput("observed: output holds " + std::to_string(out.size()) + " entries for " +
                       std::to_string(points_W.cols()) + " points");
  require_finite(points_W, "observed points_W");
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, points_W.cols(), 4096), [&](const tbb::blocked_range<Eigen::Index>& r) {
    for (Eigen::Index i = r.begin(); i != r.end(); ++i)
      out[static_cast<std::size_t>(i)] = observed(Eigen::Vector3d(points_W.col(i))) ? 1 : 0;
  });
}

std::size_t ObservedSnapshot::memory_bytes() const {
  // Per brick: the bits, the make_shared control block (vptr + two counters) and the hash node (next
  // pointer, key, shared_ptr); plus the bucket array. Allocator headers are not counted.
  constexpr std::size_t kNode = sizeof(void*) + sizeof(CellKey) + 4 + sizeof(std::shared_ptr<const ObservedBrick>);
  return bricks_.size() * (sizeof(ObservedBrick) + 16 + kNode) + bricks_.bucket_count() * sizeof(void*);
}

ObservedSpace::ObservedSpace(const ObservedConfig& cfg) : cfg_((cfg.validate(), cfg)) {
  snapshot_ = std::make_shared<const ObservedSnapshot>(cfg_.voxel_m, ObservedSnapshot::BrickMap{});
}

std::shared_ptr<const ObservedSnapshot> ObservedSpace::snapshot() const { return std::atomic_load(&snapshot_); }

void ObservedSpace::reset(std::shared_ptr<const ObservedSnapshot> s) {
  if (!s) throw InvalidInput("ObservedSpace::reset: null snapshot");
  cfg_.voxel_m = s->voxel_m();  // continue on the record's grid
  // A missing record restarts empty: what the mapper observes from now on is a record again.
  if (!s->has_record()) s = std::make_shared<const ObservedSnapshot>(s->voxel_m(), ObservedSnapshot::BrickMap{});
  std::atomic_store(&snapshot_, std::move(s));
}

void ObservedSpace::integrate(std::span<const DepthFrame> frames, std::span<const char> no_return_ok) {
  if (no_return_ok.size() != frames.size())
    throw InvalidInput("ObservedSpace::integrate: " + std::to_string(no_return_ok.size()) + " health flags for " +
                       std::to_string(frames.size()) + " frames");
  for (std::size_t c = 0; c < frames.size(); ++c) validate_frame(frames[c], ("observed space: camera " + std::to_string(c)).c_str());
  const std::shared_ptr<const ObservedSnapshot> cur = snapshot();
  const double v = cfg_.voxel_m, brick_m = v * kSide;
  // Bricks changed by this update (old bits included); published together at the end.
  std::unordered_map<CellKey, ObservedBrick, CellKeyHash> pending;
  auto existing = [&](const CellKey& k) -> const ObservedBrick* {
    if (const auto it = pending.find(k); it != pending.end()) return &it->second;
    if (const auto it = cur->bricks().find(k); it != cur->bricks().end()) return it->second.get();
    return nullptr;
  };
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const CameraView cam = make_view(frames[c], no_return_ok[c] != 0, cfg_.clear_range_m, 0.5 * v);
    if (!(cam.range_m > 0)) continue;
    // 1. Free space (and surfaces within half a voxel behind the centre): bricks in the frustum.
    std::vector<CellKey> cand;
    const CellKey b0{static_cast<std::int32_t>(std::floor(cam.lo_W.x() / brick_m)), static_cast<std::int32_t>(std::floor(cam.lo_W.y() / brick_m)),
                     static_cast<std::int32_t>(std::floor(cam.lo_W.z() / brick_m))};
    const CellKey b1{static_cast<std::int32_t>(std::floor(cam.hi_W.x() / brick_m)), static_cast<std::int32_t>(std::floor(cam.hi_W.y() / brick_m)),
                     static_cast<std::int32_t>(std::floor(cam.hi_W.z() / brick_m))};
    for (std::int32_t z = b0.z; z <= b1.z; ++z)
      for (std::int32_t y = b0.y; y <= b1.y; ++y)
        for (std::int32_t x = b0.x; x <= b1.x; ++x) {
          const Eigen::Vector3d lo(x * brick_m, y * brick_m, z * brick_m);
          if (!box_in_view(cam, lo, lo + Eigen::Vector3d::Constant(brick_m))) continue;
          const ObservedBrick* b = existing({x, y, z});
          if (!b || !b->full()) cand.push_back({x, y, z});
        }
    std::vector<ObservedBrick> work(cand.size());
    std::vector<char> changed(cand.size(), 0);
    tbb::parallel_for(std::size_t(0), cand.size(), [&](std::size_t i) {
      if (const ObservedBrick* b = existing(cand[i])) work[i] = *b;
      changed[i] = mark_brick(cam, cand[i], v, cfg_.clear_range_m, work[i]);
    });
    for (std::size_t i = 0; i < cand.size(); ++i)
      if (changed[i]) pending[cand[i]] = work[i];
    // 2. Surface voxels: the voxel of every measured point (strided to about two pixels per voxel at
    // the far end of the range), which the centre test misses at grazing angles and silhouettes.
    const auto& K = frames[c].intrinsics;
    const int stride = std::clamp(static_cast<int>(std::min(K.fx, K.fy) * v / (2.0 * K.depth_max_m)), 1, 16);
    // Neighbouring pixels mostly fall into one brick: its lookup (pending, then the record) is kept.
    // The pointer stays valid: unordered_map never moves its elements, and it is refreshed whenever
    // this brick enters pending.
    CellKey last_bk;
    const ObservedBrick* last = nullptr;
    bool have_last = false;
    for (int pv = 0; pv < K.height; pv += stride)
      for (int pu = 0; pu < K.width; pu += stride) {
        const float m = frames[c].depth.at(pu, pv);
        if (!valid_depth(K, m)) continue;
        const Eigen::Vector3d p_W = frames[c].T_W_C * Eigen::Vector3d((pu - K.cx) / K.fx * m, (pv - K.cy) / K.fy * m, m);
        const CellKey vox = cur->voxel_of(p_W), bk = ObservedSnapshot::brick_of(vox);
        const auto l = ObservedSnapshot::local_of(vox);
        const ObservedBrick* b = have_last && bk == last_bk ? last : existing(bk);
        last_bk = bk, last = b, have_last = true;
        if (b && b->test(l[0], l[1], l[2])) continue;
        ObservedBrick& dst = pending[bk];  // a brick enters pending with its old bits plus the new one
        if (&dst != b) dst = b ? *b : ObservedBrick{};
        dst.set(l[0], l[1], l[2]);
        last = &dst;
      }
  }
  if (pending.empty()) return;  // nothing new: the published snapshot stays
  ObservedSnapshot::BrickMap next = cur->bricks();  // shares every unchanged brick (copy-on-write)
  for (auto& [k, b] : pending) next[k] = std::make_shared<const ObservedBrick>(b);
  std::atomic_store(&snapshot_, std::make_shared<const ObservedSnapshot>(v, std::move(next)));
}

}  // namespace idmp
