// A fixed camera and an arm moving against open space (issue 11, open background; perf/RESULTS.md
// section 63): the trailing layer the arm leaves behind in every frame, not only at the end. Exact ground
// truth from the simulator (the built-in arm_workcell scenario, fixed seeds).
#include <gtest/gtest.h>

#include <cstdio>

#include "idmp/mapper.hpp"
#include "idmp/sim/scenario.hpp"
#include "idmp/sim/simulator.hpp"

using namespace idmp;

namespace {
// Training points farther than min_m from every surface present at frame f; arm_only: only those above
// the table and box (z > 1 m: only the arm reaches there).
int points_off(const sim::Simulator& s, int f, const Mapper& m, double min_m, bool arm_only) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::vector<double> gt(static_cast<std::size_t>(P.cols()));
  s.ground_truth(f, P, gt);
  int n = 0;
  for (Eigen::Index i = 0; i < P.cols(); ++i) n += (!arm_only || P(2, i) > 1.0) && gt[static_cast<std::size_t>(i)] > min_m;
  return n;
}
}  // namespace

TEST(MapperArmTrailArm14, FixedCameraClearsTheArmsTrailWhileItMoves) {
  const sim::Scenario sc = sim::builtin_scenario("arm_workcell");
  sim::Simulator s(sc);
  Mapper m;
  int trail = 0, last_off = 0;
  for (int f = 0; f < sc.frames; ++f) {
    m.update(s.render_all(f));
    // From the 10th update on the camera is fixed (still over kFixedUpdates = 8 updates).
    if (f >= 10) trail += points_off(s, f, m, 0.03, true);
  }
  last_off = points_off(s, sc.frames - 1, m, 0.02, false);
  std::printf("arm_workcell: arm-region points > 3 cm off every surface, summed over frames 10-59: %d; "
              "all points > 2 cm off in the last frame: %d\n", trail, last_off);
  // The trail while the arm moves: no extra no-return update for a surface that moved away along its
  // normal (before: 2,840; with it: ~2,340).
  EXPECT_LE(trail, 2600);
  // The layer within the noise band of the current surface, snapped onto it (before: 1,070; with it: ~740).
  EXPECT_LE(last_off, 900);
}
