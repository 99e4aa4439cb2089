// Writes one seed corpus per fuzz target into argv[1]/<target>/ using the library's writers where it has
// them, so the seeds are exactly what users' files look like.
#include <idmp/io/config_json.hpp>
#include <idmp/io/map_file.hpp>
#include <idmp/io/png.hpp>
#include <idmp/io/points_io.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

static void text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  for (const char* t : {"png", "pose", "intrinsics", "ply", "config", "map", "scenario"}) fs::create_directories(out / t);

  idmp::DepthImage img{5, 3, {0.f, 1.f, 1.5f, 2.f, 0.25f, 3.f, 0.f, 0.5f, 0.75f, 1.f, 1.25f, 1.5f, 1.75f, 2.f, 65.f}};
  idmp::write_depth_png((out / "png/depth.png").string(), img, 1000.0);

  text(out / "pose/tum.txt", "# timestamp tx ty tz qx qy qz qw\n0.0 0 0 0 0 0 0 1\n0.033 0.1 -0.2 1.5 0.5 0.5 0.5 0.5\n");
  text(out / "pose/matrix.txt", "1 0 0 0.1 0 1 0 0.2 0 0 1 0.3 0 0 0 1\n0 -1 0 0 1 0 0 0 0 0 1 2.5 0 0 0 1\n");

  text(out / "intrinsics/open3d.json",
       R"({"width": 640, "height": 480, "intrinsic_matrix": [525, 0, 0, 0, 525, 0, 319.5, 239.5, 1],)"
       R"( "depth_scale": 1000.0, "depth_max_m": 4.0})");
  text(out / "intrinsics/k.txt", "585 0 320\n0 585 240\n0 0 1\n");

  Eigen::Matrix3Xd pts(3, 4);
  pts << 0, 1, 0, 0.5, 0, 0, 1, 0.5, 0, 0, 0, 1;
  idmp::write_points_ply((out / "ply/points_binary.ply").string(), pts);
  text(out / "ply/mesh_ascii.ply",
       "ply\nformat ascii 1.0\ncomment seed\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
       "property uchar red\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
       "0 0 0 255\n1 0 0 0\n1 1 0 0\n0 1 0 9\n3 0 1 2\n4 0 1 2 3\n");
  std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                   "property double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n";
  auto put_be = [&be](const void* p, int n) {
    for (int i = n - 1; i >= 0; --i) be.push_back(static_cast<const char*>(p)[i]);
  };
  for (double v : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0}) put_be(&v, 8);
  be.push_back(3);
  for (std::uint32_t i : {0u, 1u, 2u}) put_be(&i, 4);
  text(out / "ply/mesh_binary_be.ply", be);

  text(out / "config/defaults.json", idmp::config_to_json(idmp::MapperConfig{}));
  text(out / "config/partial.json", R"({"field": {"kernel": "matern32", "resolution_m": 0.05}, "pixel_stride": 2})");
  idmp::save_map((out / "map/small.idmpmap").string(), idmp::MapperConfig{}, pts);
  idmp::save_map((out / "map/empty.idmpmap").string(), idmp::MapperConfig{}.at_resolution(0.05), Eigen::Matrix3Xd(3, 0));

  text(out / "scenario/box_sphere.json",
       R"({"name": "seed", "frames": 3, "dt_s": 0.1, "cameras": [{"name": "c0", "width": 64, "height": 48, "fx": 50,)"
       R"( "fy": 50, "depth_max_m": 4.0, "look_at": {"eye": [2, 0, 1], "target": [0, 0, 0.5]}, "seed": 3}],)"
       R"( "objects": [{"type": "box", "half_extents_m": [1, 1, 0.05], "pose": {"position": [0, 0, 0]}},)"
       R"( {"type": "sphere", "radius_m": 0.2, "motion": {"type": "constant_velocity", "linear_velocity_W": [0, 0.1, 0]}}]})");
  text(out / "scenario/keyframes.json",
       R"({"cameras": [{"pose": {"position": [0, 0, 1], "rpy_deg": [180, 0, 0]}, "noise_sigma_m": 0.001}],)"
       R"( "objects": [{"type": "capsule", "radius_m": 0.1, "half_length_m": 0.3, "motion": {"type": "keyframes",)"
       R"( "interpolation": "linear", "keyframes": [{"t_s": 0, "pose": {"quaternion_xyzw": [0, 0, 0, 1]}},)"
       R"( {"t_s": 1, "pose": {"position": [1, 0, 0]}}]}}, {"type": "plane", "half_x_m": 2, "half_y_m": 2}]})");
  return 0;
}
