// idmp.plan: libplan's robot models, planners and batch clearance with numpy in/out. Planner settings
// go through libplan's JSON visitor (apply_plan_config_json), so Python sets exactly the keys
// `idmp plan --config` does, with the same one-line errors for unknown keys and bad values.
#include <ompl/util/Console.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <idmp/plan/plan_config.hpp>
#include <idmp/plan/planner.hpp>
#include <idmp/plan/sphere_field.hpp>

#include <cmath>
#include <limits>

#include "bindings.hpp"
#include "convert.hpp"
#include "plan_convert.hpp"
#include "py_objects.hpp"

namespace idmp_py {
namespace {
using idmp::plan::PlanRequest;
using idmp::plan::PlanResult;
using idmp::plan::RobotModel;

constexpr const char* kPlanDoc =
    R"(plan(field, robot, start, goal, *, planner='chomp', config=None, base=None) -> PlanResult

Plans from start to goal (joint vectors, radians) on the map `field` (an idmp.Mapper, idmp.DistanceField
or idmp.Snapshot; a Mapper or DistanceField is planned on its snapshot at the call).
  robot:   an idmp.plan.Robot or a model name ('ur5', 'panda').
  planner: 'chomp' | 'reactive' | 'rrtconnect'.
  config:  dict of planner keys, nested like `idmp plan --config` JSON ({'chomp': {...}, 'ompl': {...},
           'reactive': {...}, 'interactive': {...}, 'reactive_max_steps': N, ...}; see default_config()).
           Unknown keys and bad values: ValueError naming the key.
  base:    robot base pose in the world for this plan (x, y, z[, roll, pitch, yaw]) or a 4x4; None = robot.base.
A start or goal in collision is a failed result with the reason, not an exception. ValueError for a
start/goal of the wrong length, NaN or outside the joint limits. Releases the GIL while planning.)";

constexpr const char* kClearanceDoc = R"(clearance(field, robot, q, *, per_sphere=False, base=None) -> ndarray

Field clearance (signed distance of each sphere centre minus its radius, metres) of a batch of
configurations q, (N, dof) or one (dof,) vector, in ONE field query. Returns the minimum over the
spheres checked against the world (robot.checked_spheres), shape (N,) (or a float for one vector);
per_sphere=True returns (N, S) with +inf for spheres fixed by the mount. Releases the GIL.)";

struct PyPlanResult {
  PlanResult r;
  int dof = 0;
};

py::object clearance(const py::object& field, const py::object& robot_obj, const py::object& q_obj,
                     bool per_sphere, const py::object& base) {
  const auto snap = snapshot_of(field, "field");
  const RobotModel robot = robot_for_call(robot_obj, base);
  const auto arr = DoubleArray::ensure(q_obj);
  const bool single = arr && arr.ndim() == 1;
  const std::vector<Eigen::VectorXd> qs = single
                                              ? std::vector<Eigen::VectorXd>{joint_vector(q_obj, robot, "q")}
                                              : configurations(q_obj, robot, "q");
  idmp::plan::SphereBatch batch;
  {
    py::gil_scoped_release release;
    if (!qs.empty()) idmp::plan::evaluate_spheres(robot, *snap, qs, false, batch);
  }
  const auto n = static_cast<py::ssize_t>(qs.size());
  if (per_sphere) {
    const auto S = static_cast<py::ssize_t>(robot.num_spheres());
    py::array_t<double> out({n, S});
    std::copy(batch.clearance_m.begin(), batch.clearance_m.end(), out.mutable_data());
    if (single) return out[py::int_(0)];
    return out;
  }
  py::array_t<double> out(n);
  for (py::ssize_t k = 0; k < n; ++k) out.mutable_at(k) = batch.min_clearance(static_cast<int>(k));
  if (single) return py::float_(out.at(0));
  return out;
}

PyPlanResult run_plan(const py::object& field, const py::object& robot_obj, const py::object& start,
                      const py::object& goal, const std::string& planner, const py::object& config,
                      const py::object& base) {
  const auto snap = snapshot_of(field, "field");
  const RobotModel robot = robot_for_call(robot_obj, base);
  PlanRequest req;
  req.planner = idmp::plan::planner_from_string(planner);
  req.start_rad = joint_vector(start, robot, "start");
  req.goal_rad = joint_vector(goal, robot, "goal");
  if (!config.is_none()) apply_plan_config_dict(req, config);
  PyPlanResult out;
  out.dof = robot.dof();
  py::gil_scoped_release release;
  out.r = idmp::plan::plan(robot, *snap, req);
  return out;
}

py::array_t<double> trajectory_array(const PyPlanResult& p) {
  py::array_t<double> a({static_cast<py::ssize_t>(p.r.q_rad.size()), static_cast<py::ssize_t>(p.dof)});
  for (std::size_t i = 0; i < p.r.q_rad.size(); ++i)
    for (int j = 0; j < p.dof; ++j) a.mutable_at(static_cast<py::ssize_t>(i), j) = p.r.q_rad[i][j];
  return a;
}

}  // namespace

void bind_plan(py::module_& root) {
  // Failures are reported in PlanResult.reason; OMPL's informational lines would only be noise.
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  py::module_ m = root.def_submodule(
      "plan",
      "libplan from Python: robot models (ur5, panda), CHOMP / reactive / RRTConnect planning on an idmp "
      "map,\n"
      "batch clearance of configurations, and robot spheres for the mapper's self-filter\n"
      "(Mapper.update(..., robot_spheres=robot.spheres(q))). Joint values are radians, lengths metres, the\n"
      "world frame is the map's. Bad input raises ValueError naming the argument.");
  bind_robot(m);

  py::class_<PyPlanResult>(m, "PlanResult",
                           "Outcome of plan(): a timed joint trajectory and how it was obtained.")
      .def_property_readonly(
          "success", [](const PyPlanResult& p) { return p.r.success; },
          "Reached the goal with clearance > 0 everywhere, no self or static collision.")
      .def_property_readonly(
          "reason", [](const PyPlanResult& p) { return p.r.reason; },
          "Empty on success; else one line: which sphere collides at start/goal, or which limit ran out.")
      .def_property_readonly("trajectory", &trajectory_array, "(N, dof) joint waypoints, radians.")
      .def_property_readonly(
          "t_s",
          [](const PyPlanResult& p) {
            return py::array_t<double>(static_cast<py::ssize_t>(p.r.t_s.size()), p.r.t_s.data());
          },
          "(N,) time stamps, seconds (velocity limits respected).")
      .def_property_readonly(
          "min_clearance_m", [](const PyPlanResult& p) { return p.r.min_clearance_m; },
          "Field clearance over the interpolated trajectory (checked spheres).")
      .def_property_readonly("planning_ms", [](const PyPlanResult& p) { return p.r.planning_ms; })
      .def_property_readonly("iterations", [](const PyPlanResult& p) { return p.r.iterations; })
      .def_property_readonly("replans", [](const PyPlanResult& p) { return p.r.replans; })
      .def_property_readonly("checked_spheres", [](const PyPlanResult& p) { return p.r.checked_spheres; })
      .def("__bool__", [](const PyPlanResult& p) { return p.r.success; })
      .def("__repr__", [](const PyPlanResult& p) {
        return "idmp.plan.PlanResult(success=" + std::string(p.r.success ? "True" : "False") +
               ", waypoints=" + std::to_string(p.r.q_rad.size()) +
               ", min_clearance_m=" + std::to_string(p.r.min_clearance_m) +
               (p.r.success ? "" : ", reason='" + p.r.reason + "'") + ")";
      });

  m.def("plan", &run_plan, py::arg("field"), py::arg("robot"), py::arg("start"), py::arg("goal"),
        py::kw_only(), py::arg("planner") = "chomp", py::arg("config") = py::none(),
        py::arg("base") = py::none(), kPlanDoc);
  m.def("clearance", &clearance, py::arg("field"), py::arg("robot"), py::arg("q"), py::kw_only(),
        py::arg("per_sphere") = false, py::arg("base") = py::none(), kClearanceDoc);
  m.def(
      "default_config",
      [] {
        return py::module_::import("json").attr("loads")(idmp::plan::plan_config_to_json(PlanRequest{}));
      },
      "Every planner key with its C++ default, nested as plan(config=...) and `idmp plan --config` take "
      "them.");
  m.def(
      "check_config",
      [](const py::object& config) {
        PlanRequest req;
        apply_plan_config_dict(req, config);
        return py::module_::import("json").attr("loads")(idmp::plan::plan_config_to_json(req));
      },
      py::arg("config"), "The complete planner config after applying `config` (ValueError as in plan()).");
}

}  // namespace idmp_py
