// JSON scenario parser (format: docs/scenario-format.md). Every object is checked against the
// keys it may hold, so a typo is an error naming the key instead of a silently ignored setting.
#include <idmp/io/mesh_io.hpp>
#include <idmp/io/png.hpp>
#include <idmp/sim/scenario.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <limits>
#include <set>

#include "io/file_check.hpp"

namespace idmp::sim {
namespace {

using nlohmann::json;

class Parser {
 public:
  Parser(std::string origin, std::string base_dir) : origin_(std::move(origin)), base_(std::move(base_dir)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& msg) const {
    throw InvalidInput(origin_ + ": " + where + ": " + msg);
  }

  void keys(const json& j, const std::string& where, std::initializer_list<const char*> allowed) const {
    keys(j, where, std::vector<std::string>(allowed.begin(), allowed.end()));
  }
  void keys(const json& j, const std::string& where, const std::vector<std::string>& allowed) const {
    if (!j.is_object()) fail(where, "must be an object");
    const std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& [k, v] : j.items())
      if (!ok.count(k)) fail(where, "unknown key '" + k + "'");
  }

  double num(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "must be a number");
    return j.get<double>();
  }
  double num_or(const json& j, const char* key, const std::string& where, double dflt) const {
    return j.contains(key) ? num(j.at(key), where + "." + key) : dflt;
  }

  Eigen::VectorXd vec(const json& j, const std::string& where, int n) const {
    if (!j.is_array() || static_cast<int>(j.size()) != n) fail(where, "must be an array of " + std::to_string(n) + " numbers");
    Eigen::VectorXd v(n);
    for (int i = 0; i < n; ++i) v[i] = num(j[static_cast<std::size_t>(i)], where + "[" + std::to_string(i) + "]");
    return v;
  }

  // {"position": [x,y,z], "quaternion_xyzw": [...]} or {"position": ..., "rpy_deg": [roll, pitch, yaw]}.
  Eigen::Isometry3d pose(const json& j, const std::string& where) const {
    keys(j, where, {"position", "quaternion_xyzw", "rpy_deg"});
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (j.contains("position")) T.translation() = vec(j["position"], where + ".position", 3);
    if (j.contains("quaternion_xyzw") && j.contains("rpy_deg")) fail(where, "give quaternion_xyzw or rpy_deg, not both");
    if (j.contains("quaternion_xyzw")) {
      const Eigen::Vector4d q = vec(j["quaternion_xyzw"], where + ".quaternion_xyzw", 4);
      if (!(q.norm() > 1e-9)) fail(where + ".quaternion_xyzw", "must be non-zero");
      T.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
    }
    if (j.contains("rpy_deg")) {
      const Eigen::Vector3d r = vec(j["rpy_deg"], where + ".rpy_deg", 3) * (M_PI / 180.0);
      T.linear() = (Eigen::AngleAxisd(r[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(r[1], Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(r[0], Eigen::Vector3d::UnitX())).toRotationMatrix();
    }
    return T;
  }

  Eigen::Isometry3d look(const json& j, const std::string& where) const {
    keys(j, where, {"eye", "target", "up"});
    if (!j.contains("eye") || !j.contains("target")) fail(where, "needs eye and target");
    const Eigen::Vector3d up = j.contains("up") ? Eigen::Vector3d(vec(j["up"], where + ".up", 3)) : Eigen::Vector3d::UnitZ();
    try {
      return look_at(vec(j["eye"], where + ".eye", 3), vec(j["target"], where + ".target", 3), up);
    } catch (const InvalidInput& e) {
      fail(where, e.what());
    }
  }

  Motion motion(const json& j, const std::string& where) const {
    if (!j.is_object() || !j.contains("type") || !j["type"].is_string()) fail(where, "needs a string 'type'");
    const std::string type = j["type"];
    if (type == "static") {
      keys(j, where, {"type", "pose"});
      return Motion::fixed(j.contains("pose") ? pose(j["pose"], where + ".pose") : Eigen::Isometry3d::Identity());
    }
    if (type == "constant_velocity") {
      keys(j, where, {"type", "pose", "linear_velocity_W", "angular_velocity_W"});
      const auto zero = Eigen::Vector3d::Zero();
      return Motion::constant_velocity(
          j.contains("pose") ? pose(j["pose"], where + ".pose") : Eigen::Isometry3d::Identity(),
          j.contains("linear_velocity_W") ? Eigen::Vector3d(vec(j["linear_velocity_W"], where + ".linear_velocity_W", 3)) : zero,
          j.contains("angular_velocity_W") ? Eigen::Vector3d(vec(j["angular_velocity_W"], where + ".angular_velocity_W", 3)) : zero);
    }
    if (type == "keyframes") {
      keys(j, where, {"type", "interpolation", "keyframes"});
      Motion::Interpolation interp = Motion::Interpolation::Linear;
      if (j.contains("interpolation")) {
        const json& i = j["interpolation"];
        if (i == "linear") interp = Motion::Interpolation::Linear;
        else if (i == "step") interp = Motion::Interpolation::Step;
        else fail(where + ".interpolation", "must be \"linear\" or \"step\"");
      }
      if (!j.contains("keyframes") || !j["keyframes"].is_array()) fail(where, "needs a 'keyframes' array");
      std::vector<Keyframe> ks;
      for (std::size_t i = 0; i < j["keyframes"].size(); ++i) {
        const std::string w = where + ".keyframes[" + std::to_string(i) + "]";
        const json& k = j["keyframes"][i];
        keys(k, w, {"t_s", "pose"});
        if (!k.contains("t_s") || !k.contains("pose")) fail(w, "needs t_s and pose");
        ks.push_back({num(k["t_s"], w + ".t_s"), pose(k["pose"], w + ".pose")});
      }
      return Motion::keyframed(std::move(ks), interp);
    }
    fail(where + ".type", "unknown motion type '" + type + "' (static, constant_velocity, keyframes)");
  }

  Shape shape(const json& j, const std::string& where, const std::string& type) const {
    if (type == "box") {
      if (!j.contains("half_extents_m")) fail(where, "box needs half_extents_m");
      return BoxShape{vec(j["half_extents_m"], where + ".half_extents_m", 3)};
    }
    if (type == "sphere") return SphereShape{num_or(j, "radius_m", where, SphereShape{}.radius_m)};
    if (type == "capsule")
      return CapsuleShape{num_or(j, "radius_m", where, CapsuleShape{}.radius_m),
                          num_or(j, "half_length_m", where, CapsuleShape{}.half_length_m)};
    if (type == "plane")
      return PlaneShape{num_or(j, "half_x_m", where, PlaneShape{}.half_x_m), num_or(j, "half_y_m", where, PlaneShape{}.half_y_m)};
    if (type == "mesh") {
      if (!j.contains("path") || !j["path"].is_string()) fail(where, "mesh needs a string 'path'");
      std::filesystem::path p = j["path"].get<std::string>();
      if (p.is_relative() && !base_.empty()) p = std::filesystem::path(base_) / p;
      TriangleMesh m;
      try {
        m = load_mesh(p.string());
      } catch (const InvalidInput& e) {
        fail(where + ".path", e.what());
      }
      m.vertices *= static_cast<float>(num_or(j, "scale", where, 1.0));
      return m;
    }
    fail(where + ".type", "unknown object type '" + type + "' (box, sphere, capsule, plane, mesh)");
  }

  SimObject object(const json& j, const std::string& where) const {
    if (!j.is_object() || !j.contains("type") || !j["type"].is_string()) fail(where, "needs a string 'type'");
    const std::string type = j["type"];
    // Shape keys are only allowed on their own type, so "radius_m" on a box is caught too.
    std::vector<std::string> allowed = {"name", "type", "pose", "motion"};
    if (type == "box") allowed.push_back("half_extents_m");
    if (type == "sphere" || type == "capsule") allowed.push_back("radius_m");
    if (type == "capsule") allowed.push_back("half_length_m");
    if (type == "plane") allowed.insert(allowed.end(), {"half_x_m", "half_y_m"});
    if (type == "mesh") allowed.insert(allowed.end(), {"path", "scale"});
    keys(j, where, allowed);
    SimObject o;
    o.name = j.value("name", where);
    o.shape = shape(j, where, type);
    if (j.contains("pose") && j.contains("motion")) fail(where, "give pose or motion, not both");
    if (j.contains("pose")) o.motion = Motion::fixed(pose(j["pose"], where + ".pose"));
    if (j.contains("motion")) o.motion = motion(j["motion"], where + ".motion");
    validate_shape(o.shape, origin_ + ": " + where);
    return o;
  }

  SimCamera camera(const json& j, const std::string& where) const {
    keys(j, where, {"name", "width", "height", "fx", "fy", "cx", "cy", "depth_min_m", "depth_max_m", "pose", "look_at",
                    "motion", "noise_sigma_m", "noise_sigma_per_m2", "dropout_prob", "seed"});
    SimCamera c;
    c.name = j.value("name", where);
    auto& K = c.intrinsics;
    auto integer = [&](const char* key, int dflt) {
      if (!j.contains(key)) return dflt;
      if (!j[key].is_number_integer()) fail(where + "." + key, "must be an integer");
      // Range-checked before the narrowing, so 99999999999 is named rather than wrapped to another size.
      const long long v = j[key].is_number_unsigned() && j[key].get<unsigned long long>() > 1ull << 62
                              ? std::numeric_limits<long long>::max()
                              : j[key].get<long long>();
      if (v < 1 || v > kMaxImageSide)
        fail(where + "." + key, "must be in 1.." + std::to_string(kMaxImageSide) + ", got " + j[key].dump());
      return static_cast<int>(v);
    };
    K.width = integer("width", K.width);
    K.height = integer("height", K.height);
    K.fx = num_or(j, "fx", where, K.fx);
    K.fy = num_or(j, "fy", where, K.fy);
    K.cx = num_or(j, "cx", where, (K.width - 1) / 2.0);  // default: image centre of the given size
    K.cy = num_or(j, "cy", where, (K.height - 1) / 2.0);
    K.depth_min_m = num_or(j, "depth_min_m", where, K.depth_min_m);
    K.depth_max_m = num_or(j, "depth_max_m", where, K.depth_max_m);
    if (static_cast<int>(j.contains("pose")) + j.contains("look_at") + j.contains("motion") != 1)
      fail(where, "needs exactly one of pose, look_at, motion");
    if (j.contains("pose")) c.motion = Motion::fixed(pose(j["pose"], where + ".pose"));
    if (j.contains("look_at")) c.motion = Motion::fixed(look(j["look_at"], where + ".look_at"));
    if (j.contains("motion")) c.motion = motion(j["motion"], where + ".motion");
    c.noise_sigma_m = num_or(j, "noise_sigma_m", where, c.noise_sigma_m);
    c.noise_sigma_per_m2 = num_or(j, "noise_sigma_per_m2", where, c.noise_sigma_per_m2);
    c.dropout_prob = num_or(j, "dropout_prob", where, c.dropout_prob);
    if (j.contains("seed")) {
      if (!j["seed"].is_number_unsigned()) fail(where + ".seed", "must be a non-negative integer");
      c.seed = j["seed"].get<std::uint64_t>();
    }
    return c;
  }

  Scenario scenario(const json& j) const {
    keys(j, "top level", {"name", "frames", "dt_s", "cameras", "objects"});
    Scenario s;
    if (j.contains("name")) {
      if (!j["name"].is_string()) fail("name", "must be a string");
      s.name = j["name"];
    }
    if (j.contains("frames")) {
      if (!j["frames"].is_number_integer() || j["frames"].get<long long>() < 1 || j["frames"].get<long long>() > 10'000'000)
        fail("frames", "must be a positive integer");
      s.frames = j["frames"].get<int>();
    }
    s.dt_s = num_or(j, "dt_s", "top level", s.dt_s);
    for (const char* list : {"cameras", "objects"})
      if (j.contains(list) && !j[list].is_array()) fail(list, "must be an array");
    if (!j.contains("cameras") || j["cameras"].empty()) fail("cameras", "at least one camera is required");
    for (std::size_t i = 0; i < j["cameras"].size(); ++i) s.cameras.push_back(camera(j["cameras"][i], "cameras[" + std::to_string(i) + "]"));
    if (j.contains("objects"))
      for (std::size_t i = 0; i < j["objects"].size(); ++i) s.objects.push_back(object(j["objects"][i], "objects[" + std::to_string(i) + "]"));
    try {
      s.validate();
    } catch (const InvalidInput& e) {
      throw InvalidInput(origin_ + ": " + e.what());
    }
    return s;
  }

 private:
  std::string origin_, base_;
};

}  // namespace

Scenario parse_scenario_json(const std::string& text, const std::string& origin, const std::string& base_dir) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InvalidInput(origin + ": invalid JSON: " + e.what());
  } catch (const json::exception& e) {  // out_of_range 406: a number beyond double range (fuzz_scenario)
    throw InvalidInput(origin + ": invalid JSON value: " + e.what());
  }
  try {
    return Parser(origin, base_dir).scenario(j);
  } catch (const json::exception& e) {  // e.g. a value out of int range
    throw InvalidInput(origin + ": " + e.what());
  }
}

Scenario load_scenario_file(const std::string& path) {
  const std::string text = io_detail::read_small_file(path, "scenario file", io_detail::kMaxJsonFileBytes);
  return parse_scenario_json(text, path, std::filesystem::path(path).parent_path().string());
}

}  // namespace idmp::sim
