// The solid voxel obstacle that stands for unobserved space: its distance against brute force over
// every voxel box; a robot sphere wholly inside a large unseen block is in contact (the old FCL surface
// mesh called it clear); and a failure caused by unseen space says so instead of "a known static obstacle".
#include <gtest/gtest.h>

#include <random>

#include "idmp/distance_field.hpp"
#include "idmp/observed_space.hpp"
#include "idmp/plan/planner.hpp"
#include "idmp/plan/unknown_space.hpp"
#include "idmp/plan/voxel_obstacle.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;

namespace {
constexpr double kVoxel = 0.08;

// Brute force: distance from p to the union of the occupied voxel boxes.
double brute(const Eigen::Vector3d& o, double v, int nx, int ny, int nz, const std::vector<std::uint8_t>& occ,
             const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        if (!occ[static_cast<std::size_t>(x + nx * (y + ny * z))]) continue;
        const Eigen::Vector3d lo = o + v * Eigen::Vector3d(x, y, z);
        best = std::min(best, (p - p.cwiseMax(lo).cwiseMin(lo + Eigen::Vector3d::Constant(v))).norm());
      }
  return best;
}

// Everything in [-2, 2]^3 observed except the voxels whose centre is inside [lo, hi].
std::shared_ptr<const ObservedSnapshot> record_hiding(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::unordered_map<CellKey, ObservedBrick, CellKeyHash> bricks;
  for (int x = -25; x < 25; ++x)
    for (int y = -25; y < 25; ++y)
      for (int z = -25; z < 25; ++z) {
        const Eigen::Vector3d c = kVoxel * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
        if ((c.array() >= lo.array()).all() && (c.array() <= hi.array()).all()) continue;
        const CellKey k{x, y, z};
        const auto l = ObservedSnapshot::local_of(k);
        bricks[ObservedSnapshot::brick_of(k)].set(l[0], l[1], l[2]);
      }
  ObservedSnapshot::BrickMap m;
  for (auto& [k, b] : bricks) m[k] = std::make_shared<const ObservedBrick>(b);
  return std::make_shared<const ObservedSnapshot>(kVoxel, std::move(m));
}

Eigen::VectorXd ur5_q(double q0) {
  Eigen::VectorXd q(6);
  q << q0, -1.2, 1.5, -1.9, -1.57, 0.0;
  return q;
}
}  // namespace

TEST(PlanVoxelObstacle, DistanceIsExactNearAndALowerBoundFar) {
  const int nx = 14, ny = 11, nz = 9;
  const double v = 0.05;
  const Eigen::Vector3d o(1000.3, -7.2, 0.4);  // far from the origin on purpose
  std::mt19937 rng(5);
  std::vector<std::uint8_t> occ(static_cast<std::size_t>(nx * ny * nz));
  for (auto& c : occ) c = std::uniform_real_distribution<double>(0, 1)(rng) < 0.04;
  const VoxelObstacle ob(o, v, nx, ny, nz, occ);
  ASSERT_GT(ob.occupied_count(), 20u);
  const Eigen::Vector3d size = v * Eigen::Vector3d(nx, ny, nz);
  int exact_cases = 0, far_cases = 0;
  for (int t = 0; t < 3000; ++t) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p[i] = o[i] + std::uniform_real_distribution<double>(-0.3, size[i] + 0.3)(rng);
    const double truth = brute(o, v, nx, ny, nz, occ, p);
    for (double e : {0.0, 0.07, 0.16}) {
      const double d = ob.distance(p, e);
      EXPECT_LE(d, truth + 1e-9) << "never more than the true distance";
      if (truth <= e) {
        EXPECT_NEAR(d, truth, 1e-9) << p.transpose() << " e " << e;
        ++exact_cases;
      } else {
        EXPECT_GT(d, e) << "a point farther than e stays farther than e";
        ++far_cases;
      }
    }
  }
  EXPECT_GT(exact_cases, 1000);
  EXPECT_GT(far_cases, 1000);
  EXPECT_TRUE(std::isinf(VoxelObstacle(o, v, 2, 2, 2, std::vector<std::uint8_t>(8, 0)).distance(o, 0.1)));
  EXPECT_THROW(VoxelObstacle(o, v, 2, 2, 2, std::vector<std::uint8_t>(7, 0)), InvalidInput);
}

TEST(PlanVoxelObstacle, SphereInsideALargeUnseenBlockIsInContact) {
  const RobotModel m = make_ur5();
  const Eigen::Matrix3Xd c = m.sphere_centers(ur5_q(0.0));
  const Eigen::Vector3d mid = c.col(16);
  // A 0.64 m unseen cube around sphere 16: its surface is > 0.2 m from the sphere's centre.
  const auto rec = record_hiding(mid - Eigen::Vector3d::Constant(0.32), mid + Eigen::Vector3d::Constant(0.32));
  const auto obstacles = unobserved_obstacles(m, *rec, ur5_q(-1.6));
  ASSERT_EQ(obstacles.size(), 1u);
  const CollisionChecker checker(m, obstacles);
  // Only sphere 16 near the block (the others far beyond the reach box, where nothing is an obstacle).
  Eigen::Matrix3Xd one = Eigen::Matrix3Xd::Constant(3, c.cols(), 5.0);
  one.col(16) = mid;
  int which = -5;
  EXPECT_LE(checker.static_clearance(one, &which), 0.0);
  EXPECT_EQ(which, 0);
  EXPECT_EQ(checker.obstacle_label(which), kUnobservedObstacleName);
  // Outside, the clearance is the exact distance to the voxel boxes minus the radius (within 10 cm).
  const auto& vox = *obstacles[0].voxels;
  for (int s : m.checked_spheres()) {
    Eigen::Matrix3Xd moved = c;
    const double r = m.spheres()[static_cast<std::size_t>(s)].radius_m;
    // Voxel centres inside [mid +- 0.32] are hidden: the block's +x face is at the last hidden voxel's edge.
    const double face_x = kVoxel * (std::floor((mid.x() + 0.32) / kVoxel - 0.5) + 1.0);
    for (double off : {0.02, 0.06}) {
      moved.col(s) = Eigen::Vector3d(face_x + r + off, mid.y() + 0.01, mid.z() - 0.02);  // beyond the +x face
      const double d = vox.distance(moved.col(s), r + kVoxelExactClearance_m) - r;
      const double truth_x = off;
      EXPECT_NEAR(d, truth_x, 1e-9) << "sphere " << s;
    }
  }
}

TEST(PlanVoxelObstacle, ChompFailureThroughUnseenSpaceNamesIt) {
  const RobotModel m = make_ur5();
  const Eigen::Vector3d mid = m.sphere_centers(ur5_q(0.0)).col(16);
  const auto rec = record_hiding(mid - Eigen::Vector3d::Constant(0.12), mid + Eigen::Vector3d::Constant(0.12));
  DistanceField f;
  f.insert(test::to_matrix(test::box_samples({0.0, 0.0, -0.07}, {0.9, 0.9, 0.02}, 0.02)));
  f.refit();
  PlanRequest req;
  req.planner = PlannerKind::Chomp;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  req.observed = rec;
  // Only the straight line, no fall-backs: it sweeps through the unseen block and must fail, saying why.
  req.chomp.initial_guesses = 1;
  req.chomp.guesses_tried = 1;
  req.chomp.roadmap_time_s = 0;
  req.chomp.ompl_seed_time_s = 0;
  const PlanResult r = idmp::plan::plan(m, *f.snapshot(), req);
  ASSERT_FALSE(r.success);
  EXPECT_NE(r.reason.find(kUnobservedObstacleName), std::string::npos) << r.reason;
}
