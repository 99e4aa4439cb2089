#pragma once
// Packet-wide vectors for field_packet.cpp: one float lane per packet point (kPacketSize = 16 is one
// AVX-512 register; without AVX-512 GCC splits it into AVX/SSE halves), and the ordering of a packet's
// candidate blocks.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "field/snapshot_index.hpp"
#include "vec8.hpp"

namespace idmp::detail {

static_assert(kPacketSize == 8 || kPacketSize == 16, "one vpf lane per packet point");
using vpf = float __attribute__((vector_size(4 * kPacketSize)));
inline vpf splatp(float a) { return vpf{} + a; }
inline vpf maxp(vpf a, vpf b) { return a > b ? a : b; }

/// Bit i set where a[i] <= b[i] (a template, so that only the branch for the packet width compiles).
template <class V>
unsigned le_mask(V a, V b) {
  if constexpr (sizeof(V) == 32) {
    return mask8(a <= b);
  } else {
#ifdef __AVX512F__
    __m512 va, vb;
    std::memcpy(&va, &a, sizeof va), std::memcpy(&vb, &b, sizeof vb);
    return _mm512_cmp_ps_mask(va, vb, _CMP_LE_OQ);
#else
    const auto m = a <= b;
    return mask8(__builtin_shufflevector(m, m, 0, 1, 2, 3, 4, 5, 6, 7)) |
           mask8(__builtin_shufflevector(m, m, 8, 9, 10, 11, 12, 13, 14, 15)) << 8;
#endif
  }
}

/// Up to this many candidates are ordered by rank counting (quadratic, branch-free), more by std::sort.
inline constexpr std::size_t kRankSortMax = 160;

/// sorted = keys in ascending order, where keys[c] starts with the (distinct) block ids[c] in its high
/// bits. A key's rank is the number of smaller blocks, counted eight at a time with vector compares
/// and no branches: std::sort's mispredicted compares were ~8 % of a 3190-point batch. ids is padded.
inline void order_by_block(const std::vector<std::uint64_t>& keys, std::vector<std::int32_t>& ids,
                           std::vector<std::uint64_t>& sorted) {
  constexpr std::size_t kW = 8;
  const std::size_t nk = keys.size();
  sorted.resize(nk);
  if (nk > kRankSortMax) {
    std::copy(keys.begin(), keys.end(), sorted.begin());
    std::sort(sorted.begin(), sorted.end());
    return;
  }
  ids.resize((nk + kW - 1) / kW * kW, std::numeric_limits<std::int32_t>::max());
  for (std::size_t c = 0; c < nk; ++c) {
    const std::int32_t b = ids[c];
    int rank = 0;
    for (std::size_t j = 0; j < ids.size(); j += kW) rank += __builtin_popcount(mask8(load8i(ids.data() + j) < b));
    sorted[static_cast<std::size_t>(rank)] = keys[c];
  }
}

}  // namespace idmp::detail
