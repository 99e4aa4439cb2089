#pragma once
// Open-addressing table voxel key -> running sums of positions and normals; far cheaper than
// std::unordered_map for ~1e5 inserts per frame, which is the hot spot of back-projection.
#include <Eigen/Core>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <utility>
#include <vector>

namespace idmp::detail {

struct VoxelSum {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  double w = 0.0;
  void add(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) { p += p_W, n += n_W, w += 1.0; }
  void add(const VoxelSum& o) { p += o.p, n += o.n, w += o.w; }
  Eigen::Vector3d centroid() const { return p / w; }
  Eigen::Vector3d normal() const {
    const double len = n.norm();
    // Normals that cancel out (a noisy corner) give no orientation rather than a random one.
    return len > 0.3 * w ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
};

class VoxelAccumulator {
 public:
  explicit VoxelAccumulator(std::size_t expected = 0) { reset(expected); }
  /// Empties the table for about `expected` voxels, keeping its memory when that suffices: a table
  /// reused from frame to frame costs no fresh pages (page faults were most of the points stage on
  /// this VM). The sums do not depend on the capacity (each voxel's sum is its adds in order).
  void reset(std::size_t expected) {
    std::size_t cap = 64;
    while (cap < 2 * expected) cap <<= 1;
    if (cap > keys_.size()) {
      keys_.assign(cap, kEmpty);
      sums_.resize(cap);
    } else {
      std::fill(keys_.begin(), keys_.end(), kEmpty);
    }
    used_ = 0;
  }
  std::size_t size() const { return used_; }
  void merge(const VoxelAccumulator& o) {
    for (std::size_t i = 0; i < o.keys_.size(); ++i)
      if (o.keys_[i] != kEmpty) add(o.keys_[i], o.sums_[i]);
  }
  void add(std::uint64_t key, const VoxelSum& s) {
    const std::size_t mask = keys_.size() - 1;
    std::size_t i = slot(key, mask);
    while (keys_[i] != kEmpty && keys_[i] != key) i = (i + 1) & mask;
    if (keys_[i] == kEmpty) {  // a new voxel: its slot may hold an old frame's sum
      keys_[i] = key;
      sums_[i] = VoxelSum{};
      sums_[i].add(s);  // (as the fresh-table add: 0 + x, so -0 stays +0 as before)
      if (++used_ * 2 > keys_.size()) grow();
      return;
    }
    sums_[i].add(s);
  }
  /// Sums in key order, where keys equal above the low `tag_bits` (one voxel, several tags) merge
  /// unless their normals point opposite ways.
  std::vector<VoxelSum> sorted_merged(int tag_bits) const {
    std::vector<std::pair<std::uint64_t, std::size_t>> order;
    order.reserve(used_);
    for (std::size_t i = 0; i < keys_.size(); ++i)
      if (keys_[i] != kEmpty) order.emplace_back(keys_[i], i);
    std::sort(order.begin(), order.end());
    std::vector<VoxelSum> out;
    out.reserve(order.size());
    std::size_t group = 0;  // first output of the current voxel
    for (std::size_t k = 0; k < order.size(); ++k) {
      const VoxelSum& s = sums_[order[k].second];
      if (k == 0 || (order[k].first >> tag_bits) != (order[k - 1].first >> tag_bits)) group = out.size();
      std::size_t j = group;
      while (j < out.size() && out[j].n.dot(s.n) < 0.0) ++j;
      if (j < out.size()) out[j].add(s);
      else out.push_back(s);
    }
    return out;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~0ull;
  // The top bits of the Fibonacci product depend on every key bit (the low ones only on the low bits,
  // which left the x coordinate out of the hash).
  static std::size_t slot(std::uint64_t key, std::size_t mask) {
    const int bits = std::popcount(mask);
    return bits == 0 ? 0 : static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> (64 - bits));
  }
  void grow() {
    std::vector<std::uint64_t> k = std::move(keys_);
    std::vector<VoxelSum> s = std::move(sums_);
    keys_.assign(k.size() * 2, kEmpty);
    sums_.assign(k.size() * 2, VoxelSum{});
    const std::size_t mask = keys_.size() - 1;
    for (std::size_t j = 0; j < k.size(); ++j) {
      if (k[j] == kEmpty) continue;
      std::size_t i = slot(k[j], mask);
      while (keys_[i] != kEmpty) i = (i + 1) & mask;
      keys_[i] = k[j];
      sums_[i] = s[j];
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<VoxelSum> sums_;
  std::size_t used_ = 0;
};

}  // namespace idmp::detail
