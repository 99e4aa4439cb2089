#pragma once
// numpy/Python <-> libplan conversions for idmp.plan (plan_bind.cpp, plan_robot.cpp). Every mistake is
// an idmp::InvalidInput (ValueError) naming the argument. Run with the GIL held.
#include <pybind11/pybind11.h>
#include <idmp/plan/planner.hpp>

#include <vector>

namespace idmp_py {
namespace py = pybind11;

/// idmp.plan.Robot: a libplan RobotModel held by value (plain value, like the C++ class; mutate from
/// one thread at a time).
struct PyRobot {
  idmp::plan::RobotModel model;
};

/// A base pose from (x, y, z), (x, y, z, roll, pitch, yaw) (metres, radians; R = Rz(yaw) Ry(pitch) Rx(roll))
/// or a 4x4 rigid transform.
Eigen::Isometry3d base_pose(const py::handle& obj, const char* what);

/// A copy of the robot (an idmp.plan.Robot or a model name), with `base` (None = keep) applied.
idmp::plan::RobotModel robot_for_call(const py::handle& robot, const py::handle& base);

/// One joint vector of robot.dof() finite values (list or 1-D array).
Eigen::VectorXd joint_vector(const py::handle& obj, const idmp::plan::RobotModel& robot, const char* what);

/// An (N, dof) array of configurations, all finite.
std::vector<Eigen::VectorXd> configurations(const py::handle& obj, const idmp::plan::RobotModel& robot,
                                            const char* what);

/// Applies a dict of planner keys (nested like the `idmp plan --config` JSON) through libplan's visitor.
void apply_plan_config_dict(idmp::plan::PlanRequest& req, const py::handle& config);

void bind_robot(py::module_& m);

}  // namespace idmp_py
