// FieldConfig::refit_move_tol_m: moves within the tolerance of a point's fitted position refit nothing,
// the field then equals an exact field of the fitted positions (each within the tolerance of its
// point), and a move beyond it is refitted like any change.
#include <gtest/gtest.h>

#include <random>

#include "field/field_access.hpp"
#include "idmp/distance_field.hpp"
#include "support/eval.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {

double worst_difference(const DistanceField& a, const DistanceField& b) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.6);
  Eigen::Matrix3Xd q(3, 1500);
  for (Eigen::Index i = 0; i < q.cols(); ++i) q.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  std::vector<double> da(q.cols()), db(q.cols());
  a.query(q, {da, {}, {}});
  b.query(q, {db, {}, {}});
  double worst = 0;
  for (Eigen::Index i = 0; i < q.cols(); ++i) worst = std::max(worst, std::abs(da[i] - db[i]));
  return worst;
}

// Random walk: every point (of only, when given) takes a step of step_m in a random direction per round;
// each round is refit.
// Returns the fitted leaves summed over the rounds and fills the reference fitted positions: a point's
// reference is reset to where it is whenever it strays beyond tol_m of it or leaves its leaf.
struct Walk {
  std::size_t fitted = 0;
  std::vector<Eigen::Vector3d> now, fit;
};
Walk walk(DistanceField& f, const std::vector<PointId>& ids, const Eigen::Matrix3Xd& start, double tol_m,
          double step_m, int rounds, const std::vector<char>* only = nullptr) {
  const PointStore& store = detail::FieldAccess::store(f);
  Walk w;
  for (Eigen::Index i = 0; i < start.cols(); ++i) w.now.push_back(start.col(i)), w.fit.push_back(start.col(i));
  std::mt19937 rng(17);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int r = 0; r < rounds; ++r) {
    Eigen::Matrix3Xd to(3, start.cols());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      if (!only || (*only)[i]) w.now[i] += step_m * dir;
      to.col(static_cast<Eigen::Index>(i)) = w.now[i];
      const bool strayed = (w.now[i] - w.fit[i]).norm() > tol_m;
      if (strayed || store.leaf_of(w.now[i]) != store.leaf_of(w.fit[i])) w.fit[i] = w.now[i];
    }
    f.move(ids, to);
    w.fitted += f.refit().fitted_leaves;
  }
  return w;
}
}  // namespace

TEST(FieldRefitTol, SmallMovesKeepFittedPositionsWithinTolerance) {
  const Eigen::Matrix3Xd pts = sphere_and_box_points();
  FieldConfig cfg;
  cfg.refit_move_tol_m = 0.25 * cfg.resolution_m;  // 5 mm
  DistanceField f(cfg);
  const std::vector<PointId> ids = f.insert(pts);
  f.refit();
  const Walk w = walk(f, ids, pts, cfg.refit_move_tol_m, 0.0012, 12);
  const PointStore& store = detail::FieldAccess::store(f);
  int pending = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    // Where the point is now is what the store reports; the fits see the reference position.
    EXPECT_EQ(store.position(ids[i]), w.now[i]);
    EXPECT_LE((store.fitted_position(ids[i]) - w.fit[i]).norm(), 1e-9) << "point " << i;
    EXPECT_LE((store.fitted_position(ids[i]) - store.position(ids[i])).norm(), cfg.refit_move_tol_m + 1e-9);
    pending += w.fit[i] != w.now[i];
  }
  EXPECT_GT(pending, static_cast<int>(ids.size()) / 4);  // the tolerance actually held moves back
  // The field is exactly a field of the fitted positions.
  FieldConfig exact_cfg = cfg;
  exact_cfg.refit_move_tol_m = 0.0;
  DistanceField ref(exact_cfg);
  ref.insert(to_matrix(w.fit));
  ref.refit();
  EXPECT_LE(worst_difference(f, ref), 1e-5);
  EXPECT_EQ(f.snapshot()->num_training_points(), ref.snapshot()->num_training_points());
  // And it stays within reach of a field of the true positions: each point lags by <= 5 mm.
  DistanceField truth(exact_cfg);
  truth.insert(to_matrix(w.now));
  truth.refit();
  EXPECT_LE(worst_difference(f, truth), 2.0 * cfg.refit_move_tol_m);
}

TEST(FieldRefitTol, FewerLeavesFittedThanExactRefits) {
  const Eigen::Matrix3Xd pts = sphere_and_box_points();
  FieldConfig tol_cfg;
  tol_cfg.refit_move_tol_m = 0.25 * tol_cfg.resolution_m;
  FieldConfig exact_cfg = tol_cfg;
  exact_cfg.refit_move_tol_m = 0.0;
  DistanceField a(tol_cfg), b(exact_cfg);
  const std::vector<PointId> ia = a.insert(pts), ib = b.insert(pts);
  a.refit();
  b.refit();
  // Only points at least 1 cm inside their leaf walk (6 steps of 1.2 mm never leave it): a move to
  // another leaf is always a change.
  const double L = a.leaf_size_m();
  std::vector<char> deep(ia.size(), 0);
  int n_deep = 0;
  for (Eigen::Index i = 0; i < pts.cols(); ++i) {
    const Eigen::Vector3d r = pts.col(i) / L - (pts.col(i) / L).array().floor().matrix();
    deep[static_cast<std::size_t>(i)] = (r.minCoeff() * L > 0.01 && (1.0 - r.maxCoeff()) * L > 0.01);
    n_deep += deep[static_cast<std::size_t>(i)];
  }
  ASSERT_GT(n_deep, 100);
  const std::size_t fitted_tol = walk(a, ia, pts, tol_cfg.refit_move_tol_m, 0.0012, 6, &deep).fitted;
  const std::size_t fitted_exact = walk(b, ib, pts, 0.0, 0.0012, 6, &deep).fitted;
  EXPECT_GT(fitted_exact, 0u);
  // Moves of up to 7.2 mm: most stay within 5 mm of where they were fitted.
  EXPECT_LT(fitted_tol * 2, fitted_exact);
}

TEST(FieldRefitTol, MoveBeyondToleranceIsRefitted) {
  const Eigen::Matrix3Xd pts = sphere_and_box_points();
  FieldConfig cfg;
  cfg.refit_move_tol_m = 0.25 * cfg.resolution_m;
  DistanceField f(cfg);
  const std::vector<PointId> ids = f.insert(pts);
  f.refit();
  // 3 mm: within the tolerance, nothing refits and the field stays as it was.
  const std::vector<PointId> one{ids[40]};
  Eigen::Matrix3Xd to = pts.col(40) + Eigen::Vector3d(0.003, 0, 0);
  f.move(one, to);
  EXPECT_EQ(f.refit().fitted_leaves, 0u);
  // 3 mm more, 6 mm from the fitted position: refitted at once, the field equals an exact one.
  to = pts.col(40) + Eigen::Vector3d(0.006, 0, 0);
  f.move(one, to);
  EXPECT_GT(f.refit().fitted_leaves, 0u);
  Eigen::Matrix3Xd moved = pts;
  moved.col(40) = to;
  FieldConfig exact_cfg = cfg;
  exact_cfg.refit_move_tol_m = 0.0;
  DistanceField ref(exact_cfg);
  ref.insert(moved);
  ref.refit();
  EXPECT_LE(worst_difference(f, ref), 1e-5);
  // Removing a point whose move is pending refits from its fitted position's neighbourhood as well.
  f.move(one, Eigen::Matrix3Xd(pts.col(40) + Eigen::Vector3d(0.008, 0, 0)));
  f.remove(one);
  EXPECT_GT(f.refit().fitted_leaves, 0u);
  Eigen::Matrix3Xd rest(3, pts.cols() - 1);
  rest << pts.leftCols(40), pts.rightCols(pts.cols() - 41);
  DistanceField ref2(exact_cfg);
  ref2.insert(rest);
  ref2.refit();
  EXPECT_LE(worst_difference(f, ref2), 1e-5);
}

TEST(FieldRefitTol, InvalidToleranceIsOneLineError) {
  for (double bad : {-0.001, 0.011, std::nan("")}) {
    FieldConfig cfg;
    cfg.refit_move_tol_m = bad;  // default resolution 2 cm: at most 1 cm
    try {
      DistanceField f(cfg);
      ADD_FAILURE() << "accepted refit_move_tol_m = " << bad;
    } catch (const InvalidInput& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("refit_move_tol_m"), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}
