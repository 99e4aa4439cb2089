// The packet query's helpers (issue 13, session 7): the branch-free ordering of a packet's candidate
// blocks must equal std::sort for every size (both sides of the rank/sort switch), and the per-point
// lane compare must equal the scalar compare. A wrong order would change the float summation order,
// so single and batched queries would stop being bit-identical.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "field/simd/packet_lanes.hpp"

using namespace idmp::detail;

TEST(FieldPacketOrder, RankOrderEqualsSortForEverySize) {
  std::mt19937 rng(17);
  const std::size_t sizes[] = {0, 1, 2, 7, 8, 9, 15, 16, 17, 63, 64, 65, kRankSortMax - 1, kRankSortMax,
                               kRankSortMax + 1, 400};
  for (const std::size_t n : sizes) {
    for (int round = 0; round < 5; ++round) {
      // Distinct block ids, including the extremes of the id range.
      std::vector<std::int32_t> pool;
      std::uniform_int_distribution<std::int32_t> id(0, round % 2 ? 200000 : std::numeric_limits<std::int32_t>::max() - 1);
      while (pool.size() < n) {
        const std::int32_t b = pool.empty() && round == 2 ? 0 : id(rng);
        if (std::find(pool.begin(), pool.end(), b) == pool.end()) pool.push_back(b);
      }
      std::vector<std::uint64_t> keys;
      std::vector<std::int32_t> ids;
      for (const std::int32_t b : pool) {
        keys.push_back(std::uint64_t(std::uint32_t(b)) << kPacketSize | (rng() & ((1u << kPacketSize) - 1u)));
        ids.push_back(b);
      }
      std::vector<std::uint64_t> sorted, expect = keys;
      std::sort(expect.begin(), expect.end());
      order_by_block(keys, ids, sorted);
      ASSERT_EQ(sorted, expect) << "n " << n << " round " << round;
    }
  }
}

TEST(FieldPacketOrder, LaneCompareEqualsScalarCompare) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  const float specials[] = {0.f, -0.f, std::numeric_limits<float>::infinity(), std::numeric_limits<float>::max(), 1.f};
  for (int round = 0; round < 200; ++round) {
    vpf a = splatp(0.f), b = splatp(0.f);
    for (int i = 0; i < kPacketSize; ++i) {
      a[i] = rng() % 5 == 0 ? specials[rng() % 5] : u(rng);
      b[i] = rng() % 4 == 0 ? a[i] : (rng() % 5 == 0 ? specials[rng() % 5] : u(rng));
    }
    unsigned expect = 0;
    for (int i = 0; i < kPacketSize; ++i) expect |= a[i] <= b[i] ? 1u << i : 0u;
    ASSERT_EQ(le_mask(a, b), expect) << "round " << round;
  }
}
