// The roadmap seed's lazy edge checks (chomp_seed.hpp): bisection levels, one field query per level
// for all edges being checked, neighbours certified by a checked state's slack, far spheres by their
// clearance at a checked state.
#include <cmath>
#include <limits>

#include "chomp_seed.hpp"
#include "idmp/plan/sphere_field.hpp"

namespace idmp::plan::detail {
namespace {
constexpr int kStrides[] = {16, 8, 4, 2, 1};
constexpr int kLevels = 5;
// A sphere is not queried when its bound from a checked state exceeds the rule by this much (m): the
// state's slack then still certifies two neighbours at the usual 4 cm steps.
constexpr double kSkipAbove_m = 0.08;
}  // namespace

EdgeChecker::EdgeChecker(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker, double step_m)
    : robot_(robot), field_(field), checker_(checker), step_m_(step_m) {}

int EdgeChecker::add(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Edge e;
  const std::vector<Eigen::VectorXd> d = densify(robot_, {a, b}, step_m_);
  e.states.assign(d.begin() + 1, d.end() - 1);
  e.travel_m = d.size() > 1 ? robot_.sphere_speed_bound_m_per_rad().dot((d[1] - d[0]).cwiseAbs()) : 0.0;
  e.slack.assign(e.states.size(), std::numeric_limits<double>::quiet_NaN());
  e.sphere_c.assign(e.states.size() * robot_.checked_spheres().size(), 0.0);
  if (e.states.empty()) e.verdict = Verdict::Clear;
  edges_.push_back(std::move(e));
  return static_cast<int>(edges_.size()) - 1;
}

bool EdgeChecker::certified(const Edge& e, std::size_t k) const {
  // Checked states carry slack > 0 (a state with slack <= 0 blocks the edge at once).
  for (std::size_t j = 0; j < e.slack.size(); ++j) {
    if (std::isnan(e.slack[j])) continue;
    const double steps = static_cast<double>(j > k ? j - k : k - j);
    if (e.slack[j] - steps * e.travel_m > 0) return true;
  }
  return false;
}

void EdgeChecker::check(const std::vector<int>& ids, bool stop_at_first_block) {
  const int S = robot_.num_spheres();
  const std::vector<int>& checked = robot_.checked_spheres();
  const std::size_t C = checked.size();
  const double half_step_m = 0.5 * step_m_;
  for (;;) {
    struct Todo {
      int edge;
      std::size_t k;
      Kinematics kin;
      Eigen::Matrix3Xd centers_W;
    };
    std::vector<Todo> todo;
    bool open = false;
    for (const int id : ids) {
      Edge& e = edges_[static_cast<std::size_t>(id)];
      if (e.verdict != Verdict::Unknown) continue;
      open = true;
      // The states of this edge's next level, from its middle outwards, that nothing certifies yet.
      const long m = static_cast<long>(e.states.size()), c = m / 2, stride = kStrides[e.level];
      for (long k = 0; k < m; ++k)
        if (std::labs(k - c) % stride == 0 && std::isnan(e.slack[static_cast<std::size_t>(k)]) &&
            !certified(e, static_cast<std::size_t>(k)))
          todo.push_back({id, static_cast<std::size_t>(k), {}, Eigen::Matrix3Xd(3, S)});
    }
    if (!open) return;
    // Sphere bounds from the edge's checked states; only the spheres they do not clear are queried.
    Eigen::Matrix3Xd pts(3, static_cast<Eigen::Index>(todo.size() * C));
    std::vector<std::size_t> slot;  // per (todo, sphere): index into pts, or npos
    std::vector<double> radius_m;   // per queried point: its sphere's radius (query_clearance_field's sign band)
    constexpr std::size_t kNone = static_cast<std::size_t>(-1);
    std::size_t n = 0;
    for (Todo& t : todo) {
      Edge& e = edges_[static_cast<std::size_t>(t.edge)];
      t.kin = robot_.forward(e.states[t.k]);
      robot_.sphere_centers(t.kin, t.centers_W);
      for (std::size_t s = 0; s < C; ++s) {
        double bound = -std::numeric_limits<double>::infinity();
        for (std::size_t j = 0; j < e.states.size(); ++j)
          if (!std::isnan(e.slack[j]))
            bound = std::max(bound, e.sphere_c[j * C + s] - static_cast<double>(j > t.k ? j - t.k : t.k - j) * e.travel_m);
        e.sphere_c[t.k * C + s] = bound;
        if (bound - half_step_m > kSkipAbove_m) {
          slot.push_back(kNone);
        } else {
          slot.push_back(n);
          radius_m.push_back(robot_.spheres()[static_cast<std::size_t>(checked[s])].radius_m);
          pts.col(static_cast<Eigen::Index>(n++)) = t.centers_W.col(checked[s]);
        }
      }
    }
    if (n > 0) {
      std::vector<double> d(n);
      query_clearance_field(field_, pts.leftCols(static_cast<Eigen::Index>(n)), radius_m, d, {});  // one query per level
      spheres_ += static_cast<long>(n);
      for (std::size_t i = 0; i < todo.size(); ++i)
        for (std::size_t s = 0; s < C; ++s)
          if (slot[i * C + s] != kNone)
            edges_[static_cast<std::size_t>(todo[i].edge)].sphere_c[todo[i].k * C + s] =
                d[slot[i * C + s]] - robot_.spheres()[static_cast<std::size_t>(checked[s])].radius_m;
    }
    queried_ += static_cast<long>(todo.size());
    for (Todo& t : todo) {
      Edge& e = edges_[static_cast<std::size_t>(t.edge)];
      double slack = std::numeric_limits<double>::infinity();
      for (std::size_t s = 0; s < C; ++s) slack = std::min(slack, e.sphere_c[t.k * C + s] - half_step_m);
      if (checker_) slack = std::min(slack, 0.5 * checker_->self_distance(t.kin));
      if (checker_ && !checker_->obstacles().empty()) slack = std::min(slack, checker_->static_clearance(t.centers_W) - half_step_m);
      if (!(slack > 0)) e.verdict = Verdict::Blocked;
      e.slack[t.k] = slack;
    }
    bool blocked = false;
    for (const int id : ids) {
      Edge& e = edges_[static_cast<std::size_t>(id)];
      blocked = blocked || e.verdict == Verdict::Blocked;
      // After the stride-1 level every state is checked or certified.
      if (e.verdict == Verdict::Unknown && ++e.level == kLevels) e.verdict = Verdict::Clear;
    }
    if (blocked && stop_at_first_block) return;
  }
}

std::vector<bool> clear_segments(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                 const std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>& segs, double step_m) {
  EdgeChecker ec(robot, field, checker, step_m);
  std::vector<int> ids;
  for (const auto& [a, b] : segs) ids.push_back(ec.add(a, b));
  ec.check(ids, false);
  std::vector<bool> ok;
  for (const int id : ids) ok.push_back(ec.verdict(id) == EdgeChecker::Verdict::Clear);
  return ok;
}

}  // namespace idmp::plan::detail
