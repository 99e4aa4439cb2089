#pragma once
// The `idmp` subcommands (docs/interfaces.md section 3). Each takes the arguments after its name and
// returns the process exit code; errors are thrown as idmp::InvalidInput (one line naming the
// culprit), which main() prints on stderr with a non-zero exit.
//
// Each command lives in cmd_<name>.cpp next to this file. A build without libplan compiles
// without_plan.cpp instead of cmd_plan.cpp and run_robot.cpp.
#include <idmp/version.hpp>
#include <idmp/field_snapshot.hpp>
#include <idmp/io/map_file.hpp>
#include <oneapi/tbb/global_control.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

// Global namespace on purpose: the spelling every component's cmd_<name>.cpp defines.
int run_run_command(const std::vector<std::string>& args);
int run_query_command(const std::vector<std::string>& args);
int run_config_command(const std::vector<std::string>& args);
int run_slice_command(const std::vector<std::string>& args);
int run_simulate_command(const std::vector<std::string>& args);
int run_plan_command(const std::vector<std::string>& args);

namespace idmp::cli {

/// Version printed by --version and written to summary.json (kept equal to project(VERSION) in CMake).
inline constexpr const char* kVersion = IDMP_VERSION_STRING;  // from project(VERSION)

/// `--threads N`: bounds all TBB work of the command while the returned object lives (null = no bound).
/// Scoped here in the CLI on purpose: the library never sets process-wide thread limits itself.
std::unique_ptr<tbb::global_control> limit_threads(std::optional<long> n);

/// Distance, gradient and variance at every query point; returns the wall time in microseconds.
double answer_queries(const FieldSnapshot& field, const Eigen::Matrix3Xd& queries_W, std::vector<double>& distance,
                      std::vector<double>& gradient, std::vector<double>& variance,
                      std::vector<double>* signed_distance = nullptr);

/// A plane through the map for a slice image: axis-aligned, at `offset_m` along `axis` (0 x, 1 y, 2 z).
struct SliceSpec {
  int axis = 2;
  double offset_m = 0.0;
  std::optional<std::vector<double>> extent_m;  ///< umin,umax,vmin,vmax in the plane's (u, v) axes
  std::optional<double> res_m;                  ///< pixel edge; default: longest side ~800 px
};

/// Parses "z=0.5" / "x=-1" / "y=2" (the --slice form of `idmp run`); throws naming `what`.
SliceSpec parse_slice_spec(const std::string& s, const std::string& what);

/// Renders the distance on the plane as a heat map with iso-lines every 10 cm and gradient arrows
/// (projected onto the plane), and writes it as an RGB PNG. The default extent is the training points'
/// box projected onto the plane plus a border. Returns the image size as "WxH".
std::string render_slice(const FieldSnapshot& field, const Eigen::Matrix3Xd& points_W, const SliceSpec& spec,
                         const std::string& png_path);

}  // namespace idmp::cli
