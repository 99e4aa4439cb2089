// The snapshot index lays each leaf's points out in the block order its model keeps from its fit
// (order_blocks, session 11), so an incremental refit no longer splits the unchanged leaves again.
// Every index must equal one rebuilt from scratch from the same leaves by a plain reference: each
// leaf split recursively on the longest axis of its points, the block boxes from the points, the BVH
// over them, the blocks in traversal order. Checked after incremental refits that keep some models
// and replace others, for a leaf too large for 16-bit lanes, and through a recycler.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include "field/field_access.hpp"
#include "field/field_memory.hpp"
#include "field/leaf_bvh.hpp"
#include "field/snapshot_index.hpp"
#include "idmp/distance_field.hpp"

using namespace idmp;

namespace {
constexpr std::uint32_t kL = detail::SnapshotIndex::kLanes;
using Leaves = std::vector<std::shared_ptr<const LeafModel>>;

// Reference split of idx[b, e): the left part the multiple of kL nearest above half, by the median on
// the longest axis of the points' extent (std::nth_element, as the index documents its layout).
void ref_split(const LeafModel& m, std::vector<std::uint32_t>& idx, std::uint32_t b, std::uint32_t e) {
  if (e - b <= kL) return;
  const std::span<float>* c[3] = {&m.x, &m.y, &m.z};
  float ext[3];
  for (int a = 0; a < 3; ++a) {
    float lo = 1e30f, hi = -1e30f;
    for (std::uint32_t i = b; i < e; ++i) lo = std::min(lo, (*c[a])[idx[i]]), hi = std::max(hi, (*c[a])[idx[i]]);
    ext[a] = hi - lo;
  }
  const int axis = ext[1] > ext[0] ? (ext[2] > ext[1] ? 2 : 1) : (ext[2] > ext[0] ? 2 : 0);
  const std::uint32_t mid = b + kL * ((e - b + 2 * kL - 1) / (2 * kL));
  std::nth_element(idx.begin() + b, idx.begin() + mid, idx.begin() + e,
                   [&](std::uint32_t i, std::uint32_t j) { return (*c[axis])[i] < (*c[axis])[j]; });
  ref_split(m, idx, b, mid);
  ref_split(m, idx, mid, e);
}

struct RefBlock {
  std::int32_t leaf;
  std::vector<std::uint32_t> pts;  // the leaf's point indices, in lane order
};

struct RefIndex {
  std::vector<detail::BvhNode> nodes;
  std::vector<RefBlock> blocks;  // traversal order
};

// The index from scratch: every leaf split anew, its boxes computed in double and padded.
RefIndex ref_index(const Leaves& leaves) {
  std::vector<RefBlock> blocks;
  std::vector<detail::BvhBox> boxes;
  for (std::size_t li = 0; li < leaves.size(); ++li) {
    const LeafModel& m = *leaves[li];
    std::vector<std::uint32_t> idx(m.size());
    for (std::uint32_t i = 0; i < idx.size(); ++i) idx[i] = i;
    ref_split(m, idx, 0, static_cast<std::uint32_t>(idx.size()));
    for (std::size_t f = 0; f < idx.size(); f += kL) {
      RefBlock rb{static_cast<std::int32_t>(li), {idx.begin() + f, idx.begin() + std::min(idx.size(), f + kL)}};
      detail::BvhBox box;
      for (int a = 0; a < 3; ++a) {
        const std::span<float>& c = a == 0 ? m.x : a == 1 ? m.y : m.z;
        float lo = 1e30f, hi = -1e30f;
        for (std::uint32_t i : rb.pts) lo = std::min(lo, c[i]), hi = std::max(hi, c[i]);
        const double l = m.origin_W[a] + double(lo), h = m.origin_W[a] + double(hi);
        const double pad = 1e-6 * (1.0 + std::max(std::abs(l), std::abs(h)));
        box.lo[a] = static_cast<float>(l - pad), box.hi[a] = static_cast<float>(h + pad);
      }
      blocks.push_back(std::move(rb));
      boxes.push_back(box);
    }
  }
  RefIndex r;
  std::vector<std::int32_t> order;
  detail::build_wide_bvh(boxes, order, r.nodes, false);
  for (std::int32_t k : order) r.blocks.push_back(blocks[static_cast<std::size_t>(k)]);
  return r;
}

// Field by field, bit for bit (the blocks' alignment padding is not compared).
void expect_index_equals_reference(const detail::SnapshotIndex& ix, const Leaves& leaves) {
  const RefIndex r = ref_index(leaves);
  ASSERT_EQ(ix.nodes.size(), r.nodes.size());
  EXPECT_EQ(std::memcmp(ix.nodes.data(), r.nodes.data(), r.nodes.size() * sizeof(detail::BvhNode)), 0);
  ASSERT_EQ(ix.blocks.size(), r.blocks.size());
  std::size_t bad = 0;
  for (std::size_t k = 0; k < r.blocks.size(); ++k) {
    const auto& b = ix.blocks[k];
    const RefBlock& rb = r.blocks[k];
    const LeafModel& m = *leaves[static_cast<std::size_t>(rb.leaf)];
    bool ok = b.leaf == rb.leaf && b.count == rb.pts.size();
    for (int a = 0; a < 3; ++a) ok = ok && b.origin[a] == m.origin_W[a];
    for (std::uint32_t j = 0; j < kL && ok; ++j) {
      const std::uint32_t i = rb.pts[j < rb.pts.size() ? j : 0];
      ok = b.x[j] == m.x[i] && b.y[j] == m.y[i] && b.z[j] == m.z[i] &&
           b.alpha[j] == (j < rb.pts.size() ? m.alpha[i] : 0.f) && (m.size() > 65536 || b.point[j] == i);
      if (m.size() > 65536) {  // wide leaves lay their normals out with the blocks
        const auto& n = ix.normals[k];
        ok = ok && n.nx[j] == (j < rb.pts.size() ? m.nx[i] : 0.f) && n.nz[j] == (j < rb.pts.size() ? m.nz[i] : 0.f);
      }
    }
    bad += !ok;
  }
  EXPECT_EQ(bad, 0u) << "of " << r.blocks.size() << " blocks";
}

// A wavy surface over 0.5 x 0.5 m (2 cm defaults: ~6x6 leaves), with a thick ridge so that some leaves
// hold a few hundred points (blocks split several levels deep) and others a handful.
Eigen::Matrix3Xd surface(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 0.5), t(-0.03, 0.03);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    const double ridge = std::abs(x - 0.25) < 0.04 ? t(rng) : 0.0;
    p.col(i) = Eigen::Vector3d(x, y, 0.05 * std::sin(12.0 * x) * std::cos(9.0 * y) + ridge);
  }
  return p;
}
}  // namespace

TEST(FieldIndexSpeed11, IncrementalIndexEqualsFromScratchRebuild) {
  std::mt19937 rng(5);
  DistanceField f{FieldConfig{}};
  std::vector<PointId> live = f.insert(surface(rng, 6000));
  f.refit();
  Leaves prev = detail::FieldAccess::leaves(*f.snapshot());
  expect_index_equals_reference(*detail::build_snapshot_index(prev, nullptr), prev);
  std::size_t kept_total = 0, new_total = 0;
  auto recycler = std::make_shared<detail::IndexRecycler>();
  for (int round = 0; round < 5; ++round) {
    // A local change: remove, insert and move points in one corner, so that far leaves keep their models.
    std::uniform_real_distribution<double> c(0.0, 0.12);
    std::vector<PointId> gone, moved;
    for (PointId id : live) {
      const Eigen::Vector3d p = detail::FieldAccess::store(f).position(id);
      if (p.x() < 0.12 + 0.05 * round && p.y() < 0.15) (rng() % 3 == 0 ? gone : moved).push_back(id);
    }
    f.remove(gone);
    Eigen::Matrix3Xd to(3, static_cast<Eigen::Index>(moved.size()));
    for (std::size_t i = 0; i < moved.size(); ++i)
      to.col(static_cast<Eigen::Index>(i)) = detail::FieldAccess::store(f).position(moved[i]) + Eigen::Vector3d(0.003, -0.002, 0.004);
    f.move(moved, to);
    Eigen::Matrix3Xd add(3, 200);
    for (Eigen::Index i = 0; i < add.cols(); ++i) add.col(i) = Eigen::Vector3d(c(rng), c(rng), 0.02 * round);
    const std::set<PointId> gone_set(gone.begin(), gone.end());
    std::erase_if(live, [&](PointId id) { return gone_set.count(id) != 0; });
    for (PointId id : f.insert(add)) live.push_back(id);
    f.refit();
    const Leaves& now = detail::FieldAccess::leaves(*f.snapshot());
    std::set<const LeafModel*> before;
    for (const auto& m : prev) before.insert(m.get());
    std::size_t kept = 0;
    for (const auto& m : now) kept += before.count(m.get());
    kept_total += kept, new_total += now.size() - kept;
    expect_index_equals_reference(*detail::build_snapshot_index(now, nullptr), now);
    expect_index_equals_reference(*detail::build_snapshot_index(now, recycler), now);  // recycled arrays
    prev = now;
  }
  // Both kinds were there: models carried over unchanged and models fitted anew.
  EXPECT_GT(kept_total, 20u);
  EXPECT_GT(new_total, 20u);
}

TEST(FieldIndexSpeed11, WideLeafKeepsThirtyTwoBitOrder) {
  // A model with more points than 16-bit lanes can name (no GP fit needed for the index).
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-0.06f, 0.06f);
  const std::size_t n = 70001;
  std::shared_ptr<LeafModel> m = LeafModel::create(n);
  m->origin_W = Eigen::Vector3d(1.06, -0.3, 2.5);
  for (std::size_t i = 0; i < n; ++i) {
    m->x[i] = u(rng), m->y[i] = 0.3f * u(rng), m->z[i] = u(rng);
    m->alpha[i] = u(rng), m->nx[i] = u(rng), m->ny[i] = u(rng), m->nz[i] = u(rng);
  }
  EXPECT_THROW(detail::build_snapshot_index({m}, nullptr), std::logic_error);  // no order yet
  detail::order_blocks(*m);
  EXPECT_TRUE(m->block_order.empty());
  ASSERT_EQ(m->block_order_wide.size(), n);
  std::shared_ptr<LeafModel> small = LeafModel::create(37);
  small->origin_W = Eigen::Vector3d(0.9, -0.3, 2.5);
  for (std::size_t i = 0; i < 37; ++i) {
    small->x[i] = u(rng), small->y[i] = u(rng), small->z[i] = u(rng);
    small->alpha[i] = 1.f, small->nx[i] = small->ny[i] = small->nz[i] = 0.f;
  }
  detail::order_blocks(*small);
  EXPECT_EQ(small->block_order.size(), 37u);
  const Leaves leaves{m, small};
  // The order is a permutation of the points.
  std::vector<std::uint32_t> seen(n, 0);
  for (std::size_t k = 0; k < n; ++k) ++seen[m->block_point(k)];
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1u), static_cast<std::ptrdiff_t>(n));
  expect_index_equals_reference(*detail::build_snapshot_index(leaves, nullptr), leaves);
}
