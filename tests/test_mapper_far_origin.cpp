// Geometry far from the origin (UTM-like coordinates): the same frames with every pose shifted by
// 1e5 m give the same map and the same distances, shifted. Far queries stay finite.
#include <gtest/gtest.h>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

TEST(MapperFarOrigin, ShiftedSceneGivesTheSameMap) {
  sim::Scenario sc;
  sc.frames = 6;
  sc.objects.push_back({"table", sim::BoxShape{{0.6, 0.4, 0.02}}, sim::Motion::fixed(at({0, 0, 0.78}))});
  sc.objects.push_back({"ball", sim::SphereShape{0.1}, sim::Motion::fixed(at({0.1, 0.0, 0.9}))});
  sc.cameras.push_back(camera({0.0, -1.2, 1.5}, {0.0, 0.0, 0.8}, 0.002, 5));
  sim::Simulator s(sc);
  const Eigen::Vector3d shift(1.0e5, -2.5e5, 30.0);
  Mapper near_map, far_map;
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    near_map.update(frames);
    for (auto& fr : frames) fr.T_W_C.translation() += shift;
    far_map.update(frames);
  }
  const Eigen::Matrix3Xd Pn = near_map.training_points(), Pf = far_map.training_points();
  const auto nn = static_cast<double>(Pn.cols()), nf = static_cast<double>(Pf.cols());
  ASSERT_GT(nn, 1000);
  // Voxel grids are aligned to the world, so a few points change voxels; nothing is clamped away.
  EXPECT_NEAR(nf / nn, 1.0, 0.03) << nn << " vs " << nf;
  std::vector<Eigen::Vector3d> q;
  for (double x = -0.5; x <= 0.5; x += 0.1)
    for (double z = 0.85; z <= 1.3; z += 0.05) q.emplace_back(x, 0.2, z);
  Eigen::Matrix3Xd Qn(3, static_cast<Eigen::Index>(q.size()));
  for (std::size_t i = 0; i < q.size(); ++i) Qn.col(static_cast<Eigen::Index>(i)) = q[i];
  const Eigen::Matrix3Xd Qf = Qn.colwise() + shift;
  std::vector<double> dn(q.size()), df(q.size());
  near_map.snapshot()->query(Qn, {dn, {}, {}});
  far_map.snapshot()->query(Qf, {df, {}, {}});
  for (std::size_t i = 0; i < q.size(); ++i) EXPECT_NEAR(df[i], dn[i], 0.005) << q[i].transpose();
}

TEST(MapperFarOrigin, FarQueriesAreFiniteOnANonEmptyMap) {
  DistanceField f;
  Eigen::Matrix3Xd P(3, 3);
  P << 0, 0.02, 0.04, 0, 0, 0, 1, 1, 1;
  f.insert(P);
  f.refit();
  for (double r : {1e3, 1e10, 1e20, 1e30}) {
    Eigen::Vector3d g;
    const double d = f.snapshot()->query_one({r, 0.0, 1.0}, &g);
    EXPECT_TRUE(std::isfinite(d)) << r;
    EXPECT_NEAR(d / (r - 0.04), 1.0, 1e-6) << r;  // nearest training point at x = 0.04
    EXPECT_NEAR(g.x(), 1.0, 1e-6) << r;
  }
}
