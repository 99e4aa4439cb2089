// A fixed camera and an arm moving against open space (issue 11, open background; perf/RESULTS.md
// section 63): the trailing layer the arm leaves behind in every frame, not only at the end. Exact ground
// truth from the simulator (the built-in arm_workcell scenario, fixed seeds).
#include <gtest/gtest.h>

#include <cstdio>

#include "idmp/mapper.hpp"
#include "idmp/sim/scenario.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_ghosts.hpp"

using namespace idmp;

namespace {
// Only the arm reaches above z = 1 m (the table and box are lower).
constexpr double kArmOnlyAbove_m = 1.0;
}  // namespace

TEST(MapperArmTrailArm14, FixedCameraClearsTheArmsTrailWhileItMoves) {
  const sim::Scenario sc = sim::builtin_scenario("arm_workcell");
  sim::Simulator s(sc);
  Mapper m;
  int trail = 0, last_off = 0;
  for (int f = 0; f < sc.frames; ++f) {
    m.update(s.render_all(f));
    // From the 10th update on the camera is fixed (still over kFixedUpdates = 8 updates).
    if (f >= 10) trail += test::points_off_surfaces(s, f, m, 0.03, kArmOnlyAbove_m);
  }
  last_off = test::points_off_surfaces(s, sc.frames - 1, m, 0.02);
  std::printf("arm_workcell: arm-region points > 3 cm off every surface, summed over frames 10-59: %d; "
              "all points > 2 cm off in the last frame: %d\n", trail, last_off);
  // The trail while the arm moves: no extra no-return update for a surface that moved away along its
  // normal (before: 2,840; with it: ~2,340).
  EXPECT_LE(trail, 2600);
  // The layer within the noise band of the current surface, snapped onto it (before: 1,070; with it: ~740).
  EXPECT_LE(last_off, 900);
}
