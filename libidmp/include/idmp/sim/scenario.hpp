#pragma once
// A simulated scenario: objects (shape + motion), depth cameras and the frame clock. Build one in
// C++ directly, parse the JSON format (docs/scenario-format.md) or take a built-in by name.
// Plain value types; the free functions hold no state and are safe to call concurrently.
#include <idmp/camera.hpp>
#include <idmp/sim/motion.hpp>
#include <idmp/sim/shapes.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace idmp::sim {

struct SimObject {
  std::string name;
  Shape shape;
  Motion motion;  ///< T_W_O over time
};

struct SimCamera {
  static constexpr int kDefaultWidth = 640, kDefaultHeight = 480;
  static constexpr double kDefaultFocal_px = 525.0;

  std::string name;
  /// Defaults: 640x480, f = 525 px, principal point at the image centre, 0.1..4 m.
  PinholeIntrinsics intrinsics{kDefaultWidth, kDefaultHeight, kDefaultFocal_px, kDefaultFocal_px,
                               (kDefaultWidth - 1) / 2.0, (kDefaultHeight - 1) / 2.0, 0.1, 4.0};
  Motion motion;  ///< T_W_C of the optical frame over time (usually Motion::fixed)
  /// Depth noise: z + N(0, sigma^2), sigma = noise_sigma_m + noise_sigma_per_m2 * z^2
  /// (the quadratic term models structured-light sensors).
  double noise_sigma_m = 0.0;
  double noise_sigma_per_m2 = 0.0;
  /// Probability that a pixel with a return reports none (independent per pixel and frame).
  double dropout_prob = 0.0;
  /// Noise and dropout are a pure function of (seed, frame, pixel): reproducible and thread-count
  /// independent.
  std::uint64_t seed = 1;
};

struct Scenario {
  static constexpr int kDefaultFrames = 60;
  static constexpr double kDefaultDt_s = 1.0 / 30.0;

  std::string name = "custom";
  int frames = kDefaultFrames;
  double dt_s = kDefaultDt_s;  ///< frame i is at t = i * dt_s
  std::vector<SimObject> objects;
  std::vector<SimCamera> cameras;

  /// Throws InvalidInput naming the first bad object / camera / field.
  void validate() const;
};

/// Parses the JSON scenario format. `origin` names the source in messages (file path); relative
/// mesh paths are resolved against `base_dir`. Unknown keys, wrong types and bad values throw
/// InvalidInput with a one-line message naming origin and the key.
Scenario parse_scenario_json(const std::string& text, const std::string& origin, const std::string& base_dir);
/// Reads and parses a scenario file (mesh paths relative to the file's directory).
Scenario load_scenario_file(const std::string& path);

/// Names accepted by builtin_scenario: "ball_table", "ball_table_2cam", "arm_workcell".
std::vector<std::string> builtin_scenario_names();
/// Throws InvalidInput (listing the valid names) for an unknown name.
Scenario builtin_scenario(const std::string& name);
/// A built-in name, else a path to a JSON file.
Scenario resolve_scenario(const std::string& name_or_path);

}  // namespace idmp::sim
