// Bad input: NaN/Inf points name their index and change nothing; degenerate sets never crash.
#include <gtest/gtest.h>

#include <limits>

#include "idmp/distance_field.hpp"

using namespace idmp;

TEST(FieldBadInput, NonFiniteInsertNamesIndexAndInsertsNothing) {
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    DistanceField f;
    Eigen::Matrix3Xd p = Eigen::Matrix3Xd::Random(3, 20);
    p(1, 13) = bad;
    try {
      f.insert(p);
      FAIL() << "expected InvalidInput";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("[13]"), std::string::npos) << e.what();
    }
    EXPECT_EQ(f.num_points(), 0u);
  }
}

TEST(FieldBadInput, NonFiniteQueryNamesIndex) {
  DistanceField f;
  f.insert(Eigen::Matrix3Xd::Random(3, 50));
  f.refit();
  Eigen::Matrix3Xd q = Eigen::Matrix3Xd::Zero(3, 5);
  q(0, 3) = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> d(5);
  try {
    f.query(q, {d, {}, {}});
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("[3]"), std::string::npos) << e.what();
  }
  std::vector<double> wrong(4);
  EXPECT_THROW(f.query(q.leftCols(2), {wrong, {}, {}}), InvalidInput);
}

TEST(FieldBadInput, BadIdsRejectedAtomically) {
  DistanceField f;
  auto ids = f.insert(Eigen::Matrix3Xd::Random(3, 10));
  std::vector<PointId> rm = {ids[0], 12345};
  EXPECT_THROW(f.remove(rm), InvalidInput);
  EXPECT_EQ(f.num_points(), 10u);
  std::vector<PointId> dup = {ids[1], ids[1]};
  EXPECT_THROW(f.remove(dup), InvalidInput);
  EXPECT_EQ(f.num_points(), 10u);
}

TEST(FieldBadInput, EmptyCloudOnePointAndManyDuplicates) {
  DistanceField empty;
  empty.insert(Eigen::Matrix3Xd(3, 0));
  empty.refit();
  EXPECT_TRUE(std::isinf(empty.snapshot()->query_one(Eigen::Vector3d::Zero())));

  DistanceField one;
  one.insert(Eigen::Vector3d(0.1, 0.2, 0.3));
  one.refit();
  Eigen::Vector3d g;
  EXPECT_NEAR(one.snapshot()->query_one(Eigen::Vector3d(0.1, 0.2, 1.3), &g), 1.0, 1e-3);
  EXPECT_NEAR(g.z(), 1.0, 1e-4);  // kernel sums run in float

  DistanceField dup;
  Eigen::Matrix3Xd same(3, 10000);
  same.colwise() = Eigen::Vector3d(-0.4, 0.5, 0.2);
  dup.insert(same);
  const RefitStats st = dup.refit();
  EXPECT_EQ(st.train_points, 1u);
  const double d = dup.snapshot()->query_one(Eigen::Vector3d(-0.4, 0.5, 0.7), &g);
  EXPECT_NEAR(d, 0.5, 1e-3);
  EXPECT_TRUE(g.allFinite());
}

TEST(FieldBadInput, CollinearAndCoplanarLeavesDoNotCrash) {
  DistanceField f;
  Eigen::Matrix3Xd line(3, 200);
  for (int i = 0; i < 200; ++i) line.col(i) = Eigen::Vector3d(0.001 * i, 0, 0);  // denser than min spacing
  f.insert(line);
  f.refit();
  Eigen::Vector3d g;
  const double d = f.snapshot()->query_one(Eigen::Vector3d(0.1, 0.3, 0), &g);
  EXPECT_NEAR(d, 0.3, 0.01);
  EXPECT_TRUE(g.allFinite());
}

TEST(FieldBadInput, InvalidConfigIsRejected) {
  FieldConfig c;
  c.length_scale_m = -1;
  EXPECT_THROW(DistanceField{c}, InvalidInput);
  c = FieldConfig{};
  c.noise_var = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(DistanceField{c}, InvalidInput);
}
