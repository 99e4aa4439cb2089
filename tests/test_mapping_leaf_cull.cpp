// Both leaf cullers (plain octree and Embree) against brute force on random cameras and random leaves:
// the returned set must be exactly the leaves whose box is not wholly outside one face of a frustum
// (the culler's contract), and must hold every leaf with a point inside a frustum (what the mapper needs).
// Reference: each box's 8 corners in the camera frame against the 6 pinhole constraints written here;
// each point projected to pixels here. Under test: cull_leaves_octree, EmbreeLeafCuller (and Frustum).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "leaf_cull.hpp"
#include "support/frustum_faces.hpp"

using namespace idmp;
using namespace idmp::detail;

namespace {
constexpr double kVoxel_m = 0.02;
constexpr int kLeafCells = 6;
constexpr double kLeaf_m = kVoxel_m * kLeafCells;
constexpr double kTie = 1e-9;  // |constraint| below this at the decisive corner: either answer is right

struct Cam {
  DepthFrame frame;
  double far_pad_m;
  // Camera-frame constraints c_i(p_C) >= 0 inside: the four image borders (pixel edges 0 and
  // width/height), then near and far.
  std::array<double, 6> constraints(const Eigen::Vector3d& p_W) const {
    const auto& K = frame.intrinsics;
    const Eigen::Vector3d p = frame.T_W_C.inverse() * p_W;
    const double zf = K.depth_max_m + far_pad_m;
    return {p.x() * K.fx + K.cx * p.z(), K.width * p.z() - (p.x() * K.fx + K.cx * p.z()),
            p.y() * K.fy + K.cy * p.z(), K.height * p.z() - (p.y() * K.fy + K.cy * p.z()),
            p.z() - K.depth_min_m, zf - p.z()};
  }
  bool contains(const Eigen::Vector3d& p_W) const {
    const auto c = constraints(p_W);
    return std::all_of(c.begin(), c.end(), [](double v) { return v >= 0.0; });
  }
};

Cam random_cam(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Cam c;
  auto& K = c.frame.intrinsics;
  K.width = 32 + static_cast<int>(rng() % 600);
  K.height = 24 + static_cast<int>(rng() % 450);
  K.fx = 40.0 + 500.0 * u01(rng);
  K.fy = K.fx * (0.8 + 0.4 * u01(rng));
  K.cx = K.width * (0.5 + 0.3 * u(rng));  // off-centre principal points too
  K.cy = K.height * (0.5 + 0.3 * u(rng));
  K.depth_min_m = 0.05 + 0.5 * u01(rng);
  K.depth_max_m = K.depth_min_m + 0.3 + 2.5 * u01(rng);
  c.far_pad_m = 0.2 * u01(rng);
  c.frame.T_W_C = Eigen::Translation3d(u(rng), u(rng), u(rng)) *
                  Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
  return c;
}

// A point on a frustum face, where boxes straddle.
Eigen::Vector3d on_face(const Cam& c, std::mt19937& rng) { return test::point_on_frustum_face(c.frame, c.far_pad_m, rng); }

// Of one box against one camera: +1 inside-or-touching every face, -1 wholly outside one, 0 a tie.
int box_vs_cam(const Cam& c, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::array<double, 6> best;
  best.fill(-std::numeric_limits<double>::infinity());
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
    const auto cs = c.constraints(corner);
    for (int i = 0; i < 6; ++i) best[i] = std::max(best[i], cs[i]);
  }
  const double worst = *std::min_element(best.begin(), best.end());
  return worst < -kTie ? -1 : worst > kTie ? 1 : 0;
}

struct Case {
  PointStore store{kVoxel_m, kLeafCells};
  std::vector<Cam> cams;
  std::vector<Frustum> frustums;
};

// offset_W moves the whole case (cameras and points) away from the origin.
Case random_case(unsigned seed, const Eigen::Vector3d& offset_W = Eigen::Vector3d::Zero()) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Case cs;
  const int ncam = 1 + static_cast<int>(rng() % 3);
  for (int i = 0; i < ncam; ++i) {
    cs.cams.push_back(random_cam(rng));
    cs.cams.back().frame.T_W_C.pretranslate(offset_W);
    cs.frustums.emplace_back(cs.cams.back().frame, cs.cams.back().far_pad_m);
  }
  for (int i = 0; i < 1500; ++i) cs.store.insert(offset_W + Eigen::Vector3d(4.0 * u(rng), 4.0 * u(rng), 4.0 * u(rng)));
  for (int i = 0; i < 1500; ++i)
    cs.store.insert(on_face(cs.cams[rng() % cs.cams.size()], rng) + 0.5 * kLeaf_m * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  return cs;
}

void check(const Case& cs, const std::vector<CellKey>& got_sorted, const char* which, int* straddling) {
  const std::set<CellKey> got(got_sorted.begin(), got_sorted.end());
  EXPECT_EQ(got.size(), got_sorted.size()) << which << ": duplicates";
  EXPECT_TRUE(std::is_sorted(got_sorted.begin(), got_sorted.end())) << which;
  for (const auto& kv : cs.store.leaves()) {
    const CellKey& k = kv.first;
    const Eigen::Vector3d lo(k.x * kLeaf_m, k.y * kLeaf_m, k.z * kLeaf_m), hi = lo + Eigen::Vector3d::Constant(kLeaf_m);
    int want = -1;
    for (const auto& c : cs.cams) want = std::max(want, box_vs_cam(c, lo, hi));
    if (want != 0) {
      EXPECT_EQ(got.count(k) == 1, want == 1) << which << ": leaf " << k.x << " " << k.y << " " << k.z;
    }
    bool has_inside = false, has_outside = false;
    for (PointId id : cs.store.leaf_points(k))
      for (const auto& c : cs.cams) (c.contains(cs.store.position(id)) ? has_inside : has_outside) = true;
    if (has_inside) {
      EXPECT_EQ(got.count(k), 1u) << which << ": leaf with a point in view dropped";
    }
    if (has_inside && has_outside) ++*straddling;
  }
  for (const auto& k : got) EXPECT_TRUE(cs.store.leaves().count(k)) << which << ": leaf not in the store";
}
}  // namespace

TEST(LeafCull, BothCullersMatchBruteForce) {
  EmbreeLeafCuller embree;
  int straddling = 0, kept = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const Case cs = random_case(seed);
    const auto octree = cull_leaves_octree(cs.store, cs.frustums);
    const auto emb = embree.cull(cs.store, cs.frustums);
    check(cs, octree, "octree", &straddling);
    check(cs, emb, "embree", &straddling);
    EXPECT_EQ(octree, emb) << "seed " << seed;
    kept += static_cast<int>(octree.size());
  }
  // The cases must exercise the faces: leaves holding points both in and out of view.
  EXPECT_GT(straddling, 500);
  EXPECT_GT(kept, 1000);
}

// 50 km out a float holds a coordinate to 4 mm: the Embree culler's float bounds and query sphere must
// still drop no leaf that the double-precision test keeps.
TEST(LeafCull, BothCullersMatchBruteForceFiftyKilometresOut) {
  EmbreeLeafCuller embree;
  int straddling = 0;
  const Eigen::Vector3d offset_W(30000.0, 40000.0, -1500.0);
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const Case cs = random_case(seed, offset_W);
    const auto octree = cull_leaves_octree(cs.store, cs.frustums);
    const auto emb = embree.cull(cs.store, cs.frustums);
    check(cs, octree, "octree", &straddling);
    check(cs, emb, "embree", &straddling);
    EXPECT_EQ(octree, emb) << "seed " << seed;
  }
  EXPECT_GT(straddling, 500);
}

TEST(LeafCull, EmptyStoreAndNoFrustum) {
  EmbreeLeafCuller embree;
  PointStore empty(kVoxel_m, kLeafCells);
  std::mt19937 rng(3);
  const Cam c = random_cam(rng);
  const std::vector<Frustum> fr{Frustum(c.frame, c.far_pad_m)};
  EXPECT_TRUE(cull_leaves_octree(empty, fr).empty());
  EXPECT_TRUE(embree.cull(empty, fr).empty());
  PointStore one(kVoxel_m, kLeafCells);
  one.insert(c.frame.T_W_C * Eigen::Vector3d(0, 0, 0.5 * (c.frame.intrinsics.depth_min_m + c.frame.intrinsics.depth_max_m)));
  EXPECT_TRUE(cull_leaves_octree(one, {}).empty());
  EXPECT_TRUE(embree.cull(one, {}).empty());
}

// ViewTest (the mapper's per-point cull, inverse pose computed once) answers exactly as in_view, also
// for points on the frustum's faces where rounding decides.
TEST(MappingLeafCull, ViewTestAnswersExactlyAsInView) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::size_t inside = 0, total = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Cam c = random_cam(rng);
    const ViewTest view(c.frame, c.far_pad_m);
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p = i % 2 ? on_face(c, rng) : c.frame.T_W_C * Eigen::Vector3d(u(rng), u(rng), u(rng));
      const bool want = in_view(c.frame, p, c.far_pad_m);
      ASSERT_EQ(view.contains(p), want) << "trial " << trial << " point " << i;
      inside += want, ++total;
    }
  }
  EXPECT_GT(inside, total / 10);  // both answers occur often
  EXPECT_LT(inside, total * 9 / 10);
}
