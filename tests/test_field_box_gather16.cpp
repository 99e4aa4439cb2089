// The leaf fits' neighbour gather (field/box_gather.hpp, session 16): the SIMD unit's chunked loop must
// keep the same points, in the same order, with the same float offsets and row sums as the scalar loop
// it replaced in leaf_fit.cpp (both paths: AVX-512 compress stores where built, and the portable loop) (box distance in double, then put_if), bit for bit. Counts around the
// chunk size, points on the cut (r2 set to one point's own box distance, so '<' for '<=' drops it),
// inside the box and far away, and appending after earlier entries (n0 > 0).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstring>
#include <random>
#include <vector>

#include "field/box_gather.hpp"

namespace idmp::detail {
namespace {

double ref_box_dist2(const Eigen::Vector3d& d, double half) {
  const double ax = std::max(std::abs(d.x()) - half, 0.0), ay = std::max(std::abs(d.y()) - half, 0.0),
               az = std::max(std::abs(d.z()) - half, 0.0);
  return ax * ax + ay * ay + az * az;
}

struct Out {
  std::vector<float> x, y, z;
  std::vector<double> rs;
  std::size_t n = 0;
};

// The loop leaf_fit.cpp ran before (SoA::put_if after a box_dist2 test).
void reference(const std::vector<Eigen::Vector3d>& pts, const std::vector<double>* rs, const Eigen::Vector3d& o, double half,
               double r2, Out& out) {
  for (std::size_t j = 0; j < pts.size(); ++j) {
    const Eigen::Vector3d d = pts[j] - o;
    if (rs) out.rs[out.n] = (*rs)[j];
    out.x[out.n] = static_cast<float>(d.x()), out.y[out.n] = static_cast<float>(d.y()), out.z[out.n] = static_cast<float>(d.z());
    out.n += ref_box_dist2(d, half) <= r2;
  }
}

bool same_bits(const Out& a, const Out& b, bool rs) {
  if (a.n != b.n) return false;
  for (std::size_t i = 0; i < a.n; ++i) {
    if (std::memcmp(&a.x[i], &b.x[i], 4) || std::memcmp(&a.y[i], &b.y[i], 4) || std::memcmp(&a.z[i], &b.z[i], 4)) return false;
    if (rs && std::memcmp(&a.rs[i], &b.rs[i], 8)) return false;
  }
  return true;
}

TEST(FieldBoxGather16, KeepsTheScalarLoopsPointsAndBits) {
  std::mt19937 rng(16);
  const Eigen::Vector3d o(1.275, -0.325, 0.825);  // a 5 cm-style leaf centre, off the origin
  const double half = 0.15;
  std::uniform_real_distribution<double> u(-0.6, 0.6), w(0.5, 3.0);
  std::size_t on_cut = 0, kept = 0, dropped = 0;
  for (std::size_t count : {0, 1, 7, 63, 64, 65, 128, 129, 300}) {
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<Eigen::Vector3d> pts(count);
      std::vector<double> rs(count);
      for (std::size_t i = 0; i < count; ++i) pts[i] = o + Eigen::Vector3d(u(rng), u(rng), u(rng)), rs[i] = w(rng);
      // The cut at one point's own box distance (that point and any equal one on it), or a fixed radius.
      double r2 = 0.09;
      if (count > 0 && trial % 2 == 0) {
        const std::size_t k = rng() % count;
        r2 = ref_box_dist2(pts[k] - o, half);
        if (r2 == 0.0) r2 = 0.01;
        else ++on_cut;
      }
      for (bool with_rs : {false, true}) {
        const std::size_t n0 = static_cast<std::size_t>(trial % 3);  // entries already there
        Out ref, got;
        for (Out* s : {&ref, &got}) {
          s->x.assign(n0 + count + kBoxGatherSlack, -1.f), s->y = s->x, s->z = s->x;
          s->rs.assign(n0 + count + kBoxGatherSlack, -1.0);
          s->n = n0;
        }
        reference(pts, with_rs ? &rs : nullptr, o, half, r2, ref);
        const BoxGatherArgs args{{o.x(), o.y(), o.z()}, half, r2};
        for (bool portable : {false, true}) {
          Out g = got;
          auto* f = portable ? &gather_near_box_portable : &gather_near_box;
          g.n = f(args, count ? pts.front().data() : nullptr, count, with_rs ? rs.data() : nullptr, g.x.data(), g.y.data(),
                  g.z.data(), with_rs ? g.rs.data() : nullptr, n0);
          ASSERT_TRUE(same_bits(ref, g, with_rs)) << "count " << count << " trial " << trial << " rs " << with_rs
                                                  << " portable " << portable << ": n " << g.n << " vs " << ref.n;
        }
        kept += ref.n - n0, dropped += n0 + count - ref.n;
      }
    }
  }
  // The cases the test is there for did occur.
  EXPECT_GT(on_cut, 100u);
  EXPECT_GT(kept, 1000u);
  EXPECT_GT(dropped, 1000u);
}

}  // namespace
}  // namespace idmp::detail
