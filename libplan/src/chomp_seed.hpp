#pragma once
// The roadmap seed's batched edge checks (chomp_edges.cpp), declared here so that the tests can compare
// them with checking every state (private to libplan).
#include <utility>
#include <vector>

#include "idmp/field_snapshot.hpp"
#include "idmp/plan/collision.hpp"
#include "idmp/plan/robot_model.hpp"

namespace idmp::plan::detail {

/// Lazy edge checks for the roadmap. An edge (a, b) is clear when every interior state of
/// densify(robot, {a, b}, step_m) keeps every checked sphere more than step_m / 2 clear in the field,
/// without self-collision (checker's capsules) or contact with the checker's static obstacles.
/// States are checked by bisection from each edge's middle (strides 16, 8, 4, 2, 1), one field query
/// per level for all edges being checked; a checked state's slack (how far it is from failing, as
/// sphere travel: the field is 1-Lipschitz and capsule gaps change at most twice as fast) certifies
/// its neighbours without a query. Within a queried state, a sphere whose clearance at a checked state
/// of the same edge bounds it far above the rule is not queried either (its bound stands in). The
/// verdict is the same as checking every state; an edge's progress is kept between calls, so a lazy
/// search that stops at the first blocked edge loses nothing.
///
/// Thread safety: not thread-safe (one search); reads the field, robot and checker only.
class EdgeChecker {
 public:
  enum class Verdict { Unknown, Clear, Blocked };
  EdgeChecker(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker, double step_m);
  int add(const Eigen::VectorXd& a, const Eigen::VectorXd& b);  ///< a new edge; returns its id
  /// Checks these edges level by level until each is resolved; with stop_at_first_block, returns after
  /// the first level at which one of them is found blocked (the others stay Unknown or Clear).
  void check(const std::vector<int>& ids, bool stop_at_first_block);
  Verdict verdict(int id) const { return edges_[static_cast<std::size_t>(id)].verdict; }
  long states_queried() const { return queried_; }   ///< states checked so far
  long spheres_queried() const { return spheres_; }  ///< sphere centres sent to the field so far

 private:
  struct Edge {
    std::vector<Eigen::VectorXd> states;  // interior states (the ends are checked roadmap nodes)
    std::vector<double> slack;            // per state: a lower bound (> 0 once checked), NaN while unchecked
    std::vector<double> sphere_c;         // per state x checked sphere: clearance or a lower bound of it
    double travel_m = 0;                  // sphere travel between consecutive states
    int level = 0;                        // next bisection level
    Verdict verdict = Verdict::Unknown;
  };
  bool certified(const Edge& e, std::size_t k) const;
  const RobotModel& robot_;
  const FieldSnapshot& field_;
  const CollisionChecker* checker_;
  double step_m_;
  std::vector<Edge> edges_;
  long queried_ = 0, spheres_ = 0;
};

/// For each segment: EdgeChecker's verdict (all of them resolved), true if clear.
std::vector<bool> clear_segments(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                 const std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>& segs, double step_m);

}  // namespace idmp::plan::detail
