// A fixed camera defers a sample that looks like a noise tail (lighter than a voxel of the same surface
// along its ray) until it recurs in the next update (fusion.hpp TailDeferrals). What that must not cost:
// a new object laid on a table is mapped in the first update that shows it, and a thin rod in front of a
// wall is mapped one update later and then kept. Scored against the simulator's exact geometry with
// and without the new part; fixed seeds.
#include <gtest/gtest.h>

#include <cstdio>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

namespace idmp {
namespace {
using test::at;
using test::camera;
using test::jump;

constexpr int kAppears = 20;  // the frame the new part first shows in (the camera is fixed from frame 8 on)

// Training points on the new part at `frame`: within on_m of the scene with it, and more than off_m
// from the scene as it was before it appeared.
std::size_t points_on_new_part(const sim::Simulator& s, const Mapper& m, int frame, double on_m,
                               double off_m) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::vector<double> with(static_cast<std::size_t>(P.cols())), before(with.size());
  s.ground_truth(frame, P, with);
  s.ground_truth(kAppears - 1, P, before);
  std::size_t n = 0;
  for (std::size_t i = 0; i < with.size(); ++i) n += with[i] < on_m && before[i] > off_m;
  return n;
}

struct Counts {
  std::size_t first = 0, second = 0, settled = 0, late = 0;  // at kAppears, +1, +10, +25
};

Counts run(sim::Scenario sc) {
  sc.frames = kAppears + 26;
  sim::Simulator s(sc);
  Mapper m;
  Counts c;
  for (int f = 0; f < sc.frames; ++f) {
    m.update(s.render_all(f));
    const double on = 0.006, off = 0.009;
    if (f == kAppears) c.first = points_on_new_part(s, m, f, on, off);
    if (f == kAppears + 1) c.second = points_on_new_part(s, m, f, on, off);
    if (f == kAppears + 10) c.settled = points_on_new_part(s, m, f, on, off);
    if (f == kAppears + 25) c.late = points_on_new_part(s, m, f, on, off);
  }
  return c;
}

TEST(MapperTailDeferral, ABoardLaidOnTheTableIsMappedInTheFirstUpdateThatShowsIt) {
  sim::Scenario sc;
  sc.objects.push_back({"floor", sim::PlaneShape{1.5, 1.5}, sim::Motion::fixed(at({0, 0, 0}))});
  sc.objects.push_back({"table", sim::BoxShape{{0.4, 0.3, 0.02}}, sim::Motion::fixed(at({0.2, 0.3, 0.7}))});
  // 3 cm thick, its top 3 cm above the table's: within the noise band plus a voxel (4 cm) of the table.
  const double dt = sim::Scenario::kDefaultDt_s;
  sc.objects.push_back({"board", sim::BoxShape{{0.1, 0.08, 0.015}},
                        jump({0.2, 0.3, -3.0}, {0.25, 0.35, 0.735}, kAppears * dt)});
  sim::SimCamera cam = camera({-1.2, -1.0, 1.5}, {0.1, 0.3, 0.3}, 0.001, 43, 640, 480);
  cam.noise_sigma_per_m2 = 0.0015;
  sc.cameras.push_back(cam);
  const Counts c = run(sc);
  std::printf("board: %zu points on it in the first update, %zu in the second, %zu settled, %zu late\n",
              c.first, c.second, c.settled, c.late);
  ASSERT_GT(c.settled, 40u);  // ~80 voxels of its top (20 x 16 cm at 2 cm), seen obliquely
  EXPECT_GE(static_cast<double>(c.first), 0.8 * static_cast<double>(c.settled));
  EXPECT_GE(static_cast<double>(c.late), 0.9 * static_cast<double>(c.settled));
}

TEST(MapperTailDeferral, AThinRodInFrontOfAWallIsMappedAndKept) {
  sim::Scenario sc;
  sc.objects.push_back({"wall", sim::BoxShape{{0.8, 0.02, 0.8}}, sim::Motion::fixed(at({0, 1.5, 0.8}))});
  // A 6 mm rod 3 cm in front of the wall: 2 pixels wide at 1.5 m, so its voxels are lighter than the
  // wall's behind them along the ray and look like the wall's noise tail to the deferral.
  const double dt = sim::Scenario::kDefaultDt_s;
  sc.objects.push_back(
      {"rod", sim::CapsuleShape{0.003, 0.25}, jump({0, 1.45, -3.0}, {0.05, 1.45, 0.8}, kAppears * dt)});
  sim::SimCamera cam = camera({0.0, 0.0, 0.9}, {0.0, 1.5, 0.8}, 0.001, 44, 640, 480);
  cam.noise_sigma_per_m2 = 0.0015;
  sc.cameras.push_back(cam);
  const Counts c = run(sc);
  std::printf("rod: %zu points on it in the first update, %zu in the second, %zu settled, %zu late\n",
              c.first, c.second, c.settled, c.late);
  ASSERT_GT(c.settled, 15u);  // 50 cm of rod at 2 cm
  EXPECT_GE(static_cast<double>(c.second), 0.8 * static_cast<double>(c.settled));
  EXPECT_GE(static_cast<double>(c.late), 0.9 * static_cast<double>(c.settled));
}

}  // namespace
}  // namespace idmp
