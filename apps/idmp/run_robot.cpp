// RobotFilter (run_robot.hpp): libplan's robot models for `idmp run --robot`.
#include "run_robot.hpp"

#include <idmp/plan/robot_model.hpp>

#include <vector>

namespace idmp::cli {

struct RobotFilter::Impl {
  plan::RobotModel robot;
  const SequenceReader* reader = nullptr;
  std::array<double, 6> base{};
  std::vector<RobotSphere> spheres;
};

RobotFilter::RobotFilter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotFilter::~RobotFilter() = default;

std::unique_ptr<RobotFilter> RobotFilter::from_args(const ParsedArgs& a, const SequenceReader& reader) {
  const auto base = get_base_pose(a);
  const auto name = a.get("robot");
  if (!name) {
    if (base) a.fail("--base needs --robot (it places the robot whose spheres are filtered out)");
    return nullptr;
  }
  auto impl = std::make_unique<Impl>(
      Impl{plan::make_robot(*name), &reader, base.value_or(std::array<double, 6>{}), {}});
  if (!reader.has_joints())
    a.fail("--robot " + *name + ": the sequence " + reader.path() +
           " has no joints.txt (one line 'timestamp q0 q1 ...' per frame, radians)");
  const JointTrack& j = reader.joints();
  if (j.dof() != impl->robot.dof())
    a.fail("--robot " + *name + ": " + j.path + " has " + std::to_string(j.dof()) +
           " joint values per line but " + *name + " has " + std::to_string(impl->robot.dof()) + " joints");
  const auto& b = impl->base;
  impl->robot.set_base(plan::pose_from_xyz_rpy(b[0], b[1], b[2], b[3], b[4], b[5]));
  impl->spheres.resize(static_cast<std::size_t>(impl->robot.num_spheres()));
  return std::unique_ptr<RobotFilter>(new RobotFilter(std::move(impl)));
}

std::span<const RobotSphere> RobotFilter::spheres_at(std::size_t i) {
  // Every sphere, the mount's too: the camera sees the base as much as the arm.
  const Eigen::Matrix3Xd c = impl_->robot.sphere_centers(impl_->reader->joint_state(i));
  for (std::size_t s = 0; s < impl_->spheres.size(); ++s)
    impl_->spheres[s] = {c.col(static_cast<Eigen::Index>(s)), impl_->robot.spheres()[s].radius_m};
  return impl_->spheres;
}

nlohmann::ordered_json RobotFilter::summary() const {
  nlohmann::ordered_json j;
  j["name"] = impl_->robot.name();
  j["base"] = impl_->base;
  j["spheres"] = impl_->robot.num_spheres();
  j["joints_file"] = impl_->reader->joints().path;
  return j;
}

}  // namespace idmp::cli
