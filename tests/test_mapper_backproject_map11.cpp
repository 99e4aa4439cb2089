// The SSE2 kernels of back-projection (backproject_row.hpp pass 1, backproject_kernel.hpp pass 2) against
// their plain scalar versions, and the voxel merge (voxel_accumulator.hpp merge_sorted) against a serial
// std::map merge: every output bit equal. The rows are random and adversarial: holes (0, NaN, beyond
// range), depth edges (flying and mixed pixels), equal-jump ties, rows at the image border, odd and even widths,
// strides 1-4 with every phase; the transforms use random rotations, far origins and points beyond the
// key range (clamped keys). A kernel that reorders one addition or mis-selects one neighbour fails.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstring>
#include <map>
#include <random>
#include <vector>

#include "backproject_row.hpp"
#include "voxel_accumulator.hpp"

using namespace idmp;
using namespace idmp::detail;

namespace {
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A depth row of width W: piecewise surfaces with noise, jumps, holes and out-of-range values.
std::vector<float> random_row(std::mt19937& g, int W) {
  std::uniform_real_distribution<float> U(0.f, 1.f);
  std::vector<float> r(static_cast<std::size_t>(W));
  float base = 0.5f + 3.f * U(g);
  for (int u = 0; u < W; ++u) {
    const float e = U(g);
    if (e < 0.05f) base = 0.5f + 3.f * U(g);  // a depth edge
    float z = base + 0.004f * (U(g) - 0.5f);
    if (e > 0.97f) z = 0.f;
    else if (e > 0.95f) z = std::numeric_limits<float>::quiet_NaN();
    else if (e > 0.93f) z = 9.f;      // beyond depth_max
    else if (e > 0.91f) z = 0.2f;     // nearer than depth_min
    else if (e > 0.89f && u > 0) z = r[static_cast<std::size_t>(u - 1)];  // exact ties of the two jumps
    else if (e > 0.86f) {  // a mixed pixel: a blend of this surface and the next
      const float next = 0.5f + 3.f * U(g);
      z = base + (next - base) * U(g);
      base = next;
    }
    r[static_cast<std::size_t>(u)] = z;
  }
  return r;
}

std::vector<float> near_row(std::mt19937& g, const std::vector<float>& row) {
  std::uniform_real_distribution<float> U(0.f, 1.f);
  std::vector<float> r = row;
  for (float& z : r) {
    const float e = U(g);
    z = e < 0.08f ? 0.f : e < 0.12f ? 0.5f + 3.f * U(g) : z + 0.004f * (U(g) - 0.5f);
  }
  return r;
}

void expect_rows_equal(const RowSamples& a, const RowSamples& b, std::size_t n, bool with_keys) {
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(same(a.px[i], b.px[i]) && same(a.py[i], b.py[i]) && same(a.pz[i], b.pz[i])) << "sample " << i;
    ASSERT_TRUE(same(a.nx[i], b.nx[i]) && same(a.ny[i], b.ny[i]) && same(a.nz[i], b.nz[i])) << "sample " << i;
    if (with_keys) {
      ASSERT_EQ(a.key[i], b.key[i]) << "sample " << i;
    }
  }
}
}  // namespace

TEST(MapperBackprojectKernelsMap11, PixelTestsAndTangentsEqualTheScalarCode) {
  std::mt19937 g(11);
  std::size_t kept = 0, paired = 0, total = 0;
  for (int W : {1, 2, 3, 7, 64, 65, 640}) {
    std::vector<double> xs(static_cast<std::size_t>(W));
    for (int u = 0; u < W; ++u) xs[static_cast<std::size_t>(u)] = (u - 0.5 * W) / 525.0;
    for (int trial = 0; trial < 40; ++trial) {
      // The neighbouring rows: the same surfaces with their own noise, holes and edges.
      const std::vector<float> row = random_row(g, W), up = near_row(g, row), down = near_row(g, row);
      const std::vector<float> up2 = near_row(g, up), down2 = near_row(g, down);  // rows v -+ 2 (mixed-pixel test)
      const bool has_up = trial % 5 != 1, has_down = trial % 5 != 2;
      const bool has_up2 = has_up && trial % 7 != 3, has_down2 = has_down && trial % 7 != 4;
      for (int stride = 1; stride <= 4; ++stride)
        for (int du0 = 0; du0 < stride; ++du0) {
          const RowInput in{row.data(), has_up ? up.data() : row.data(), has_down ? down.data() : row.data(), has_up, has_down,
                            0.1 * trial - 2.0, has_up ? 0.1 * trial - 2.002 : 0.0, has_down ? 0.1 * trial - 1.998 : 0.0,
                            xs.data(), W, stride, du0, 0.3, 4.0, 0.01 * (trial % 4), 0.006,
                            0.0015 * (trial % 3), trial % 3 != 0,  // the mixed-pixel test off, 1.5 and 3 sigma
                            has_up2 ? up2.data() : row.data(), has_down2 ? down2.data() : row.data(), has_up2, has_down2};
          RowSamples a, b;
          a.resize(static_cast<std::size_t>(W / stride + 1));
          b.resize(static_cast<std::size_t>(W / stride + 1));
          const std::size_t na = tangents_row(in, a), nb = tangents_row_scalar(in, b);
          ASSERT_EQ(na, nb) << "W " << W << " stride " << stride << " phase " << du0;
          expect_rows_equal(a, b, na, false);
          kept += na;
          total += static_cast<std::size_t>((W - du0 + stride - 1) / stride);
          for (std::size_t i = 0; i < na; ++i) paired += a.nx[i] != 0.0 || a.ny[i] != 0.0 || a.nz[i] != 0.0;
        }
    }
  }
  // The rows exercised every branch: kept and dropped pixels, with and without a tangent pair.
  EXPECT_GT(kept, total / 3);
  EXPECT_LT(kept, total - total / 20);
  EXPECT_GT(paired, kept / 3);
  EXPECT_LT(paired, kept);
}

TEST(MapperBackprojectKernelsMap11, TransformAndKeysEqualTheScalarCode) {
  std::mt19937 g(12);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Matrix3d R = Eigen::Quaterniond(U(g), U(g), U(g), U(g)).normalized().toRotationMatrix();
    const double far = trial % 3 == 0 ? 1e5 : 1.0;  // far from the origin: keys clamp at the range end
    const Eigen::Vector3d t(far * U(g), far * U(g), U(g));
    const double voxel = trial % 2 ? 0.02 : 0.05;
    const VoxelKeyFrame kf{Eigen::Vector3d(U(g), U(g), U(g)) * 3.0, 1.0 / voxel};
    const std::size_t n = 1 + static_cast<std::size_t>(trial * 7 % 97);
    RowSamples a;
    a.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      a.px[i] = 2 * U(g), a.py[i] = 2 * U(g), a.pz[i] = 0.5 + 3 * std::abs(U(g));
      const int kind = static_cast<int>(i % 4);  // zero normals, tiny ones, signed zeros, general
      a.nx[i] = kind == 0 ? 0.0 : kind == 1 ? 1e-160 * U(g) : kind == 2 ? -0.0 : U(g);
      a.ny[i] = kind == 0 ? 0.0 : kind == 1 ? 1e-160 * U(g) : U(g);
      a.nz[i] = kind == 0 ? -0.0 : U(g);
    }
    RowSamples b = a;
    transform_row(a, n, R, t, kf, static_cast<unsigned>(trial % 3));
    transform_row_scalar(b, n, R, t, kf, static_cast<unsigned>(trial % 3));
    expect_rows_equal(a, b, n, true);
  }
}

TEST(MapperBackprojectKernelsMap11, MergeEqualsASerialMapMerge) {
  std::mt19937 g(13);
  std::uniform_int_distribution<int> coord(0, 40), tag(0, 1);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const std::size_t T = 1 + static_cast<std::size_t>(trial % 9);
    std::vector<VoxelAccumulator> tables(T);
    std::map<std::uint64_t, VoxelSum> ref;  // the plain merge: table order, per key
    for (std::size_t t = 0; t < T; ++t) {
      tables[t].reset(64);
      const int adds = trial == 0 ? 0 : 50 + 300 * static_cast<int>(t % 3);
      for (int i = 0; i < adds; ++i) {
        const std::uint64_t key = (static_cast<std::uint64_t>(coord(g)) << 24 | static_cast<std::uint64_t>(coord(g)) << 12 |
                                   static_cast<std::uint64_t>(coord(g))) << 4 | static_cast<std::uint64_t>(tag(g));
        VoxelSum s;
        s.add(Eigen::Vector3d(U(g), U(g), U(g)), Eigen::Vector3d(U(g), U(g), U(g)));
        tables[t].add(key, s);
      }
      for (std::size_t i = 0; i < tables[t].size(); ++i) ref[tables[t].keys()[i]];
    }
    for (std::size_t t = 0; t < T; ++t)
      for (std::size_t i = 0; i < tables[t].size(); ++i) ref[tables[t].keys()[i]].add(tables[t].sums()[i]);
    // Reference output: per voxel (key above the tag), orientation groups in key order.
    std::vector<Eigen::Vector3d> want_p, want_n;
    for (auto it = ref.begin(); it != ref.end();) {
      std::vector<VoxelSum> groups;
      const std::uint64_t voxel = it->first >> 4;
      for (; it != ref.end() && it->first >> 4 == voxel; ++it) {
        std::size_t j = 0;
        while (j < groups.size() && groups[j].n.dot(it->second.n) < 0.0) ++j;
        if (j < groups.size()) groups[j].add(it->second);
        else groups.push_back(it->second);
      }
      for (const VoxelSum& s : groups) want_p.push_back(s.centroid()), want_n.push_back(s.normal());
    }
    MergeScratch m;
    Eigen::Matrix3Xd p, n;
    merge_sorted(std::span<const VoxelAccumulator>(tables.data(), T), 4, m, p, n);
    ASSERT_EQ(static_cast<std::size_t>(p.cols()), want_p.size()) << "trial " << trial;
    for (std::size_t i = 0; i < want_p.size(); ++i)
      for (int a = 0; a < 3; ++a) {
        ASSERT_TRUE(same(p(a, static_cast<Eigen::Index>(i)), want_p[i][a])) << "trial " << trial << " voxel " << i;
        ASSERT_TRUE(same(n(a, static_cast<Eigen::Index>(i)), want_n[i][a])) << "trial " << trial << " voxel " << i;
      }
  }
}

TEST(MapperBackprojectKernelsMap11, MergeTakesAKeyEqualToTheEndMarker) {
  // A key of all ones (the merge's internal end marker) is still an ordinary voxel, also when another
  // table has run out before it.
  std::vector<VoxelAccumulator> tables(3);
  VoxelSum s, s2;
  s.add(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, 0, 1));
  s2.add(Eigen::Vector3d(3, 2, 1), Eigen::Vector3d(0, 0, 1));
  const std::uint64_t all_ones = ~std::uint64_t{0};
  tables[0].add(5 << 4, s);
  tables[0].add(all_ones, s);
  tables[1].add(7 << 4, s2);
  tables[2].add(all_ones, s2);
  MergeScratch m;
  Eigen::Matrix3Xd p, n;
  merge_sorted(std::span<const VoxelAccumulator>(tables.data(), 3), 4, m, p, n);
  ASSERT_EQ(p.cols(), 3);
  EXPECT_EQ(p.col(0), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(p.col(1), Eigen::Vector3d(3, 2, 1));
  EXPECT_EQ(p.col(2), Eigen::Vector3d(2, 2, 2));  // tables 0 and 2 only
  EXPECT_EQ(n.col(2), Eigen::Vector3d(0, 0, 1));
}
