// The compact layouts of RESULTS section 40 against plain references on random data (fixed seeds):
// the chunked PointStore gives the same ids, positions, normals and leaf buckets as a vector model of
// the old one; the open-addressing SurfaceIndex answers find / claim / move / release exactly as the
// std::unordered_map version it replaced; the snapshot index's lazily laid-out normals are the leaf
// models' normals of the points each lane holds, also when its arrays are recycled.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <unordered_map>
#include <vector>

#include "field/field_access.hpp"
#include "field/field_memory.hpp"
#include "field/point_store.hpp"
#include "field/snapshot_index.hpp"
#include "surface_index.hpp"

using namespace idmp;

namespace {
// The old PointStore's id rule: reuse the last freed id, else the next fresh one.
struct StoreModel {
  std::map<PointId, std::pair<Eigen::Vector3d, Eigen::Vector3f>> live;
  std::vector<PointId> free;
  PointId next = 0;
  PointId insert(const Eigen::Vector3d& p, const Eigen::Vector3f& n) {
    PointId id = next;
    if (!free.empty()) id = free.back(), free.pop_back();
    else ++next;
    live[id] = {p, n};
    return id;
  }
};

void expect_same_store(const PointStore& s, const StoreModel& m) {
  ASSERT_EQ(s.size(), m.live.size());
  std::vector<PointId> want;
  for (const auto& [id, pn] : m.live) {
    want.push_back(id);
    ASSERT_TRUE(s.alive(id)) << id;
    EXPECT_EQ(s.position(id), pn.first) << id;
    EXPECT_EQ(s.normal(id), pn.second) << id;
  }
  EXPECT_EQ(s.ids(), want);
  for (const PointId id : m.free) EXPECT_FALSE(s.alive(id)) << id;
  // Every live point sits in exactly its leaf's bucket.
  std::map<CellKey, std::set<PointId>> buckets;
  for (const auto& [id, pn] : m.live) buckets[s.leaf_of(pn.first)].insert(id);
  EXPECT_EQ(s.leaves().size(), buckets.size());
  for (const auto& [leaf, ids] : buckets) {
    const auto got = s.leaf_points(leaf);
    EXPECT_EQ(std::set<PointId>(got.begin(), got.end()), ids);
    EXPECT_EQ(got.size(), ids.size());
  }
}
}  // namespace

TEST(MemoryCompact, ChunkedPointStoreMatchesModel) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PointStore s(0.02, 8);
  StoreModel m;
  // 12k inserts span six 2048-slot chunks; removals and moves in between exercise id reuse.
  for (int round = 0; round < 6; ++round) {
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      const Eigen::Vector3f n = Eigen::Vector3f(float(u(rng)), float(u(rng)), float(u(rng))).normalized();
      ASSERT_EQ(s.insert(p, n), m.insert(p, n));
    }
    std::vector<PointId> ids;
    for (const auto& [id, pn] : m.live) ids.push_back(id);
    std::shuffle(ids.begin(), ids.end(), rng);
    for (std::size_t i = 0; i < 300; ++i) {
      s.remove(ids[i]);
      m.live.erase(ids[i]);
      m.free.push_back(ids[i]);
    }
    for (std::size_t i = 300; i < 800; ++i) {
      const Eigen::Vector3d p = m.live[ids[i]].first + Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.1;
      s.move(ids[i], p);
      m.live[ids[i]].first = p;
    }
    expect_same_store(s, m);
  }
  EXPECT_GT(m.next, PointId(4 * 2048));
  EXPECT_THROW(s.remove(m.free.empty() ? m.next : m.free.front()), InvalidInput);
}

namespace {
// The std::unordered_map SurfaceIndex this library used before (same rules, node-based table).
class ReferenceSurfaceIndex {
 public:
  static constexpr PointId kNone = ~PointId(0);
  explicit ReferenceSurfaceIndex(double voxel_m) : inv_(1.0 / voxel_m) {}
  template <class N>
  PointId find(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const N& normals) const {
    const auto it = voxels_.find(key(p));
    if (it == voxels_.end()) return kNone;
    for (PointId id : it->second)
      if (id != kNone && agrees(normals(id), n)) return id;
    return kNone;
  }
  template <class N>
  bool claim(PointId id, const Eigen::Vector3d& p, const Eigen::Vector3d& n, const N& normals) {
    if (find(p, n, normals) != kNone) return false;
    auto& s = voxels_.try_emplace(key(p), std::array<PointId, 2>{kNone, kNone}).first->second;
    PointId* free = s[0] == kNone ? &s[0] : s[1] == kNone ? &s[1] : nullptr;
    if (!free) return false;
    *free = id;
    owned_[id] = key(p);
    return true;
  }
  template <class N>
  void move(PointId id, const Eigen::Vector3d& p, const Eigen::Vector3d& n, const N& normals) {
    const CellKey k = key(p);
    const auto o = owned_.find(id);
    if (o != owned_.end() && o->second == k) return;
    const auto it = voxels_.find(k);
    const bool room = it == voxels_.end() || (find(p, n, normals) == kNone && (it->second[0] == kNone || it->second[1] == kNone));
    if (!room && o != owned_.end()) return;
    release(id);
    claim(id, p, n, normals);
  }
  void release(PointId id) {
    const auto o = owned_.find(id);
    if (o == owned_.end()) return;
    const auto it = voxels_.find(o->second);
    owned_.erase(o);
    for (PointId& x : it->second)
      if (x == id) x = kNone;
    if (it->second[0] == kNone && it->second[1] == kNone) voxels_.erase(it);
  }
  std::size_t voxels() const { return voxels_.size(); }

 private:
  static bool agrees(const Eigen::Vector3f& a, const Eigen::Vector3d& b) {
    return a.squaredNorm() < 0.25f || b.squaredNorm() < 0.25 || a.cast<double>().dot(b) > -0.7;
  }
  CellKey key(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d c = (p * inv_).array().floor();
    return {static_cast<std::int32_t>(c.x()), static_cast<std::int32_t>(c.y()), static_cast<std::int32_t>(c.z())};
  }
  double inv_;
  std::unordered_map<CellKey, std::array<PointId, 2>, CellKeyHash> voxels_;
  std::unordered_map<PointId, CellKey> owned_;
};
}  // namespace

TEST(MemoryCompact, FlatSurfaceIndexMatchesNodeTable) {
  std::mt19937 rng(11);
  // A small box of 0.05 m voxels, so that voxels fill, empty and refill, and probe runs collide.
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::vector<Eigen::Vector3f> normal;
  auto normal_of = [&](PointId id) -> const Eigen::Vector3f& { return normal[id]; };
  detail::SurfaceIndex got(0.05);
  ReferenceSurfaceIndex want(0.05);
  std::vector<PointId> ids;
  int claims = 0, moves = 0, releases = 0;
  for (int step = 0; step < 60000; ++step) {
    const int op = static_cast<int>(rng() % 10);
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const Eigen::Vector3d n = (rng() % 2 ? 1.0 : -1.0) * Eigen::Vector3d::UnitZ();
    if (op < 5 || ids.empty()) {
      const auto id = static_cast<PointId>(normal.size());
      normal.push_back(n.cast<float>());
      const bool a = got.claim(id, p, n, normal_of), b = want.claim(id, p, n, normal_of);
      ASSERT_EQ(a, b) << step;
      ids.push_back(id), ++claims;
    } else if (op < 8) {
      const PointId id = ids[rng() % ids.size()];
      got.move(id, p, normal[id].cast<double>(), normal_of), want.move(id, p, normal[id].cast<double>(), normal_of);
      ++moves;
    } else {
      const std::size_t i = rng() % ids.size();
      got.release(ids[i]), want.release(ids[i]);
      ids[i] = ids.back(), ids.pop_back(), ++releases;
    }
    ASSERT_EQ(got.voxels(), want.voxels()) << step;
    if (step % 97 == 0)
      for (int q = 0; q < 50; ++q) {
        const Eigen::Vector3d x(u(rng), u(rng), u(rng));
        ASSERT_EQ(got.find(x, n, normal_of), want.find(x, n, normal_of)) << step;
      }
  }
  EXPECT_GT(want.voxels(), 1000u);  // the table grew through several rehashes
  EXPECT_GT(releases, 5000);
  EXPECT_GT(moves, 10000);
  EXPECT_GT(claims, 20000);
}

namespace {
std::shared_ptr<const FieldSnapshot> sphere_field(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3Xd P(3, n), N(3, n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    P.col(i) = Eigen::Vector3d(0.2, -0.1, 0.3) + 0.5 * d;
    N.col(i) = d;
  }
  FieldConfig cfg;
  cfg.resolution_m = 0.04;
  DistanceField f(cfg);
  f.insert(P, N);
  f.refit();
  return f.snapshot();
}

// Every real lane holds its leaf's point `point[j]` and, once laid out, that point's normal; padding
// lanes repeat lane 0's point with alpha 0 and normal 0.
void expect_lanes_match(const detail::SnapshotIndex& ix, const std::vector<std::shared_ptr<const LeafModel>>& leaves) {
  std::size_t real = 0;
  for (std::size_t k = 0; k < ix.blocks.size(); ++k) {
    const auto& b = ix.blocks[k];
    const LeafModel& m = *leaves[static_cast<std::size_t>(b.leaf)];
    ASSERT_GE(b.count, 1);
    ASSERT_LE(b.count, detail::SnapshotIndex::kLanes);
    const auto& nb = ix.normals[k];
    for (int j = 0; j < detail::SnapshotIndex::kLanes; ++j) {
      const std::size_t i = b.point[j];
      ASSERT_LT(i, m.size());
      EXPECT_EQ(b.x[j], m.x[i]);
      EXPECT_EQ(b.y[j], m.y[i]);
      EXPECT_EQ(b.z[j], m.z[i]);
      if (j < b.count) {
        ++real;
        EXPECT_EQ(b.alpha[j], m.alpha[i]);
        EXPECT_EQ(nb.nx[j], m.nx[i]);
        EXPECT_EQ(nb.ny[j], m.ny[i]);
        EXPECT_EQ(nb.nz[j], m.nz[i]);
      } else {
        EXPECT_EQ(b.point[j], b.point[0]);
        EXPECT_EQ(b.alpha[j], 0.f);
        EXPECT_EQ(nb.nx[j], 0.f);
        EXPECT_EQ(nb.ny[j], 0.f);
        EXPECT_EQ(nb.nz[j], 0.f);
      }
    }
  }
  std::size_t points = 0;
  for (const auto& m : leaves) points += m->size();
  EXPECT_EQ(real, points);
}
}  // namespace

TEST(MemoryCompact, LazyIndexNormalsAreTheLeafNormals) {
  const auto snap_a = sphere_field(3, 4000), snap_b = sphere_field(5, 2500);
  const auto& leaves_a = detail::FieldAccess::leaves(*snap_a);
  const auto& leaves_b = detail::FieldAccess::leaves(*snap_b);
  ASSERT_GT(leaves_a.size(), 10u);
  auto recycler = std::make_shared<detail::IndexRecycler>();
  {
    const auto ix = detail::build_snapshot_index(leaves_a, recycler);
    EXPECT_FALSE(ix->normals.built());  // nothing asked for them yet
    expect_lanes_match(*ix, leaves_a);
    EXPECT_TRUE(ix->normals.built());
  }
  // b's index takes a's arrays (normals included) back from the recycler: they must be laid out anew.
  const auto ix = detail::build_snapshot_index(leaves_b, recycler);
  EXPECT_FALSE(ix->normals.built());
  expect_lanes_match(*ix, leaves_b);
  // Signed answers through the public API agree with the sign of the side each normal gives.
  Eigen::Vector3d g;
  double sd = 0.0;
  const double d_out = snap_a->query_one({0.2, -0.1, 1.0}, &g, nullptr, &sd);
  EXPECT_GT(d_out, 0.0);
  EXPECT_EQ(sd, d_out);
  const double d_in = snap_a->query_one({0.2, -0.1, 0.3}, &g, nullptr, &sd);
  EXPECT_EQ(sd, -d_in);
}
