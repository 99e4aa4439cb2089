#pragma once
// The update's sampled voxels for the coverage fill (coverage_fill.cpp), asked once per pixel off the
// stride lattice: a bitmap over their bounding box in the key frame's voxel coordinates, so that the
// question is a few integer operations and one load without a branch (a hash probe per run of equal
// voxels, and the branch on the run's end, were most of the fill: perf/RESULTS.md section 68). Each
// 64-bit word holds a 4 x 4 x 4 brick of voxels, so that the few voxels a run of neighbouring pixels
// hits mostly share one word. A box beyond max_bits (cameras far apart, long ranges) falls back to an
// open-addressing set. Eigen-free: coverage_fill_kernel.cpp reads the same layout.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace idmp::detail {

class SampledVoxels {
 public:
  static constexpr int kAxisBits = 20;  // VoxelKeyFrame::kAxisBits (checked in coverage_fill.cpp)
  static constexpr std::uint32_t kAxisMask = (1u << kAxisBits) - 1;

  static std::uint64_t pack(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    return std::uint64_t{x} << (2 * kAxisBits) | std::uint64_t{y} << kAxisBits | z;
  }

  /// keys: packed voxel coordinates (pack), kAxisBits per axis.
  void build(const std::vector<std::uint64_t>& keys, std::size_t max_bits) {
    std::uint32_t lo[3] = {kAxisMask, kAxisMask, kAxisMask}, hi[3] = {0, 0, 0};
    for (std::uint64_t k : keys)
      for (int a = 0; a < 3; ++a) {
        const auto c = static_cast<std::uint32_t>(k >> (kAxisBits * (2 - a)) & kAxisMask);
        lo[a] = c < lo[a] ? c : lo[a], hi[a] = c > hi[a] ? c : hi[a];
      }
    std::size_t bricks = 1;
    for (int a = 0; a < 3; ++a) {
      lo_[a] = keys.empty() ? 0 : lo[a];
      n_[a] = keys.empty() ? 0 : hi[a] - lo[a] + 1;
      nb_[a] = (n_[a] + 3) / 4;
      bricks *= keys.empty() ? 1 : nb_[a];
    }
    // Two spare words past the box: one all set (the answer for a pixel to skip), one clear (for a voxel
    // off the box). Word indices fit an int32.
    dense_ = bricks * 64 <= max_bits && bricks < (std::size_t{1} << 31) - 2;
    if (dense_) {
      set_word_ = static_cast<std::uint32_t>(bricks), clear_word_ = set_word_ + 1;
      words_.assign(bricks + 2, 0);
      words_[set_word_] = ~std::uint64_t{0};
      for (std::uint64_t k : keys) {
        const Bit b = bit_of(static_cast<std::uint32_t>(k >> (2 * kAxisBits)), static_cast<std::uint32_t>(k >> kAxisBits & kAxisMask),
                             static_cast<std::uint32_t>(k & kAxisMask));
        words_[b.word] |= std::uint64_t{1} << b.bit;
      }
    } else {
      std::size_t cap = 64;
      while (cap < 2 * keys.size()) cap <<= 1;
      slots_.assign(cap, kEmpty);
      shift_ = 64 - std::countr_zero(cap);
      for (std::uint64_t k : keys) {
        std::size_t i = slot(k);
        while (slots_[i] != kEmpty && slots_[i] != k) i = (i + 1) & (cap - 1);
        slots_[i] = k;
      }
    }
  }
  bool dense() const { return dense_; }

  /// Dense only: the word and bit of voxel (x, y, z) (the clear word off the box; unsigned arithmetic:
  /// off the box the differences wrap to >= n). Word (bx nb1 + by) nb2 + bz of the bricks b = d / 4,
  /// bit 16 (dx % 4) + 4 (dy % 4) + dz % 4.
  struct Bit {
    std::uint32_t word, bit;
  };
  Bit bit_of(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
    const std::uint32_t dx = x - lo_[0], dy = y - lo_[1], dz = z - lo_[2];
    const bool in = (dx < n_[0]) & (dy < n_[1]) & (dz < n_[2]);
    const std::uint32_t w = (dx >> 2) * (nb_[1] * nb_[2]) + (dy >> 2) * nb_[2] + (dz >> 2);
    return {in ? w : clear_word_, (dx & 3) << 4 | (dy & 3) << 2 | (dz & 3)};
  }
  bool test(Bit b) const { return (words_[b.word] >> b.bit & 1) != 0; }
  /// Either representation.
  bool contains(std::uint32_t x, std::uint32_t y, std::uint32_t z) const {
    return dense_ ? test(bit_of(x, y, z)) : contains(pack(x, y, z));
  }
  /// The hash set only; k packed.
  bool contains(std::uint64_t k) const {
    for (std::size_t i = slot(k);; i = (i + 1) & (slots_.size() - 1)) {
      if (slots_[i] == k) return true;
      if (slots_[i] == kEmpty) return false;
    }
  }
  // The layout, for the kernel.
  const std::uint64_t* words() const { return words_.data(); }
  std::uint32_t lo(int axis) const { return lo_[axis]; }  ///< the box's first voxel, extent and bricks per axis
  std::uint32_t n(int axis) const { return n_[axis]; }
  std::uint32_t bricks(int axis) const { return nb_[axis]; }
  std::uint32_t set_word() const { return set_word_; }
  std::uint32_t clear_word() const { return clear_word_; }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // no voxel key: the axes hold 60 bits
  std::size_t slot(std::uint64_t k) const { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift_); }
  std::uint32_t lo_[3] = {0, 0, 0}, n_[3] = {0, 0, 0}, nb_[3] = {0, 0, 0}, set_word_ = 0, clear_word_ = 1;
  bool dense_ = true;
  std::vector<std::uint64_t> words_;
  std::vector<std::uint64_t> slots_;
  int shift_ = 58;
};

}  // namespace idmp::detail
