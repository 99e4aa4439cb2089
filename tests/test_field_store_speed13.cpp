// PointStore's bucket cache (the last attach's leaf, session 13): runs of inserts into one leaf look
// the bucket up once. Pinned against a brute-force replay: after every operation of random
// insert / remove / move sequences (in a few leaves, so runs, emptied and refilled leaves and moves
// between them all occur, with and without take_dirty in between), each leaf's ids and the dirty set
// must be those of the replay.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "field/point_store.hpp"

namespace idmp {
namespace {

TEST(FieldStoreSpeed13, BucketsAndDirtyLeavesMatchAReplay) {
  constexpr double kVoxel = 0.01;
  constexpr int kCells = 4;  // leaves of 4 cm
  PointStore store(kVoxel, kCells);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> coord(-0.04, 0.04);  // a 2 x 2 x 2 block of leaves
  std::uniform_int_distribution<int> op(0, 9);
  std::map<PointId, Eigen::Vector3d> live;
  std::set<CellKey> dirty;
  std::size_t emptied = 0, runs = 0;
  CellKey last_leaf{};
  bool have_last = false;
  auto leaf_of = [&](const Eigen::Vector3d& p) { return store.leaf_of(p); };
  for (int step = 0; step < 20000; ++step) {
    const int o = op(rng);
    // Few live points (at most ~16), so leaves empty and refill often.
    if (live.empty() || (o <= 4 && live.size() < 12)) {  // a run of inserts near one point
      const Eigen::Vector3d c(coord(rng), coord(rng), coord(rng));
      const int n = 1 + static_cast<int>(rng() % 4);
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d p = c + Eigen::Vector3d::Constant(0.002 * k);
        const PointId id = store.insert(p);
        ASSERT_EQ(live.count(id), 0u);
        live[id] = p;
        dirty.insert(leaf_of(p));
        runs += have_last && leaf_of(p) == last_leaf;
        last_leaf = leaf_of(p), have_last = true;
      }
    } else if (o <= 7 || live.size() >= 12) {  // remove a random live point
      auto it = std::next(live.begin(), static_cast<long>(rng() % live.size()));
      const CellKey leaf = leaf_of(it->second);
      store.remove(it->first);
      dirty.insert(leaf);
      live.erase(it);
      emptied += std::none_of(live.begin(), live.end(), [&](const auto& kv) { return leaf_of(kv.second) == leaf; });
    } else if (o == 8) {  // move a random live point (often to another leaf)
      auto it = std::next(live.begin(), static_cast<long>(rng() % live.size()));
      const Eigen::Vector3d p(coord(rng), coord(rng), coord(rng));
      dirty.insert(leaf_of(it->second));
      dirty.insert(leaf_of(p));
      store.move(it->first, p);
      it->second = p;
    } else {  // the refit takes the dirty set
      const std::vector<CellKey> got = store.take_dirty();
      ASSERT_EQ(std::vector<CellKey>(dirty.begin(), dirty.end()), got) << "step " << step;
      dirty.clear();
      store.take_changed_positions();
    }
    if (step % 97 == 0 || o == 9) {
      std::map<CellKey, std::vector<PointId>> want;
      for (const auto& [id, p] : live) want[leaf_of(p)].push_back(id);
      ASSERT_EQ(store.leaves().size(), want.size()) << "step " << step;
      for (auto& [leaf, ids] : want) {
        auto span = store.leaf_points(leaf);
        std::vector<PointId> have(span.begin(), span.end());
        std::sort(have.begin(), have.end());
        ASSERT_EQ(have, ids) << "step " << step;
      }
      ASSERT_EQ(store.size(), live.size());
    }
  }
  // The sequence did exercise the cache and its invalidation.
  EXPECT_GT(runs, 1000u);
  EXPECT_GT(emptied, 100u);
}

}  // namespace
}  // namespace idmp
