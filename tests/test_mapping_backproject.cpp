// Back-projection (detail::backproject_downsample) against the plain reference of
// support/backproject_reference.hpp: same voxels, same order, and every coordinate of every centroid
// and normal equal bit for bit, on synthetic room frames with noise, holes, depth edges and a region
// beyond range; one and two cameras (opposite faces of the thin board), strides 1-4, the self filter,
// the plain union (no edge rejection), and any thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>
#include <vector>

#include "support/backproject_reference.hpp"
#include "support/depth_room.hpp"

using namespace idmp;

namespace {
bool bit_equal(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  return a.cols() == b.cols() && std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// The fits made on demand (the mapper's way, FramePoints::normal) against the reference, which fits every
// voxel's neighbourhood: every column's normal equal bit for bit. Returns how many columns the fit changed
// from the mean pixel normal (the lazy samples hold until asked).
std::size_t expect_lazy_same(std::span<const DepthFrame> frames, const detail::BackprojectParams& bp,
                             const detail::FramePoints& want) {
  detail::NormalHood hood;
  const detail::FramePoints lazy = detail::backproject_downsample(frames, bp, &hood);
  EXPECT_EQ(lazy.hood, &hood);
  EXPECT_TRUE(bit_equal(lazy.points_W, want.points_W));
  EXPECT_EQ(hood.size(), static_cast<std::size_t>(want.points_W.cols()));
  std::size_t changed = 0, wrong = 0;
  for (Eigen::Index j = 0; j < lazy.points_W.cols(); ++j) {
    const Eigen::Vector3d n = lazy.normal(j);
    wrong += std::memcmp(n.data(), want.normals_W.col(j).data(), sizeof(double) * 3) != 0;
    changed += n != lazy.normals_W.col(j);
  }
  EXPECT_EQ(wrong, 0u);
  return changed;
}

void expect_same(std::span<const DepthFrame> frames, const detail::BackprojectParams& bp) {
  const detail::FramePoints want = test::reference_backproject(frames, bp);
  const detail::FramePoints got = detail::backproject_downsample(frames, bp);
  ASSERT_GT(want.points_W.cols(), 100);
  ASSERT_EQ(got.points_W.cols(), want.points_W.cols());
  EXPECT_TRUE(bit_equal(got.points_W, want.points_W));
  EXPECT_TRUE(bit_equal(got.normals_W, want.normals_W));
  expect_lazy_same(frames, bp, want);
}

std::vector<DepthFrame> two_cameras() {
  // The two look at the thin board (x = 2.60-2.62) from both sides.
  return {test::room_frame(test::look_at({1.0, 1.2, 1.3}, {2.6, 1.0, 1.0}), 1),
          test::room_frame(test::look_at({4.3, 0.8, 1.2}, {2.6, 1.0, 1.0}), 2)};
}
}  // namespace

TEST(MappingBackproject, OneCameraMatchesReferenceAtEveryStride) {
  const std::vector<DepthFrame> f = {test::room_frame(test::look_at({0.6, 0.5, 1.5}, {3.5, 2.5, 0.6}), 7)};
  for (int stride = 1; stride <= 4; ++stride)
    for (double voxel : {0.02, 0.05}) {
      SCOPED_TRACE(testing::Message() << "stride " << stride << " voxel " << voxel);
      expect_same(f, {voxel, stride, 0.02, 0.0015});
    }
  expect_same(f, {0.05, 0, 0.02, 0.0015});  // auto stride
  for (double k : {1.0, 3.0}) expect_same(f, {0.02, 1, 0.02, 0.0015, {}, 0.0, 0, k});  // the mixed-pixel test
}

TEST(MappingBackproject, TwoCamerasKeepOppositeFacesAndMatchReference) {
  const std::vector<DepthFrame> f = two_cameras();
  expect_same(f, {0.02, 1, 0.02, 0.0015});
  expect_same(f, {0.05, 2, 0.02, 0.0015});
}

TEST(MappingBackproject, SelfFilterAndPlainUnionMatchReference) {
  const std::vector<DepthFrame> f = two_cameras();
  const std::vector<RobotSphere> robot = {{{2.0, 1.3, 0.8}, 0.3}, {{3.4, 2.6, 1.0}, 0.2}};
  expect_same(f, {0.03, 1, 0.02, 0.0015, robot, 0.03});
  expect_same(f, {0.02, 1, std::numeric_limits<double>::infinity(), 0.0});
  // The mask removes what it covers: fewer points than without it.
  EXPECT_LT(detail::backproject_downsample(f, {0.03, 1, 0.02, 0.0015, robot, 0.03}).points_W.cols(),
            detail::backproject_downsample(f, {0.03, 1, 0.02, 0.0015}).points_W.cols());
}

TEST(MappingBackproject, SmallImagesAndCornerRowsMatchReference) {
  // Images with fewer rows than bands, odd sizes and a camera near the room's corner (keys near 0).
  for (int h : {3, 7, 17})
    for (int w : {5, 33}) {
      SCOPED_TRACE(testing::Message() << w << " x " << h);
      const std::vector<DepthFrame> f = {test::room_frame(test::look_at({0.2, 0.2, 0.3}, {4.0, 3.0, 1.0}), 3, w, h, 0.1)};
      const detail::FramePoints want = test::reference_backproject(f, {0.02, 1, 0.02, 0.0015});
      const detail::FramePoints got = detail::backproject_downsample(f, {0.02, 1, 0.02, 0.0015});
      ASSERT_EQ(got.points_W.cols(), want.points_W.cols());
      EXPECT_TRUE(bit_equal(got.points_W, want.points_W));
      EXPECT_TRUE(bit_equal(got.normals_W, want.normals_W));
    }
}

TEST(MappingBackproject, ResultDoesNotDependOnTheThreadCount) {
  const std::vector<DepthFrame> f = two_cameras();
  detail::FramePoints one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = detail::backproject_downsample(f, {0.02, 1, 0.02, 0.0015});
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = detail::backproject_downsample(f, {0.02, 1, 0.02, 0.0015});
  }
  EXPECT_TRUE(bit_equal(one.points_W, two.points_W));
  EXPECT_TRUE(bit_equal(one.normals_W, two.normals_W));
}

TEST(MappingBackproject, LazyNeighbourhoodFitsEqualFittingEveryVoxel) {
  // The mapper fits a sample's neighbourhood only when it needs the normal; the fit must be the one the
  // reference makes for every voxel (and not the mean pixel normal the sample holds until then).
  for (double voxel : {0.02, 0.05}) {
    const std::vector<DepthFrame> f = two_cameras();
    const detail::BackprojectParams bp{voxel, 1, 0.02, 0.0015};
    const detail::FramePoints want = test::reference_backproject(f, bp);
    EXPECT_GT(expect_lazy_same(f, bp, want), static_cast<std::size_t>(want.points_W.cols() / 10));
  }
}

TEST(MappingBackproject, ReleasedTablesGiveTheSameSamples) {
  // The mapper frees the tables kept from call to call after each back-projection (release_backproject_tables):
  // the next call, with fresh tables, must give what it gives with the kept ones (and the reference), after a
  // larger scene (tables grown) and after a release with nothing kept.
  const std::vector<DepthFrame> big = two_cameras();
  const std::vector<DepthFrame> one = {test::room_frame(test::look_at({0.6, 0.5, 1.5}, {3.5, 2.5, 0.6}), 7)};
  const detail::BackprojectParams fine{0.02, 1, 0.02, 0.0015}, coarse{0.05, 0, 0.02, 0.0015};
  const detail::FramePoints want = test::reference_backproject(one, coarse);
  ASSERT_GT(want.points_W.cols(), 100);
  detail::backproject_downsample(big, fine);  // grows the kept tables
  const detail::FramePoints kept = detail::backproject_downsample(one, coarse);
  detail::backproject_downsample(big, fine);
  detail::release_backproject_tables();
  const detail::FramePoints released = detail::backproject_downsample(one, coarse);
  detail::release_backproject_tables();
  detail::release_backproject_tables();  // nothing kept: a no-op
  const detail::FramePoints again = detail::backproject_downsample(one, coarse);
  for (const detail::FramePoints* got : {&kept, &released, &again}) {
    EXPECT_TRUE(bit_equal(got->points_W, want.points_W));
    EXPECT_TRUE(bit_equal(got->normals_W, want.normals_W));
  }
}
