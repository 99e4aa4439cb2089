#include "eval_real_support.hpp"

#include <nanoflann.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace eval_real {

// ---------------------------------------------------------------------------------------------- VoxelUnion

VoxelUnion::VoxelUnion(double voxel_m, std::size_t expected) : voxel_m_(voxel_m), inv_(1.0 / voxel_m) {
  if (!(voxel_m > 0)) throw std::invalid_argument("VoxelUnion: voxel size must be positive");
  std::size_t cap = 64;
  while (cap < 2 * expected) cap <<= 1;
  slots_.assign(cap, Slot{kEmpty, 0, 0, 0, 0, 0});
}

namespace {
// Full 64-bit mix (murmur3 fmix64). A bare multiply keeps only the key's low bits in the low bits of the
// product, so x (key bits 42-62) would never reach the slot index and every row along x would collide.
std::size_t slot_of(std::uint64_t key, std::size_t mask) {
  key ^= key >> 33;
  key *= 0xFF51AFD7ED558CCDull;
  key ^= key >> 33;
  key *= 0xC4CEB9FE1A85EC53ull;
  key ^= key >> 33;
  return key & mask;
}
}  // namespace

std::uint64_t VoxelUnion::key_of(const Eigen::Vector3d& p_W, Eigen::Array3d* offset) const {
  // 21 bits per axis: +-1M voxels (+-5 km at 5 mm); points beyond are clamped into the edge voxels.
  const Eigen::Array3d c = (p_W.array() * inv_).floor().max(-double(kBias)).min(double(kBias - 1));
  if (offset) *offset = p_W.array() - c * voxel_m_;
  auto bits = [](double v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v) + kBias) & 0x1FFFFFull; };
  return bits(c.x()) << 42 | bits(c.y()) << 21 | bits(c.z());
}

std::uint32_t VoxelUnion::frames_at(const Eigen::Vector3d& p_W) const {
  const std::uint64_t key = key_of(p_W, nullptr);
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = slot_of(key, mask);; i = (i + 1) & mask) {
    if (slots_[i].key == key) return slots_[i].frames;
    if (slots_[i].key == kEmpty) return 0;
  }
}

void VoxelUnion::add(const Eigen::Vector3d& p_W) {
  Eigen::Array3d off;
  const std::uint64_t key = key_of(p_W, &off);
  const Slot s{key, static_cast<float>(off.x()), static_cast<float>(off.y()), static_cast<float>(off.z()), 1, 1};
  if (key == last_key_) {  // neighbouring pixels often share a voxel
    Slot& t = slots_[last_slot_];
    t.sx += s.sx, t.sy += s.sy, t.sz += s.sz, t.n += 1;
  } else {
    add_slot(s, false);
  }
}

void VoxelUnion::add_slot(const Slot& s, bool count_frames) {
  const std::size_t mask = slots_.size() - 1;
  std::size_t i = slot_of(s.key, mask);
  while (slots_[i].key != kEmpty && slots_[i].key != s.key) i = (i + 1) & mask;
  Slot& t = slots_[i];
  if (t.key == kEmpty) {
    t = s;
    if (++used_ * 2 > slots_.size()) {
      grow();
      last_key_ = kEmpty;
      return;
    }
  } else {
    t.sx += s.sx, t.sy += s.sy, t.sz += s.sz, t.n += s.n;
    if (count_frames) t.frames += s.frames;
  }
  last_key_ = s.key, last_slot_ = i;
}

void VoxelUnion::grow() {
  std::vector<Slot> old = std::move(slots_);
  slots_.assign(old.size() * 2, Slot{kEmpty, 0, 0, 0, 0, 0});
  const std::size_t mask = slots_.size() - 1;
  for (const Slot& s : old) {
    if (s.key == kEmpty) continue;
    std::size_t i = slot_of(s.key, mask);
    while (slots_[i].key != kEmpty) i = (i + 1) & mask;
    slots_[i] = s;
  }
}

void VoxelUnion::clear() {
  for (Slot& s : slots_) s.key = kEmpty;
  used_ = 0;
  last_key_ = kEmpty;
}

void VoxelUnion::merge(const VoxelUnion& o) {
  if (o.voxel_m_ != voxel_m_) throw std::invalid_argument("VoxelUnion::merge: voxel sizes differ");
  // Gather o's voxels, then insert with the home slots of the next kAhead prefetched: the big union is
  // far larger than the caches and every insertion would otherwise wait for memory.
  constexpr std::size_t kAhead = 16;
  std::vector<const Slot*> src;
  src.reserve(o.used_);
  for (const Slot& s : o.slots_)
    if (s.key != kEmpty) src.push_back(&s);
  for (std::size_t i = 0; i < src.size(); ++i) {
    if (i + kAhead < src.size()) __builtin_prefetch(&slots_[slot_of(src[i + kAhead]->key, slots_.size() - 1)], 1);
    add_slot(*src[i], true);
  }
  last_key_ = kEmpty;
}

Eigen::Matrix3Xd VoxelUnion::centroids(std::uint32_t min_frames) const {
  std::vector<std::pair<std::uint64_t, std::size_t>> order;
  order.reserve(used_);
  for (std::size_t i = 0; i < slots_.size(); ++i)
    if (slots_[i].key != kEmpty && slots_[i].frames >= min_frames) order.emplace_back(slots_[i].key, i);
  std::sort(order.begin(), order.end());
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(order.size()));
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Slot& s = slots_[order[k].second];
    const std::uint64_t key = s.key;
    auto corner = [&](int shift) {
      return static_cast<double>(static_cast<std::int64_t>(key >> shift & 0x1FFFFFull) - kBias) * voxel_m_;
    };
    const double n = static_cast<double>(s.n);
    out.col(static_cast<Eigen::Index>(k)) = Eigen::Vector3d(corner(42) + s.sx / n, corner(21) + s.sy / n, corner(0) + s.sz / n);
  }
  return out;
}

// -------------------------------------------------------------------------------------------- NearestPoint

namespace {
struct Cloud {
  const Eigen::Matrix3Xd* m;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(m->cols()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return (*m)(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(i));
  }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3>;
}  // namespace

struct NearestPoint::Impl {
  Cloud cloud;
  Tree tree;
  explicit Impl(const Eigen::Matrix3Xd* m) : cloud{m}, tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree.buildIndex();
  }
};

NearestPoint::NearestPoint(Eigen::Matrix3Xd points_W) : pts_(std::move(points_W)) {
  if (pts_.cols() > 0) impl_ = std::make_unique<Impl>(&pts_);
}

NearestPoint::~NearestPoint() = default;

std::vector<double> NearestPoint::distances_m(const Eigen::Matrix3Xd& q_W) const {
  const auto n = static_cast<std::size_t>(q_W.cols());
  std::vector<double> out(n, std::numeric_limits<double>::infinity());
  if (!impl_) return out;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      std::size_t idx = 0;
      double d2 = 0;
      nanoflann::KNNResultSet<double> rs(1);
      rs.init(&idx, &d2);
      const Eigen::Vector3d q = q_W.col(static_cast<Eigen::Index>(i));
      impl_->tree.findNeighbors(rs, q.data(), nanoflann::SearchParams());
      out[i] = std::sqrt(d2);
    }
  });
  return out;
}

// ------------------------------------------------------------------------------------------------ the rest

std::size_t count_valid(const idmp::DepthFrame& f) {
  std::size_t n = 0;
  for (float z : f.depth.depth_m)
    if (std::isfinite(z) && z > 0 && z >= f.intrinsics.depth_min_m && z <= f.intrinsics.depth_max_m) ++n;
  return n;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

double share_above(const std::vector<double>& v, double threshold) {
  if (v.empty()) return 0.0;
  const auto n = std::count_if(v.begin(), v.end(), [&](double x) { return x > threshold; });
  return static_cast<double>(n) / static_cast<double>(v.size());
}

std::vector<BandStats> band_stats(const std::vector<double>& ref_m, const std::vector<double>& est_m,
                                  const std::vector<Band>& bands) {
  std::vector<BandStats> out;
  for (const Band& b : bands) {
    BandStats s;
    s.band = b;
    std::vector<double> abs_e;
    double sum = 0, sq = 0;
    for (std::size_t i = 0; i < ref_m.size(); ++i) {
      if (!(ref_m[i] >= b.lo_m && ref_m[i] < b.hi_m)) continue;
      ++s.count;
      if (!std::isfinite(est_m[i])) {
        ++s.nonfinite;
        continue;
      }
      const double e = est_m[i] - ref_m[i];
      abs_e.push_back(std::abs(e));
      sum += e;
      sq += e * e;
    }
    const double n = static_cast<double>(abs_e.size());
    s.median_abs_m = median(abs_e);
    s.share_over_5cm = share_above(abs_e, 0.05);
    if (!abs_e.empty()) {
      const auto k = static_cast<std::size_t>(std::ceil(0.95 * n)) - 1;
      std::nth_element(abs_e.begin(), abs_e.begin() + static_cast<std::ptrdiff_t>(k), abs_e.end());
      s.p95_abs_m = abs_e[k];
    } else {
      s.p95_abs_m = std::nan("");
    }
    s.mean_signed_m = n > 0 ? sum / n : std::nan("");
    s.rmse_m = n > 0 ? std::sqrt(sq / n) : std::nan("");
    out.push_back(s);
  }
  return out;
}

Eigen::Matrix3Xd grid_points(const Eigen::Vector3d& lo_W, const Eigen::Vector3d& hi_W, double step_m) {
  const Eigen::Array3d k0 = (lo_W.array() / step_m).ceil(), k1 = (hi_W.array() / step_m).floor();
  const Eigen::Array3i n = (k1 - k0 + 1).max(0).cast<int>();
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(n.x()) * n.y() * n.z());
  Eigen::Index c = 0;
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) out.col(c++) = ((k0 + Eigen::Array3d(x, y, z)) * step_m).matrix();
  return out;
}

Eigen::Isometry3d perturb_pose(const Eigen::Isometry3d& T_W_C, double sigma_m, double sigma_rad, std::mt19937_64& rng) {
  // Per-axis sigma / sqrt(3): sigma_m and sigma_rad are the RMS of the error's magnitude.
  std::normal_distribution<double> n01(0.0, 1.0 / std::sqrt(3.0));
  const Eigen::Vector3d t(n01(rng), n01(rng), n01(rng));
  const Eigen::Vector3d w(n01(rng), n01(rng), n01(rng));
  Eigen::Isometry3d dT = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d rv = sigma_rad * w;
  if (rv.norm() > 0) dT.linear() = Eigen::AngleAxisd(rv.norm(), rv.normalized()).toRotationMatrix();
  dT.translation() = sigma_m * t;
  Eigen::Isometry3d out = T_W_C * dT;
  // Re-orthonormalise: the product of two rotations drifts by ~1e-16, keep it exactly rigid.
  out.linear() = Eigen::Quaterniond(out.linear()).normalized().toRotationMatrix();
  return out;
}

std::size_t drop_pixels(idmp::DepthFrame& f, double p, std::mt19937_64& rng) {
  if (!(p > 0)) return 0;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::size_t n = 0;
  for (float& z : f.depth.depth_m) {
    if (!(std::isfinite(z) && z > 0 && z >= f.intrinsics.depth_min_m && z <= f.intrinsics.depth_max_m)) continue;
    if (u01(rng) < p) {
      z = 0.0f;
      ++n;
    }
  }
  return n;
}

std::uint64_t frame_seed(std::uint64_t seed, std::size_t frame, std::uint64_t stream) {
  // splitmix64 of (seed, frame, stream): independent streams per frame and per use.
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + frame * 0xBF58476D1CE4E5B9ull + stream * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace eval_real
