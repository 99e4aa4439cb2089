#pragma once
// Command line of perf/eval_real (split out of eval_real.cpp to keep it small).
#include <idmp/types.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace eval_real {

struct Args {
  std::string data = IDMP_SHARED_DATA_DIR "/7scenes-redkitchen", format = "7scenes", out, cache = "/tmp/eval_real_cache", config, dump, dump_cov;
  std::size_t first = 0, last = 500;  // frames [first, last), clamped to the sequence
  std::vector<double> resolutions{0.02, 0.05};
  long threads = 2;
  double grid_m = 0.05, ref_voxel_m = 0.005;
  double perturb_m = 0, perturb_deg = 0, dropout = 0;
  std::uint64_t seed = 1;
  std::uint32_t ref_min_frames = 1;
};

inline const char* kUsage =
    "usage: eval_real [--data DIR] [--format 7scenes|auto|...] [--frames A:B] [--resolutions 0.02,0.05]\n"
    "                 [--threads N] [--grid-m 0.05] [--ref-voxel-m 0.005] [--perturb-poses SIGMA_M,SIGMA_DEG]\n"
    "                 [--dropout P] [--seed N] [--cache DIR] [--config MAPPER.json]\n"
    "                 [--ref-min-frames N] [--dump-points POINTS.csv] [--dump-coverage PREFIX]\n"
    "                 [--out RESULT.json]\n"
    "  --frames A:B          frames A..B-1 (default 0:500, clamped to the sequence)\n"
    "  --perturb-poses S,D   mapper input only: each frame's pose times an independent random rigid error\n"
    "                        whose translation / rotation magnitudes have RMS S metres / D degrees (isotropic\n"
    "                        Gaussian, S/sqrt(3) per camera axis); reference and baseline keep the true poses\n"
    "  --dropout P           mapper input only: each valid pixel set to 'no return' with probability P\n"
    "  --seed N              seed of both degradations (per-frame streams: independent of --frames)\n"
    "  --cache DIR|none      load/save the pixel unions (reference and baselines) in DIR (default\n"
    "                        /tmp/eval_real_cache): repeated runs on the same data, frames and voxel sizes skip\n"
    "                        the union pass, which does not depend on the mapper; 'none' = always rebuild\n"
    "  --config MAPPER.json  mapper config keys on top of the defaults at each resolution (as `idmp run\n"
    "                        --config F --resolution R`); default: MapperConfig{}.at_resolution(R)\n"
    "  --ref-min-frames N    reference keeps only 5 mm voxels hit by >= N frames (default 1 = every pixel;\n"
    "                        2+ drops one-frame outlier blobs; the baseline unions keep every pixel)\n"
    "  --dump-points F.csv   every scored query: res_m,x,y,z,ref_m,union_m,field_m,train_m (to locate errors)\n"
    "  --dump-coverage P     per resolution R (cm): P_R.union.csv (x,y,z,train_m: every union voxel's centroid and\n"
    "                        its distance to the nearest training point) and P_R.train.csv (x,y,z: training points)\n";

inline double number(const std::string& k, const std::string& v, double lo, double hi) {
  std::size_t pos = 0;
  double x = std::nan("");
  try { x = std::stod(v, &pos); } catch (const std::exception&) { pos = 0; }
  if (pos != v.size() || !(x >= lo && x <= hi))
    throw idmp::InvalidInput(k + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
  return x;
}

inline std::vector<std::string> split(const std::string& v, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(v);
  for (std::string t; std::getline(ss, t, sep);) out.push_back(t);
  return out;
}

inline Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (i + 1 >= argc) throw idmp::InvalidInput(k + ": missing value");
    const std::string v = argv[++i];
    if (k == "--data") a.data = v;
    else if (k == "--format") a.format = v;
    else if (k == "--out") a.out = v;
    else if (k == "--cache") a.cache = v == "none" ? "" : v;
    else if (k == "--config") a.config = v;
    else if (k == "--dump-points") a.dump = v;
    else if (k == "--dump-coverage") a.dump_cov = v;
    else if (k == "--ref-min-frames") a.ref_min_frames = static_cast<std::uint32_t>(number(k, v, 1, 1e6));
    else if (k == "--threads") a.threads = static_cast<long>(number(k, v, 1, 256));
    else if (k == "--grid-m") a.grid_m = number(k, v, 0.005, 10);
    else if (k == "--ref-voxel-m") a.ref_voxel_m = number(k, v, 0.001, 1);
    else if (k == "--dropout") a.dropout = number(k, v, 0, 1);
    else if (k == "--seed") a.seed = static_cast<std::uint64_t>(number(k, v, 0, 1e15));
    else if (k == "--frames") {
      const auto p = split(v, ':');
      if (p.size() != 2) throw idmp::InvalidInput("--frames: expected A:B, got '" + v + "'");
      a.first = static_cast<std::size_t>(number(k, p[0], 0, 1e9));
      a.last = static_cast<std::size_t>(number(k, p[1], 0, 1e9));
      if (a.last <= a.first) throw idmp::InvalidInput("--frames: need A < B, got '" + v + "'");
    } else if (k == "--perturb-poses") {
      const auto p = split(v, ',');
      if (p.size() != 2) throw idmp::InvalidInput("--perturb-poses: expected SIGMA_M,SIGMA_DEG, got '" + v + "'");
      a.perturb_m = number(k, p[0], 0, 1);
      a.perturb_deg = number(k, p[1], 0, 45);
    } else if (k == "--resolutions") {
      a.resolutions.clear();
      for (const auto& t : split(v, ',')) a.resolutions.push_back(number(k, t, 0.005, 1));
      if (a.resolutions.empty()) throw idmp::InvalidInput("--resolutions: empty list");
    } else throw idmp::InvalidInput("unknown argument '" + k + "' (see --help)");
  }
  return a;
}

}  // namespace eval_real
