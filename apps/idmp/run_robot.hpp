#pragma once
// The robot self-filter of `idmp run SEQ --robot ur5|panda [--base x,y,z[,roll,pitch,yaw]]`
// (docs/interfaces.md sections 1 and 3): the robot's collision spheres (libplan's models) at each update's
// joint state from SEQ/joints.txt, handed to Mapper::update so the robot is not mapped as an obstacle.
// Main-thread only (one buffer of spheres, reused per update).
#include <idmp/io/sequence_reader.hpp>
#include <idmp/mapper.hpp>
#include <nlohmann/json.hpp>

#include <memory>
#include <span>

#include "cli_args.hpp"

namespace idmp::cli {

class RobotFilter {
 public:
  /// Null without --robot. Fails (InvalidInput naming the option or file) for --base without --robot,
  /// an unknown robot, a build without libplan, a sequence without joints.txt, or a joints.txt whose
  /// joint count is not the robot's; all of that before the first update.
  static std::unique_ptr<RobotFilter> from_args(const ParsedArgs& a, const SequenceReader& reader);
  ~RobotFilter();

  /// The robot's spheres (world frame) at update i's joint state; valid until the next call.
  std::span<const RobotSphere> spheres_at(std::size_t i);
  /// {"name", "base": [x, y, z, roll, pitch, yaw], "spheres", "joints_file"} for summary.json.
  nlohmann::ordered_json summary() const;

 private:
  struct Impl;
  explicit RobotFilter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace idmp::cli
