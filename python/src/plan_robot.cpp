// idmp.plan.Robot and the argument conversions of idmp.plan (plan_convert.hpp).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <idmp/plan/plan_config.hpp>

#include <cmath>
#include <sstream>

#include "convert.hpp"
#include "plan_convert.hpp"

namespace idmp_py {
namespace {
using idmp::plan::RobotModel;

[[noreturn]] void bad(const std::string& msg) { throw idmp::InvalidInput(msg); }

// Sphere centres of one configuration or of each row of an (N, dof) array: (S, 3 or 4) / (N, S, 3 or 4),
// with the radius as 4th column when asked (the layout Mapper.update(robot_spheres=...) takes).
py::array_t<double> spheres_array(const RobotModel& robot, const py::object& q_obj, bool with_radius) {
  const auto arr = DoubleArray::ensure(q_obj);
  const bool single = arr && arr.ndim() == 1;
  const std::vector<Eigen::VectorXd> qs = single
                                              ? std::vector<Eigen::VectorXd>{joint_vector(q_obj, robot, "q")}
                                              : configurations(q_obj, robot, "q");
  const auto S = static_cast<py::ssize_t>(robot.num_spheres());
  const py::ssize_t cols = with_radius ? 4 : 3;
  std::vector<py::ssize_t> shape = {S, cols};
  if (!single) shape.insert(shape.begin(), static_cast<py::ssize_t>(qs.size()));
  py::array_t<double> out(shape);
  double* o = out.mutable_data();
  for (const Eigen::VectorXd& q : qs) {
    const Eigen::Matrix3Xd c = robot.sphere_centers(q);
    for (py::ssize_t s = 0; s < S; ++s) {
      for (int k = 0; k < 3; ++k) *o++ = c(k, s);
      if (with_radius) *o++ = robot.spheres()[static_cast<std::size_t>(s)].radius_m;
    }
  }
  return out;
}

py::array_t<double> vector_array(const Eigen::VectorXd& v) {
  return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
}

}  // namespace

Eigen::Isometry3d base_pose(const py::handle& obj, const char* what) {
  const auto a = DoubleArray::ensure(obj);
  if (!a) bad(std::string(what) + ": expected (x, y, z), (x, y, z, roll, pitch, yaw) or a 4x4 transform");
  if (a.ndim() == 2 && a.shape(0) == 4 && a.shape(1) == 4) {
    const Eigen::Isometry3d T = pose_from_4x4(a.data(), what);
    const Eigen::Matrix3d R = T.linear();
    if (!T.matrix().allFinite()) bad(std::string(what) + ": not finite");
    // A scaled or sheared base would distort every sphere; the planners assume a rigid mount.
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
        R.determinant() <= 0)
      bad(std::string(what) + ": the rotation part is not a rotation (orthonormal, det +1)");
    return T;
  }
  if (a.ndim() != 1 || (a.shape(0) != 3 && a.shape(0) != 6))
    bad(std::string(what) +
        ": expected (x, y, z), (x, y, z, roll, pitch, yaw) or a 4x4 transform, got shape " + shape_str(a));
  const double* v = a.data();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    if (!std::isfinite(v[i])) bad(std::string(what) + "[" + std::to_string(i) + "] is not finite");
  return a.shape(0) == 3 ? idmp::plan::pose_from_xyz_rpy(v[0], v[1], v[2])
                         : idmp::plan::pose_from_xyz_rpy(v[0], v[1], v[2], v[3], v[4], v[5]);
}

RobotModel robot_for_call(const py::handle& robot, const py::handle& base) {
  RobotModel model = [&] {
    if (py::isinstance<PyRobot>(robot)) return robot.cast<const PyRobot&>().model;
    if (py::isinstance<py::str>(robot)) return idmp::plan::make_robot(robot.cast<std::string>());
    bad("robot: expected an idmp.plan.Robot or a model name ('ur5', 'panda'), got " +
        py_type_name(robot));
  }();
  if (!base.is_none()) model.set_base(base_pose(base, "base"));
  return model;
}

Eigen::VectorXd joint_vector(const py::handle& obj, const RobotModel& robot, const char* what) {
  const auto a = DoubleArray::ensure(obj);
  if (!a || a.ndim() != 1 || a.shape(0) != robot.dof())
    bad(std::string(what) + ": expected " + std::to_string(robot.dof()) + " joint values for " +
        robot.name() + (a ? ", got shape " + shape_str(a) : std::string(", got a non-numeric value")));
  Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(a.data(), robot.dof());
  robot.check_config(q, what);  // names the first non-finite joint
  return q;
}

std::vector<Eigen::VectorXd> configurations(const py::handle& obj, const RobotModel& robot,
                                            const char* what) {
  const auto a = DoubleArray::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != robot.dof())
    bad(std::string(what) + ": expected an (N, " + std::to_string(robot.dof()) + ") array of " +
        robot.name() + " configurations" +
        (a ? ", got shape " + shape_str(a) : std::string(", got a non-numeric value")));
  std::vector<Eigen::VectorXd> qs(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    qs[static_cast<std::size_t>(i)] =
        Eigen::Map<const Eigen::VectorXd>(a.data() + i * robot.dof(), robot.dof());
    robot.check_config(qs[static_cast<std::size_t>(i)],
                       (std::string(what) + "[" + std::to_string(i) + "]").c_str());
  }
  return qs;
}

void apply_plan_config_dict(idmp::plan::PlanRequest& req, const py::handle& config) {
  if (!py::isinstance<py::dict>(config))
    bad("config: expected a dict of planner keys (see idmp.plan.default_config())");
  std::string text;
  try {
    // allow_nan=False: NaN/inf are not JSON numbers and must not reach a planner as a setting.
    text =
        py::module_::import("json").attr("dumps")(config, py::arg("allow_nan") = false).cast<std::string>();
  } catch (const py::error_already_set& e) {
    bad(std::string("config: ") + e.what());
  }
  idmp::plan::apply_plan_config_json(req, text, "config");
}

namespace {

constexpr const char* kRobotDoc = R"(A libplan robot model ('ur5': 6-DOF UR5-like, 'panda': 7-DOF Panda-like).

It holds its collision spheres and its base pose T_W_B (robot base to world frame W). Joint values are
radians, sphere centres and radii metres in the world frame. Plain value object: copy it for another
base; mutate (set base) from one thread at a time.)";

}  // namespace

void bind_robot(py::module_& m) {
  py::class_<PyRobot>(m, "Robot", kRobotDoc)
      .def(py::init([](const std::string& name, const py::object& base) {
             return PyRobot{robot_for_call(py::str(name), base)};
           }),
           py::arg("name"), py::arg("base") = py::none(),
           "Robot(name, base=None): 'ur5' or 'panda'; base = (x, y, z[, roll, pitch, yaw]) or 4x4, default "
           "the origin.")
      .def_property_readonly("name", [](const PyRobot& r) { return r.model.name(); })
      .def_property_readonly("dof", [](const PyRobot& r) { return r.model.dof(); })
      .def_property_readonly("num_spheres", [](const PyRobot& r) { return r.model.num_spheres(); })
      .def_property_readonly(
          "radii",
          [](const PyRobot& r) {
            Eigen::VectorXd v(r.model.num_spheres());
            for (int s = 0; s < r.model.num_spheres(); ++s)
              v[s] = r.model.spheres()[static_cast<std::size_t>(s)].radius_m;
            return vector_array(v);
          },
          "(S,) sphere radii, metres.")
      .def_property_readonly(
          "checked_spheres", [](const PyRobot& r) { return r.model.checked_spheres(); },
          "Indices of the spheres checked against the world (not fixed by the mount).")
      .def_property_readonly("lower_rad", [](const PyRobot& r) { return vector_array(r.model.lower_rad()); })
      .def_property_readonly("upper_rad", [](const PyRobot& r) { return vector_array(r.model.upper_rad()); })
      .def_property_readonly("max_velocity_rad_s",
                             [](const PyRobot& r) { return vector_array(r.model.max_velocity_rad_s()); })
      .def_property(
          "base",
          [](const PyRobot& r) {
            py::array_t<double> T({4, 4});
            for (int i = 0; i < 4; ++i)
              for (int j = 0; j < 4; ++j) T.mutable_at(i, j) = r.model.base().matrix()(i, j);
            return T;
          },
          [](PyRobot& r, const py::object& base) { r.model.set_base(base_pose(base, "base")); },
          "T_W_B, the 4x4 base pose in the world; set from (x, y, z[, roll, pitch, yaw]) or a 4x4.")
      .def(
          "sphere_centers",
          [](const PyRobot& r, const py::object& q) { return spheres_array(r.model, q, false); },
          py::arg("q"), "World-frame sphere centres: (S, 3) for q (dof,), (N, S, 3) for q (N, dof).")
      .def(
          "spheres", [](const PyRobot& r, const py::object& q) { return spheres_array(r.model, q, true); },
          py::arg("q"),
          "Spheres as rows x, y, z, radius: (S, 4) for q (dof,), (N, S, 4) for q (N, dof). The (S, 4) form "
          "is what\n"
          "Mapper.update(..., robot_spheres=...) takes to keep the robot out of the map.")
      .def(
          "within_limits",
          [](const PyRobot& r, const py::object& q) {
            return r.model.within_limits(joint_vector(q, r.model, "q"));
          },
          py::arg("q"))
      .def("__copy__", [](const PyRobot& r) { return r; })
      .def("__deepcopy__", [](const PyRobot& r, const py::dict&) { return r; })
      .def("__repr__", [](const PyRobot& r) {
        const Eigen::Vector3d t = r.model.base().translation();
        std::ostringstream s;
        s << "idmp.plan.Robot('" << r.model.name() << "', dof=" << r.model.dof()
          << ", spheres=" << r.model.num_spheres() << ", base at (" << t.x() << ", " << t.y() << ", " << t.z()
          << "))";
        return s.str();
      });
  m.def(
      "robot_names",
      [] {
        return std::vector<std::string>{"ur5", "panda"};
      },
      "Model names Robot() accepts.");
}

}  // namespace idmp_py
