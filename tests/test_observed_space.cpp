// Observed space on an analytic box scene seen by one camera: every voxel against the exact geometry
// along its centre's ray (occluded behind the box, free in front, outside the frustum, no-return pixels
// up to the clearing range only), the health guard of a blinded camera, snapshot immutability while
// the mapper updates, and memory proportional to the observed bricks.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "idmp/mapper.hpp"
#include "idmp/observed_space.hpp"
#include "support/errors.hpp"
#include "support/observed_scene.hpp"

using namespace idmp;
using idmp::test::ObservedScene;

namespace {
constexpr double kVoxel = 0.08, kClear = 2.0;

// -1: ambiguous (silhouette, surface voxel, a rule boundary, image border); else the expected answer.
int reference(const ObservedScene& s, const Eigen::Isometry3d& T_W_C, const Eigen::Vector3d& c) {
  const double half = 0.5 * kVoxel;
  // Voxels cut by a visible surface are observed by the surface rule wherever any of it is seen.
  const bool on_box_face = std::abs(c.x() - s.box_lo.x()) <= half + 1e-9 && c.y() >= s.box_lo.y() - half &&
                           c.y() <= s.box_hi.y() + half && c.z() >= s.box_lo.z() - half && c.z() <= s.box_hi.z() + half;
  const bool on_wall = std::abs(c.x() - s.wall_x) <= half + 1e-9 && c.y() - half <= 0;
  if (on_box_face || on_wall) return -1;
  const Eigen::Vector3d p = T_W_C.inverse() * c;
  if (p.z() < -1e-3) return 0;  // behind the camera
  if (p.z() < 1e-3) return -1;
  const auto& K = s.K;
  const double uf = K.fx * p.x() / p.z() + K.cx, vf = K.fy * p.y() / p.z() + K.cy;
  const bool inside = uf >= 0 && vf >= 0 && uf < K.width && vf < K.height;
  const bool near_border = uf > -2 && vf > -2 && uf < K.width + 2 && vf < K.height + 2 &&
                           (uf < 2 || vf < 2 || uf > K.width - 2 || vf > K.height - 2);
  if (near_border) return -1;
  if (!inside) return 0;
  // What the rays around the centre's pixel see; differing kinds: a silhouette (pixel quantisation).
  int kind = -2;
  double depth = 0;
  for (double du : {-1.5, 0.0, 1.5})
    for (double dv : {-1.5, 0.0, 1.5}) {
      const Eigen::Vector3d d = T_W_C.linear() * Eigen::Vector3d((uf + du - K.cx) / K.fx, (vf + dv - K.cy) / K.fy, 1.0);
      double t = 0;
      const int k = s.hit(T_W_C.translation(), d, &t);
      if (kind != -2 && k != kind) return -1;
      kind = k;
      if (du == 0 && dv == 0) depth = t;
    }
  const double limit = kind == 0 ? kClear : depth + half;
  if (std::abs(p.z() - limit) < 0.01) return -1;
  return p.z() <= limit ? 1 : 0;
}

ObservedConfig config() {
  ObservedConfig c;
  c.voxel_m = kVoxel;
  c.clear_range_m = kClear;
  return c;
}

std::vector<Eigen::Vector3d> grid_centres() {
  std::vector<Eigen::Vector3d> out;
  for (int x = -8; x <= 52; ++x)
    for (int y = -33; y <= 32; ++y)
      for (int z = -20; z <= 19; ++z) out.emplace_back((x + 0.5) * kVoxel, (y + 0.5) * kVoxel, (z + 0.5) * kVoxel);
  return out;
}

std::vector<std::uint8_t> answers(const ObservedSnapshot& s, const std::vector<Eigen::Vector3d>& q) {
  Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(q.size()));
  for (std::size_t i = 0; i < q.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = q[i];
  std::vector<std::uint8_t> out(q.size());
  s.observed(P, out);
  return out;
}

DepthFrame blinded(const ObservedScene& s, const Eigen::Isometry3d& T) {
  DepthFrame f = s.render(T);
  std::fill(f.depth.depth_m.begin(), f.depth.depth_m.end(), 0.0f);
  for (int v = 48; v < 72; ++v)
    for (int u = 68; u < 92; ++u) f.depth.depth_m[static_cast<std::size_t>(v * s.K.width + u)] = 1.0f;  // 3% at 1 m
  return f;
}
}  // namespace

TEST(ObservedSpace, EveryVoxelMatchesTheExactGeometry) {
  const ObservedScene scene;
  const Eigen::Isometry3d T = ObservedScene::pose({0, 0, 0});
  ObservedSpace obs(config());
  const DepthFrame f = scene.render(T);
  test::integrate_one(obs, f);
  const auto snap = obs.snapshot();
  const auto q = grid_centres();
  const auto got = answers(*snap, q);
  std::size_t n[2] = {0, 0}, wrong = 0, ambiguous = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const int ref = reference(scene, T, q[i]);
    if (ref < 0) {
      ++ambiguous;
      continue;
    }
    ++n[ref];
    if (got[i] != ref) {
      if (++wrong <= 5) ADD_FAILURE() << "voxel at " << q[i].transpose() << ": observed " << int(got[i]) << ", expected " << ref;
    }
  }
  EXPECT_EQ(wrong, 0u);
  EXPECT_GT(n[0], 20000u);  // behind the box, beyond the clearing range, outside the frustum
  EXPECT_GT(n[1], 2000u);   // in front of the surfaces and within the clearing range
  EXPECT_LT(ambiguous, q.size() / 10);
}

TEST(ObservedSpace, NamedRegions) {
  const ObservedScene scene;
  ObservedSpace obs(config());
  const DepthFrame f = scene.render(ObservedScene::pose({0, 0, 0}));
  test::integrate_one(obs, f);
  const auto s = obs.snapshot();
  EXPECT_TRUE(s->observed(Eigen::Vector3d(0.8, 0.02, 0.02)));    // in front of the box
  EXPECT_TRUE(s->observed(Eigen::Vector3d(1.21, 0.02, 0.02)));   // the box's visible face
  EXPECT_FALSE(s->observed(Eigen::Vector3d(2.2, 0.02, 0.02)));   // occluded behind the box
  EXPECT_FALSE(s->observed(Eigen::Vector3d(1.4, 0.02, 0.02)));   // inside the box
  EXPECT_FALSE(s->observed(Eigen::Vector3d(1.0, 2.5, 0.0)));     // beside the frustum
  EXPECT_FALSE(s->observed(Eigen::Vector3d(-0.5, 0.0, 0.0)));    // behind the camera
  EXPECT_TRUE(s->observed(Eigen::Vector3d(1.8, 0.8, 0.02)));     // no return, within the clearing range
  EXPECT_FALSE(s->observed(Eigen::Vector3d(2.4, 0.8, 0.02)));    // no return, beyond it
  EXPECT_TRUE(s->observed(Eigen::Vector3d(2.6, -0.8, 0.02)));    // in front of the wall, beyond the range
  EXPECT_FALSE(s->observed(Eigen::Vector3d(3.3, -0.8, 0.02)));   // behind the wall
  // Without the health guard's consent, no-return pixels mark nothing.
  ObservedSpace guarded(config());
  test::integrate_one(guarded, f, false);
  EXPECT_FALSE(guarded.snapshot()->observed(Eigen::Vector3d(1.8, 0.8, 0.02)));
  EXPECT_TRUE(guarded.snapshot()->observed(Eigen::Vector3d(2.6, -0.8, 0.02)));
}

TEST(ObservedSpace, BlindedCameraMarksNothingBeyondWhatItMeasured) {
  const ObservedScene scene;
  Mapper mapper;
  const Eigen::Isometry3d A = ObservedScene::pose({0, 0, 0}), back = ObservedScene::pose({0, 0, 0}, M_PI);
  for (int i = 0; i < 4; ++i) {
    const DepthFrame f = scene.render(A);
    mapper.update(std::span<const DepthFrame>(&f, 1));
  }
  const auto before = mapper.observed();
  const Eigen::Vector3d open_side(-1.5, 0.5, 0.2);  // behind A, in view of `back` along no-return pixels
  ASSERT_FALSE(before->observed(open_side));
  // Fully covered: not a single voxel changes (the same snapshot stays published).
  DepthFrame covered = scene.render(back);
  std::fill(covered.depth.depth_m.begin(), covered.depth.depth_m.end(), 0.0f);
  mapper.update(std::span<const DepthFrame>(&covered, 1));
  EXPECT_EQ(mapper.observed(), before);
  // Blinded but for a 6 x 6 pixel patch: only the patch's rays are marked.
  const DepthFrame patch = blinded(scene, back);
  mapper.update(std::span<const DepthFrame>(&patch, 1));
  const auto after = mapper.observed();
  EXPECT_TRUE(after->observed(Eigen::Vector3d(-0.5, 0.02, 0.02)));  // on a measured ray, in front of 1 m
  EXPECT_FALSE(after->observed(open_side));
  EXPECT_LT(after->num_observed_voxels() - before->num_observed_voxels(), 100u);
  // The same frame from a healthy camera would have cleared the open side: the guard is what stops it.
  ObservedSpace healthy(config());
  test::integrate_one(healthy, patch);
  EXPECT_TRUE(healthy.snapshot()->observed(open_side));
}

TEST(ObservedSpace, SnapshotsNeverChangeWhileTheMapperUpdates) {
  const ObservedScene scene;
  Mapper mapper;
  const DepthFrame f0 = scene.render(ObservedScene::pose({0, 0, 0}));
  mapper.update(std::span<const DepthFrame>(&f0, 1));
  const auto s0 = mapper.observed();
  const auto q = grid_centres();
  const auto a0 = answers(*s0, q);
  const std::size_t n0 = s0->num_observed_voxels();
  std::atomic<bool> done{false};
  std::atomic<int> reads{0}, violations{0};
  std::thread reader([&] {
    std::size_t last = 0;
    while (!done) {
      const auto s = mapper.observed();
      if (s->num_observed_voxels() < last) ++violations;  // observed space only grows
      last = s->num_observed_voxels();
      if (s0->num_observed_voxels() != n0) ++violations;
      ++reads;
    }
  });
  for (int i = 1; i <= 4; ++i) {
    const DepthFrame f = scene.render(ObservedScene::pose({0.0, -0.3 * i, 0.1 * i}, -0.1 * i));  // around the box
    mapper.update(std::span<const DepthFrame>(&f, 1));
  }
  done = true;
  reader.join();
  EXPECT_EQ(violations.load(), 0);
  EXPECT_GT(reads.load(), 0);
  EXPECT_EQ(answers(*s0, q), a0);  // the held snapshot answers exactly as before
  EXPECT_GT(mapper.observed()->num_observed_voxels(), n0 + 500);
  EXPECT_NE(answers(*mapper.observed(), q), a0);
}

TEST(ObservedSpace, MemoryHoldsOnlyObservedBricks) {
  const ObservedScene scene;
  ObservedSpace obs(config());
  const DepthFrame f = scene.render(ObservedScene::pose({0, 0, 0}));
  test::integrate_one(obs, f);
  const auto s = obs.snapshot();
  std::size_t total = 0;
  for (const auto& [k, b] : s->bricks()) {
    EXPECT_GT(b->count(), 0);
    total += static_cast<std::size_t>(b->count());
  }
  EXPECT_EQ(total, s->num_observed_voxels());
  // Brute force over a grid that covers every brick: the same number of observed voxels.
  const auto q = grid_centres();
  const auto a = answers(*s, q);
  EXPECT_EQ(static_cast<std::size_t>(std::count(a.begin(), a.end(), 1)), total);
  EXPECT_LE(s->memory_bytes(), s->num_bricks() * 160 + s->bricks().bucket_count() * sizeof(void*));
}

TEST(ObservedSpace, BadInput) {
  ObservedSpace obs(config());
  const auto s = obs.snapshot();
  Eigen::Matrix3Xd P = Eigen::Matrix3Xd::Zero(3, 3);
  std::vector<std::uint8_t> out(2);
  EXPECT_THROW(s->observed(P, out), InvalidInput);
  out.resize(3);
  P(1, 2) = std::nan("");
  EXPECT_EQ(test::error_of([&] { s->observed(P, out); }).rfind("observed points_W[2] is not finite", 0), 0u);
  ObservedConfig c = config();
  c.voxel_m = -1;
  EXPECT_THROW(ObservedSpace{c}, InvalidInput);
  EXPECT_THROW(obs.reset(nullptr), InvalidInput);
  DepthFrame f = test::ObservedScene{}.render(test::ObservedScene::pose({0, 0, 0}));
  const char ok = 1;
  EXPECT_THROW(obs.integrate(std::span<const DepthFrame>(&f, 1), {}), InvalidInput);
  f.depth.depth_m.pop_back();  // image smaller than the intrinsics
  EXPECT_THROW(obs.integrate(std::span<const DepthFrame>(&f, 1), std::span<const char>(&ok, 1)), InvalidInput);
}
