#pragma once
// Open-addressing table voxel key -> running sums of positions and normals; far cheaper than
// std::unordered_map for ~1e5 inserts per frame, which is the hot spot of back-projection.
#include <Eigen/Core>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <utility>
#include <vector>

#include "voxel_normal.hpp"

namespace idmp::detail {

/// The sums live densely in first-add order; the hash slots hold only the dense index (4 bytes per slot;
/// the key is read from the dense keys), so the tables, kept from frame to frame, take little memory
/// beyond the sums (RESULTS 44: the slots held the key too, 12 bytes per slot).
class VoxelAccumulator {
 public:
  explicit VoxelAccumulator(std::size_t expected = 0) { reset(expected); }
  /// Empties the table for about `expected` voxels, keeping its memory when that suffices: a table
  /// reused from frame to frame costs no fresh pages (page faults were most of the points stage on
  /// this VM). The sums do not depend on the capacity (each voxel's sum is its adds in order).
  void reset(std::size_t expected) {
    std::size_t cap = 64;
    while (cap < 2 * expected) cap <<= 1;
    if (cap > index_.size()) {
      index_.assign(cap, kEmpty);
      shift_ = 64 - std::countr_zero(cap);
    } else {
      std::fill(index_.begin(), index_.end(), kEmpty);
    }
    dense_keys_.clear();
    sums_.clear();
  }
  std::size_t size() const { return sums_.size(); }
  void add(std::uint64_t key, const VoxelSum& s) {
    const std::size_t mask = index_.size() - 1;
    std::size_t i = slot(key);
    while (index_[i] != kEmpty && dense_keys_[index_[i]] != key) i = (i + 1) & mask;
    if (index_[i] == kEmpty) insert_at(i, key, s);
    else sums_[index_[i]].add(s);
  }
  /// The voxels in first-add order.
  std::span<const std::uint64_t> keys() const { return dense_keys_; }
  std::span<const VoxelSum> sums() const { return sums_; }

 private:
  static constexpr std::uint32_t kEmpty = ~0u;
  // The top bits of the Fibonacci product depend on every key bit (the low ones only on the low bits,
  // which left the x coordinate out of the hash). shift_ = 64 - log2(capacity), kept with the table:
  // std::popcount per add is a library call on the baseline x86-64 target.
  // A new voxel: out of line, so that the common path (an existing voxel) inlines into the caller.
  [[gnu::noinline]] void insert_at(std::size_t i, std::uint64_t key, const VoxelSum& s) {
    index_[i] = static_cast<std::uint32_t>(sums_.size());
    dense_keys_.push_back(key);
    sums_.emplace_back().add(s);  // 0 + x, as every sum starts
    if (sums_.size() * 2 > index_.size()) grow();
  }
  std::size_t slot(std::uint64_t key) const { return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_); }
  void grow() {  // only the slots move: the dense sums stay where they are
    index_.assign(index_.size() * 2, kEmpty);
    shift_ = 64 - std::countr_zero(index_.size());
    const std::size_t mask = index_.size() - 1;
    for (std::size_t j = 0; j < dense_keys_.size(); ++j) {
      std::size_t i = slot(dense_keys_[j]);
      while (index_[i] != kEmpty) i = (i + 1) & mask;
      index_[i] = static_cast<std::uint32_t>(j);
    }
  }
  std::vector<std::uint32_t> index_;  // per slot: the voxel's position in the dense arrays, kEmpty if none
  int shift_ = 64;
  std::vector<std::uint64_t> dense_keys_;
  std::vector<VoxelSum> sums_;
};

/// Scratch of merge_sorted, kept by the caller from frame to frame.
struct MergeScratch {
  std::vector<std::uint32_t> perm;     // per table, its voxels' dense indices in key order (4 bytes per voxel)
  std::vector<std::uint64_t> sample;   // every kSampleStep-th sorted key of each table: the chunk splits
  std::vector<std::size_t> bounds;     // (chunks + 1) x tables: where each chunk starts in each table's perm
  std::vector<std::size_t> chunk_count;
  NormalHood hood;  // per output column: its voxel and what the neighbourhood fit needs (voxel_normal.hpp)
};

/// Merges the tables (in table order: a voxel's sum is 0 + table 0's + table 1's + ..., so it does not
/// depend on how the work was split into threads) and writes the merged voxels' centroids and normals
/// (VoxelSum::centroid, normal) in key order into points_W and normals_W, where keys equal above the
/// low `tag_bits` (one voxel, several tags) merge unless their normals point opposite ways. Each
/// table's voxels are sorted by key in parallel (a permutation of its dense indices), then the voxels
/// are merged in parallel chunks, each a k-way merge of the tables' sorted runs over a range of voxel
/// keys: the visiting order is that of one sort of (key, table), the entries being unique. A chunk
/// writes its voxels straight into the output, from the column of its first entry (a chunk has at most
/// one voxel per entry); the chunks then close up in order. (The merged (key, table, index) array and
/// its merge buffer held 32 bytes per entry from frame to frame, 2.6 MB at 2 cm: RESULTS 44.)
/// axis_bits > 0: the keys above the tag bits are voxel coordinates of axis_bits each (VoxelKeyFrame, voxels
/// of voxel_m; the sums' moments about each voxel's centre), and
/// the normals are refined by the fit of each voxel's neighbourhood (voxel_normal.hpp refine_normals), or,
/// given `lazy`, left the mean pixel normals, with what the fit needs in *lazy (voxel_normal.hpp hood_normal).
inline void merge_sorted(std::span<const VoxelAccumulator> tables, int tag_bits, MergeScratch& m,
                         Eigen::Matrix3Xd& points_W, Eigen::Matrix3Xd& normals_W, int axis_bits = 0,
                         double voxel_m = 0.0, NormalHood* lazy = nullptr) {
  NormalHood& h = lazy ? *lazy : m.hood;
  h.axis_bits = axis_bits, h.voxel_m = voxel_m;
  const std::size_t T = tables.size();
  std::vector<std::size_t> off(T + 1, 0);
  for (std::size_t t = 0; t < T; ++t) off[t + 1] = off[t] + tables[t].size();
  m.perm.resize(off.back());
  tbb::parallel_for(std::size_t(0), T, [&](std::size_t t) {
    const std::uint64_t* keys = tables[t].keys().data();
    std::uint32_t* p = m.perm.data() + off[t];
    const std::size_t n = tables[t].size();
    for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint32_t>(i);
    std::sort(p, p + n, [keys](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });  // keys unique
  });
  auto key_at = [&](std::size_t t, std::size_t i) { return tables[t].keys()[m.perm[off[t] + i]]; };
  // Chunks of about equal size, split at voxel keys (above the tag bits) drawn from a sample of every
  // table's sorted keys, so that a voxel never straddles two chunks.
  constexpr std::size_t kChunks = 8, kSampleStep = 32;
  m.sample.clear();
  for (std::size_t t = 0; t < T; ++t)
    for (std::size_t i = 0; i < tables[t].size(); i += kSampleStep) m.sample.push_back(key_at(t, i) >> tag_bits);
  std::sort(m.sample.begin(), m.sample.end());
  m.bounds.assign((kChunks + 1) * T, 0);
  for (std::size_t t = 0; t < T; ++t) m.bounds[kChunks * T + t] = tables[t].size();
  for (std::size_t c = 1; c < kChunks && !m.sample.empty(); ++c) {
    const std::uint64_t v = m.sample[m.sample.size() * c / kChunks];
    for (std::size_t t = 0; t < T; ++t) {
      const std::uint32_t* p = m.perm.data() + off[t];
      const std::uint64_t* keys = tables[t].keys().data();
      m.bounds[c * T + t] = static_cast<std::size_t>(
          std::lower_bound(p, p + tables[t].size(), v, [&](std::uint32_t i, std::uint64_t x) { return (keys[i] >> tag_bits) < x; }) - p);
    }
  }
  m.chunk_count.assign(kChunks, 0);
  points_W.resize(3, static_cast<Eigen::Index>(off.back()));
  normals_W.resize(3, static_cast<Eigen::Index>(off.back()));
  h.shapes.resize(axis_bits > 0 ? off.back() : 0);
  h.codes.resize(off.back());
  auto chunk_first = [&](std::size_t c) {
    std::size_t at = 0;
    for (std::size_t t = 0; t < T; ++t) at += m.bounds[c * T + t];
    return at;
  };
  tbb::parallel_for(std::size_t(0), kChunks, [&](std::size_t c) {
    Eigen::Index at = static_cast<Eigen::Index>(chunk_first(c));
    // The current voxel's outputs (one per orientation: a handful at most), written when it ends.
    VoxelSum group[8];
    std::vector<VoxelSum> more;  // beyond 8 orientations in one voxel (not seen in practice)
    std::size_t ng = 0;
    std::uint64_t prev = 0;  // the key of the voxel in group
    auto flush = [&] {
      for (std::size_t j = 0; j < ng; ++j, ++at) {
        const VoxelSum& g = j < 8 ? group[j] : more[j - 8];
        points_W.col(at) = g.centroid();
        normals_W.col(at) = axis_bits > 0 ? g.mean_normal() : g.normal();  // (refined below)
        if (axis_bits > 0) h.shapes[static_cast<std::size_t>(at)] = VoxelShape::of(g);
        h.codes[static_cast<std::size_t>(at)] = prev >> tag_bits;
      }
      ng = 0, more.clear();
    };
    // Each table's next entry in this chunk (a pointer into its sorted run) and its key; kDone once the
    // run is used up (a real key may equal kDone too: the pointers decide). The smallest head is a
    // branch-free minimum (the branchy scan over the tables mispredicted at every step: ~15% of the
    // points stage at 2 cm).
    constexpr std::uint64_t kDone = ~std::uint64_t{0};
    std::vector<const std::uint32_t*> at_t(T), end_t(T);
    std::vector<std::uint64_t> head(T);
    for (std::size_t t = 0; t < T; ++t) {
      at_t[t] = m.perm.data() + off[t] + m.bounds[c * T + t];
      end_t[t] = m.perm.data() + off[t] + m.bounds[(c + 1) * T + t];
      head[t] = at_t[t] < end_t[t] ? tables[t].keys()[*at_t[t]] : kDone;
    }
    bool first = true;
    for (;;) {
      std::uint64_t key = head[0];
      for (std::size_t t = 1; t < T; ++t) key = std::min(key, head[t]);
      if (key == kDone) {
        bool live = false;
        for (std::size_t t = 0; t < T; ++t) live |= at_t[t] < end_t[t];
        if (!live) break;
      }
      VoxelSum s;
      for (std::size_t t = 0; t < T; ++t)  // equal keys in table order
        if (head[t] == key && at_t[t] < end_t[t]) {
          s.add(tables[t].sums()[*at_t[t]]);
          head[t] = ++at_t[t] < end_t[t] ? tables[t].keys()[*at_t[t]] : kDone;
        }
      if (first || (key >> tag_bits) != (prev >> tag_bits)) flush();
      prev = key, first = false;
      std::size_t j = 0;
      while (j < ng && (j < 8 ? group[j] : more[j - 8]).n.dot(s.n) < 0.0) ++j;
      if (j < ng) (j < 8 ? group[j] : more[j - 8]).add(s);
      else if (ng < 8) group[ng++] = s;
      else more.push_back(s), ++ng;
    }
    flush();
    m.chunk_count[c] = static_cast<std::size_t>(at) - chunk_first(c);
  });
  // Close up: chunk c's voxels move left to just after chunk c - 1's (columns are 3 doubles).
  Eigen::Index n = 0;
  for (std::size_t c = 0; c < kChunks; ++c) {
    const auto from = static_cast<Eigen::Index>(chunk_first(c)), len = static_cast<Eigen::Index>(m.chunk_count[c]);
    if (from != n && len > 0) {
      std::memmove(points_W.col(n).data(), points_W.col(from).data(), sizeof(double) * 3 * static_cast<std::size_t>(len));
      std::memmove(normals_W.col(n).data(), normals_W.col(from).data(), sizeof(double) * 3 * static_cast<std::size_t>(len));
      if (axis_bits > 0) std::copy_n(h.shapes.begin() + from, len, h.shapes.begin() + n);
      std::copy_n(h.codes.begin() + from, len, h.codes.begin() + n);
    }
    n += len;
  }
  points_W.conservativeResize(3, n);
  normals_W.conservativeResize(3, n);
  if (axis_bits > 0) h.shapes.resize(static_cast<std::size_t>(n));
  h.codes.resize(static_cast<std::size_t>(n));
  if (!lazy && axis_bits > 0 && n > 0 && normals_W.cwiseAbs().maxCoeff() > 0.0)  // (the coverage fill's voxels have none)
    refine_normals(normals_W, h, [](std::size_t N, auto&& body) {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N, 1024), [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
    });
}

}  // namespace idmp::detail
