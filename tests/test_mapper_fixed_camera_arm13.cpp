// A fixed camera clears the trailing layer of an arm withdrawing against open space (issue 11, open
// background; perf/RESULTS.md section 58). The camera has not moved since the arm's points were mapped,
// so they are seen under the same pose error as then: the removal neighbourhood needs no pose tolerance
// (the ~8 px window beside the arm held the arm's own pixels). Exact
// ground truth from the simulator (the built-in arm_workcell scenario, fixed seeds).
#include <gtest/gtest.h>

#include <cstdio>

#include "idmp/mapper.hpp"
#include "idmp/sim/scenario.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_ghosts.hpp"

using namespace idmp;

namespace {
// Training points above the table and box (z > 1 m: only the arm reaches there) farther than max_m
// from every surface present at frame f.
int arm_ghosts(const sim::Simulator& s, int f, const Mapper& m, double max_m) {
  return test::points_off_surfaces(s, f, m, max_m, 1.0);
}
}  // namespace

TEST(MapperFixedCameraArm13, FixedCameraClearsTheTrailingLayerOfAWithdrawingArm) {
  const sim::Scenario sc = sim::builtin_scenario("arm_workcell");
  sim::Simulator s(sc);
  Mapper m;
  std::size_t removed = 0, inserted = 0;
  for (int f = 0; f < sc.frames; ++f) {
    const UpdateStats st = m.update(s.render_all(f));
    removed += st.removed, inserted += st.inserted;
  }
  const int last = sc.frames - 1;
  const int g2 = arm_ghosts(s, last, m, 0.02), g3 = arm_ghosts(s, last, m, 0.03);
  std::printf("arm_workcell, last frame: %d arm-region points > 2 cm, %d > 3 cm off every surface (%zu removed of %zu)\n",
              g2, g3, removed, inserted);
  // Before the fixed-camera rule: 101 and 13 (this branch: 82 and 7).
  EXPECT_LE(g2, 90);
  EXPECT_LE(g3, 9);
}
