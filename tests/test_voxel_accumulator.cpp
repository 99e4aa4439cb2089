// detail::VoxelAccumulator (open addressing, slots holding only the dense index) against a
// std::unordered_map of the same adds: the same voxels in first-add order and the same sums bit for bit,
// through growth and resets of a reused table, keys at the ends of the range included.
// detail::merge_sorted (the back-projection's merge of its per-band voxel tables, a k-way merge of the
// tables' sorted runs in parallel chunks) against a plain reference: every entry (key, table) in one
// sorted array, summed per key in table order, then merged per voxel (key above the tag bits) unless
// the normals point opposite ways. Random tables whose voxels recur across tables and tags, with random
// sums (so a different summation order changes bits); outputs compared bit for bit. Also: one table,
// empty tables, every entry in a handful of voxels (chunk splits may not cut a voxel), scratch reuse.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <unordered_map>
#include <vector>

#include "mapping/voxel_accumulator.hpp"

using namespace idmp;
using detail::VoxelAccumulator;
using detail::VoxelSum;

namespace {
constexpr int kTagBits = 4;

struct Made {
  std::vector<VoxelAccumulator> tables;
};

// T tables; each gets `adds` additions drawn from `voxels` voxels x `tags` tags, in random order.
Made make_tables(std::size_t T, std::size_t adds, std::uint64_t voxels, unsigned tags, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<std::uint64_t> pick(0, voxels - 1);
  std::uniform_int_distribution<unsigned> tag(0, tags - 1);
  Made m;
  m.tables.resize(T);
  for (std::size_t t = 0; t < T; ++t) {
    m.tables[t].reset(16);
    // Some tables stay empty.
    const std::size_t n = (t % 5 == 3) ? 0 : adds;
    for (std::size_t i = 0; i < n; ++i) {
      // Spread voxel ids over the key range (a Morton-like key: big gaps between voxels).
      const std::uint64_t v = pick(rng) * 0x9E3779B1ull % (1ull << 40);
      const unsigned g = tag(rng);
      VoxelSum s;
      // Normals of tag 0 point up, odd tags mostly down: some voxels hold opposite faces.
      const double nz = (g % 2 == 0 ? 1.0 : -1.0) + 0.3 * u(rng);
      s.add(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3.7, Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), nz));
      m.tables[t].add(v << kTagBits | g, s);
    }
  }
  return m;
}

void reference(const std::vector<VoxelAccumulator>& tables, Eigen::Matrix3Xd& P, Eigen::Matrix3Xd& N) {
  struct E {
    std::uint64_t key;
    std::size_t table, index;
  };
  std::vector<E> all;
  for (std::size_t t = 0; t < tables.size(); ++t)
    for (std::size_t i = 0; i < tables[t].size(); ++i) all.push_back({tables[t].keys()[i], t, i});
  std::sort(all.begin(), all.end(), [](const E& a, const E& b) { return a.key != b.key ? a.key < b.key : a.table < b.table; });
  std::vector<VoxelSum> out;
  std::vector<VoxelSum> groups;
  auto flush = [&] {
    out.insert(out.end(), groups.begin(), groups.end());
    groups.clear();
  };
  std::uint64_t prev_voxel = 0;
  for (std::size_t k = 0; k < all.size();) {
    const std::uint64_t key = all[k].key;
    VoxelSum s;
    for (; k < all.size() && all[k].key == key; ++k) s.add(tables[all[k].table].sums()[all[k].index]);
    if (!groups.empty() && prev_voxel != (key >> kTagBits)) flush();  // a new voxel: the last one is done
    prev_voxel = key >> kTagBits;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const VoxelSum& g) { return g.n.dot(s.n) >= 0.0; });
    if (it != groups.end()) it->add(s);
    else groups.push_back(s);
  }
  flush();
  P.resize(3, static_cast<Eigen::Index>(out.size()));
  N.resize(3, static_cast<Eigen::Index>(out.size()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    P.col(static_cast<Eigen::Index>(i)) = out[i].centroid();
    N.col(static_cast<Eigen::Index>(i)) = out[i].normal();
  }
}

bool bit_equal(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  return a.cols() == b.cols() && std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

void expect_same(const Made& m, detail::MergeScratch& scratch) {
  Eigen::Matrix3Xd want_p, want_n, got_p, got_n;
  reference(m.tables, want_p, want_n);
  detail::merge_sorted(std::span<const VoxelAccumulator>(m.tables.data(), m.tables.size()), kTagBits, scratch, got_p, got_n);
  ASSERT_EQ(got_p.cols(), want_p.cols());
  EXPECT_TRUE(bit_equal(got_p, want_p));
  EXPECT_TRUE(bit_equal(got_n, want_n));
}
}  // namespace

TEST(MergeSorted, MatchesPlainReferenceOverTableCountsAndSizes) {
  detail::MergeScratch scratch;  // reused across calls of different sizes, as from frame to frame
  unsigned seed = 11;
  for (std::size_t T : {1u, 2u, 3u, 8u, 16u, 24u})
    for (std::size_t adds : {1u, 40u, 3000u})
      for (std::uint64_t voxels : {std::uint64_t(7), std::uint64_t(500), std::uint64_t(100000)}) {
        SCOPED_TRACE(testing::Message() << T << " tables, " << adds << " adds, " << voxels << " voxels");
        expect_same(make_tables(T, adds, voxels, 3, ++seed), scratch);
      }
}

TEST(MergeSorted, FewVoxelsManyTagsAreNeverCutByChunks) {
  // Every entry in 3 voxels with 16 tags each, over 16 tables: the sample's split keys all fall on these
  // voxels, so several chunks are empty and each voxel must stay whole in one chunk.
  detail::MergeScratch scratch;
  const Made m = make_tables(16, 2000, 3, 16, 5);
  expect_same(m, scratch);
  Eigen::Matrix3Xd p, n;
  detail::merge_sorted(std::span<const VoxelAccumulator>(m.tables.data(), m.tables.size()), kTagBits, scratch, p, n);
  EXPECT_LE(p.cols(), 6);  // at most two orientations per voxel survive
  EXPECT_GE(p.cols(), 3);
}

TEST(MergeSorted, NoEntries) {
  detail::MergeScratch scratch;
  std::vector<VoxelAccumulator> tables(4);
  Eigen::Matrix3Xd p, n;
  detail::merge_sorted(std::span<const VoxelAccumulator>(tables.data(), tables.size()), kTagBits, scratch, p, n);
  EXPECT_EQ(p.cols(), 0);
  EXPECT_EQ(n.cols(), 0);
}

TEST(VoxelAccumulator, MatchesUnorderedMapThroughGrowthAndReuse) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  VoxelAccumulator acc;
  for (std::size_t voxels : {std::size_t(1), std::size_t(50), std::size_t(5000), std::size_t(300)}) {
    SCOPED_TRACE(testing::Message() << voxels << " voxels");
    acc.reset(voxels / 8);  // too small: the table must grow (and is reused from the last round)
    std::uniform_int_distribution<std::size_t> pick(0, voxels - 1);
    std::vector<std::uint64_t> pool(voxels);
    for (std::size_t i = 0; i < voxels; ++i) pool[i] = rng();
    pool[0] = ~0ull;  // the ends of the key range are voxels like any other
    if (voxels > 1) pool[1] = 0;
    std::unordered_map<std::uint64_t, VoxelSum> want;
    std::vector<std::uint64_t> first_order;
    for (std::size_t k = 0; k < 6 * voxels; ++k) {
      const std::uint64_t key = pool[pick(rng)];
      VoxelSum s;
      s.add(Eigen::Vector3d(u(rng), u(rng), u(rng)), Eigen::Vector3d(u(rng), u(rng), u(rng)));
      acc.add(key, s);
      auto [it, fresh] = want.try_emplace(key);
      if (fresh) first_order.push_back(key);
      it->second.add(s);
    }
    ASSERT_EQ(acc.size(), want.size());
    for (std::size_t i = 0; i < acc.size(); ++i) {
      ASSERT_EQ(acc.keys()[i], first_order[i]);
      const VoxelSum& a = acc.sums()[i];
      const VoxelSum& b = want.at(first_order[i]);
      EXPECT_EQ(std::memcmp(a.p.data(), b.p.data(), sizeof(double) * 3), 0);
      EXPECT_EQ(std::memcmp(a.n.data(), b.n.data(), sizeof(double) * 3), 0);
      EXPECT_EQ(a.w, b.w);
    }
  }
}
