// Real-data evaluation on Replica office0 (perf, not a unit test): render depth along traj.txt from the
// ground-truth mesh with the project's simulator, map it with the default Mapper at several training
// resolutions, and compare distance and gradient with the mesh's exact values at points sampled in the
// observed free space within 1.5 m of the surfaces. Skips (exit 0) when the shared data is absent.
#include <idmp/io/config_json.hpp>
#include <idmp/io/mesh_io.hpp>
#include <idmp/io/png.hpp>
#include <idmp/mapper.hpp>
#include <idmp/sim/simulator.hpp>

#include "eval_real_support.hpp"
#include <nlohmann/json.hpp>
#include <oneapi/tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <unordered_map>

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using idmp::InvalidInput;

namespace {

constexpr double kMaxEvalDistance_m = 1.5;  // queries farther than this from the mesh are not scored
constexpr double kGradMinDistance_m = 0.02;  // the exact gradient flips across the surface: skip d < 2 cm

struct Args {
  std::string data = IDMP_SHARED_DATA_DIR "/replica-office0", out, config;
  int every = 20, max_frames = 200, queries = 20000;
  long threads = 2;
  std::vector<double> resolutions{0.02, 0.05, 0.10};
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help") {
      std::cout << "usage: eval_replica [--data DIR] [--every K] [--max-frames N] [--queries N] [--threads N]\n"
                   "                    [--resolutions 0.02,0.05,0.10] [--config MAPPER.json] [--out RESULT.json]\n"
                   "  --config MAPPER.json  mapper keys on top of the defaults at each resolution (as idmp run --config)\n";
      std::exit(0);
    }
    if (i + 1 >= argc) throw InvalidInput(k + ": missing value");
    const std::string v = argv[++i];
    auto num = [&](double lo) {
      std::size_t pos = 0;
      double x = std::nan("");
      try { x = std::stod(v, &pos); } catch (const std::exception&) { pos = 0; }
      if (pos != v.size() || !(x >= lo)) throw InvalidInput(k + ": expected a number >= " + std::to_string(lo) + ", got '" + v + "'");
      return x;
    };
    if (k == "--data") a.data = v;
    else if (k == "--out") a.out = v;
    else if (k == "--config") a.config = v;
    else if (k == "--every") a.every = static_cast<int>(num(1));
    else if (k == "--max-frames") a.max_frames = static_cast<int>(num(1));
    else if (k == "--queries") a.queries = static_cast<int>(num(100));
    else if (k == "--threads") a.threads = static_cast<long>(num(1));
    else if (k == "--resolutions") {
      a.resolutions.clear();
      std::stringstream ss(v);
      for (std::string t; std::getline(ss, t, ',');) {
        const double r = std::atof(t.c_str());
        if (!(r > 0)) throw InvalidInput("--resolutions: bad value '" + t + "'");
        a.resolutions.push_back(r);
      }
    } else throw InvalidInput("unknown argument '" + k + "'");
  }
  return a;
}

// traj.txt: one row-major 4x4 T_W_C per line (OpenCV optical frame). Rotations are re-orthonormalised
// because the text keeps ~16 digits and the mapper rejects non-rigid poses.
std::vector<Eigen::Isometry3d> read_traj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InvalidInput(path + ": cannot open");
  std::vector<Eigen::Isometry3d> poses;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    std::istringstream ss(line);
    Eigen::Matrix4d M;
    for (int k = 0; k < 16; ++k)
      if (!(ss >> M(k / 4, k % 4))) throw InvalidInput(path + ":" + std::to_string(line_no) + ": expected 16 numbers");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(Eigen::Matrix3d(M.block<3, 3>(0, 0))).normalized().toRotationMatrix();
    T.translation() = M.block<3, 1>(0, 3);
    poses.push_back(T);
  }
  return poses;
}

idmp::PinholeIntrinsics read_intrinsics(const std::string& path) {
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.contains("camera")) throw InvalidInput(path + ": not a replica cam_params.json");
  const auto& c = j["camera"];
  // Depth limits: Replica renders are noise-free and office0 is a few metres across; 0.1..8 m keeps every wall.
  return {c.at("w").get<int>(), c.at("h").get<int>(), c.at("fx").get<double>(), c.at("fy").get<double>(),
          c.at("cx").get<double>(), c.at("cy").get<double>(), 0.1, 8.0};
}

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto r = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, r == 0 ? 0 : r - 1)];
}

// Free-space samples of one rendered frame: random valid pixels, a uniform fraction of the way to the surface.
void sample_free_space(const idmp::DepthFrame& f, int n, std::mt19937& rng, std::vector<Eigen::Vector3d>& out) {
  std::uniform_int_distribution<int> pu(0, f.depth.width - 1), pv(0, f.depth.height - 1);
  std::uniform_real_distribution<double> frac(0.02, 1.0);
  for (int k = 0, tries = 0; k < n && tries < 50 * n; ++tries) {
    const int u = pu(rng), v = pv(rng);
    const double z = f.depth.at(u, v);
    if (!(z > 0)) continue;
    const double s = frac(rng) * z;
    const Eigen::Vector3d p_C((u - f.intrinsics.cx) / f.intrinsics.fx * s, (v - f.intrinsics.cy) / f.intrinsics.fy * s, s);
    out.push_back(f.T_W_C * p_C);
    ++k;
  }
}

// Which queries' exact closest mesh point lies within radius_m of a training point, i.e. on a surface the
// frames observed. A query whose nearest surface was never seen (ceiling out of view, behind furniture)
// cannot be right in any map, so the observed subset separates mapping errors from coverage.
std::vector<char> observed_mask(const Eigen::Matrix3Xd& Q, const std::vector<double>& dt, const std::vector<double>& gt,
                                const Eigen::Matrix3Xd& P, double radius_m) {
  std::unordered_map<idmp::CellKey, std::vector<Eigen::Index>, idmp::CellKeyHash> cells;
  auto key = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = (p / radius_m).array().floor();
    return idmp::CellKey{static_cast<int>(c.x()), static_cast<int>(c.y()), static_cast<int>(c.z())};
  };
  for (Eigen::Index j = 0; j < P.cols(); ++j) cells[key(P.col(j))].push_back(j);
  std::vector<char> obs(static_cast<std::size_t>(Q.cols()), 0);
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    const auto u = static_cast<std::size_t>(i);
    const Eigen::Vector3d c = Q.col(i) - dt[u] * Eigen::Vector3d(gt[3 * u], gt[3 * u + 1], gt[3 * u + 2]);
    const idmp::CellKey k = key(c);
    for (int dx = -1; dx <= 1 && !obs[u]; ++dx)
      for (int dy = -1; dy <= 1 && !obs[u]; ++dy)
        for (int dz = -1; dz <= 1 && !obs[u]; ++dz) {
          const auto it = cells.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == cells.end()) continue;
          for (Eigen::Index j : it->second)
            if ((P.col(j) - c).norm() <= radius_m) { obs[u] = 1; break; }
        }
  }
  return obs;
}

std::vector<Eigen::Index> observed_index(const std::vector<char>& mask) {
  std::vector<Eigen::Index> idx;
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) idx.push_back(static_cast<Eigen::Index>(i));
  return idx;
}

std::vector<double> gather(const std::vector<double>& v, const std::vector<char>& mask) {
  std::vector<double> out;
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) out.push_back(v[i]);
  return out;
}

double rmse_of(const std::vector<double>& est, const std::vector<double>& ref) {
  double sq = 0;
  for (std::size_t i = 0; i < est.size(); ++i) sq += (est[i] - ref[i]) * (est[i] - ref[i]);
  return std::sqrt(sq / std::max<double>(1.0, static_cast<double>(est.size())));
}

}  // namespace

int main(int argc, char** argv) try {
  const Args a = parse(argc, argv);
  const fs::path dir(a.data);
  if (!fs::exists(dir / "office0_mesh.ply") || !fs::exists(dir / "traj.txt")) {
    std::cout << "eval_replica: skipped (no Replica data at " << dir.string() << ")\n";
    return 0;
  }
  const auto limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, a.threads);
  const auto traj = read_traj((dir / "traj.txt").string());
  std::vector<Eigen::Isometry3d> keys;
  for (std::size_t i = 0; i < traj.size() && static_cast<int>(keys.size()) < a.max_frames; i += static_cast<std::size_t>(a.every))
    keys.push_back(traj[i]);

  idmp::sim::Scenario s;
  s.name = "replica-office0";
  s.frames = static_cast<int>(keys.size());
  s.dt_s = 1.0;  // frame i at t = i: exactly on keyframe i
  s.objects.push_back({"office0", idmp::load_mesh((dir / "office0_mesh.ply").string()), idmp::sim::Motion::fixed(Eigen::Isometry3d::Identity())});
  idmp::sim::SimCamera cam;
  cam.name = "cam0";
  cam.intrinsics = read_intrinsics((dir / "cam_params.json").string());
  std::vector<idmp::sim::Keyframe> kf;
  for (std::size_t i = 0; i < keys.size(); ++i) kf.push_back({static_cast<double>(i), keys[i]});
  cam.motion = idmp::sim::Motion::keyframed(kf, idmp::sim::Motion::Interpolation::Step);
  s.cameras.push_back(cam);
  idmp::sim::Simulator sim(s);
  std::printf("eval_replica: %zu of %zu poses (every %d-th), %dx%d, %ld threads\n", keys.size(), traj.size(), a.every,
              cam.intrinsics.width, cam.intrinsics.height, a.threads);

  // Queries once, from the rendered frames; scored against the mesh's exact distance and gradient.
  std::mt19937 rng(7);
  std::vector<Eigen::Vector3d> samples;
  const int per_frame = a.queries / s.frames + 1;
  double render_ms = 0;
  for (int f = 0; f < s.frames; ++f) {
    const auto t0 = Clock::now();
    const auto frames = sim.render_all(f);
    render_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    sample_free_space(frames[0], per_frame, rng, samples);
    if (f == 0 && fs::exists(dir / "results/depth000000.png")) {
      // Pose convention check: our rendering of pose 0 against the dataset's own depth image 0.
      const auto ref = idmp::read_depth_png((dir / "results/depth000000.png").string(), 6553.5);
      std::vector<double> diff;
      for (std::size_t i = 0; i < ref.depth_m.size() && ref.width == frames[0].depth.width; ++i)
        if (ref.depth_m[i] > 0 && frames[0].depth.depth_m[i] > 0) diff.push_back(std::abs(ref.depth_m[i] - frames[0].depth.depth_m[i]));
      std::printf("  frame 0 vs results/depth000000.png: median |dz| %.2f mm over %zu pixels\n", 1e3 * pct(diff, 50), diff.size());
    }
  }
  Eigen::Matrix3Xd S(3, static_cast<Eigen::Index>(samples.size()));
  for (std::size_t i = 0; i < samples.size(); ++i) S.col(static_cast<Eigen::Index>(i)) = samples[i];
  std::vector<double> sd(samples.size()), sg(3 * samples.size());
  sim.ground_truth(0, S, sd, sg);
  std::vector<Eigen::Index> keep;
  for (std::size_t i = 0; i < sd.size(); ++i)
    if (sd[i] <= kMaxEvalDistance_m) keep.push_back(static_cast<Eigen::Index>(i));
  const Eigen::Matrix3Xd Q = S(Eigen::all, keep);
  const auto nq = static_cast<std::size_t>(Q.cols());
  std::vector<double> dt(nq), gt(3 * nq), d(nq), g(3 * nq);
  sim.ground_truth(0, Q, dt, gt);
  std::printf("  %zu queries in the observed free space within %.1f m of the mesh; render %.1f ms/frame\n", nq,
              kMaxEvalDistance_m, render_ms / s.frames);
  std::printf("  res_m  train_pts  ms/frame med   p95   mean  query_us  RMSE_cm  MAE_cm  med|e|_cm  grad_cos mean  p05\n");

  nlohmann::ordered_json out = {{"dataset", "replica-office0"}, {"frames", s.frames}, {"every", a.every},
                                {"threads", a.threads}, {"queries", nq}, {"results", nlohmann::json::array()}};
  std::vector<char> observed;  // from the first (finest) map, so every resolution scores the same subset
  for (double res : a.resolutions) {
    idmp::MapperConfig cfg = idmp::MapperConfig{}.at_resolution(res);
    if (!a.config.empty()) cfg = idmp::config_from_file(a.config, cfg);  // the CLI's --config + --resolution rule
    idmp::Mapper mapper(cfg);
    std::vector<double> ms;
    std::size_t removed = 0, inserted = 0, points_in = 0;
    // Baseline map: one centroid per voxel of every rendered pixel (noise-free depth: the ideal point map).
    eval_real::VoxelUnion pixel_union(res);
    for (int f = 0; f < s.frames; ++f) {
      const auto frames = sim.render_all(f);
      const auto t0 = Clock::now();
      const idmp::UpdateStats st = mapper.update(frames);
      removed += st.removed, inserted += st.inserted, points_in += st.points_in;
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      eval_real::for_each_valid_point(frames[0], [&](const Eigen::Vector3d& p_W) { pixel_union.add(p_W); });
    }
    const auto snap = mapper.snapshot();
    const auto tq = Clock::now();
    snap->query(Q, {d, g, {}});
    const double query_us = std::chrono::duration<double, std::micro>(Clock::now() - tq).count() / static_cast<double>(nq);
    if (observed.empty()) observed = observed_mask(Q, dt, gt, mapper.training_points(), 0.05);
    std::vector<double> abs_e, cosv, abs_obs, cos_obs;
    double sq = 0, sq_obs = 0;
    for (std::size_t i = 0; i < nq; ++i) {
      const double e = std::isfinite(d[i]) ? d[i] - dt[i] : 1e3;
      sq += e * e;
      abs_e.push_back(std::abs(e));
      const Eigen::Vector3d a3(g[3 * i], g[3 * i + 1], g[3 * i + 2]), b3(gt[3 * i], gt[3 * i + 1], gt[3 * i + 2]);
      const double c = dt[i] >= kGradMinDistance_m && a3.norm() > 1e-9 ? a3.dot(b3) / (a3.norm() * b3.norm()) : std::nan("");
      if (std::isfinite(c)) cosv.push_back(c);
      if (observed[i]) {
        sq_obs += e * e;
        abs_obs.push_back(std::abs(e));
        if (std::isfinite(c)) cos_obs.push_back(c);
      }
    }
    double cos_obs_mean = 0;
    for (double x : cos_obs) cos_obs_mean += x;
    cos_obs_mean /= std::max<double>(1.0, static_cast<double>(cos_obs.size()));
    const double rmse_obs = std::sqrt(sq_obs / std::max<double>(1.0, static_cast<double>(abs_obs.size())));
    double mae = 0, cmean = 0, msum = 0;
    for (double x : abs_e) mae += x;
    for (double x : cosv) cmean += x;
    for (double x : ms) msum += x;
    mae /= static_cast<double>(nq);
    cmean /= std::max<double>(1.0, static_cast<double>(cosv.size()));
    const double rmse = std::sqrt(sq / static_cast<double>(nq));
    std::printf("  %.3f  %9zu  %12.1f %6.1f %6.1f  %8.3f  %7.2f  %6.2f  %9.2f  %13.4f  %.4f\n", res, snap->num_training_points(),
                pct(ms, 50), pct(ms, 95), msum / s.frames, query_us, 100 * rmse, 100 * mae, 100 * pct(abs_e, 50), cmean, pct(cosv, 5));
    // Where the large errors come from: the map's nearest training point (exact, brute force while small)
    // tells a GP error (field far from the nearest-point distance) from a map that lacks the surface.
    std::size_t big = 0, over = 0, big_np_agrees = 0;
    const Eigen::Matrix3Xd P = mapper.training_points();
    for (std::size_t i = 0; i < nq; ++i) {
      if (!(std::abs(d[i] - dt[i]) > 0.05)) continue;
      ++big;
      if (d[i] > dt[i]) ++over;
      if (P.cols() <= 50000) {
        const double dn = (P.colwise() - Q.col(static_cast<Eigen::Index>(i))).colwise().norm().minCoeff();
        if (std::abs(dn - d[i]) < 0.05) ++big_np_agrees;
      }
    }
    std::printf("         observed-surface subset (%zu queries, closest mesh point within 5 cm of the 1st map): RMSE %.2f cm, "
                "med|e| %.2f cm, grad cos mean %.4f p05 %.4f\n", abs_obs.size(), 100 * rmse_obs, 100 * pct(abs_obs, 50),
                cos_obs_mean, pct(cos_obs, 5));
    std::printf("         points in %zu, inserted %zu, removed %zu (a static scene: removals are lost structure)\n", points_in,
                inserted, removed);
    std::printf("         |e| > 5 cm: %.1f %% of queries, %.0f %% of them over-estimated (surface missing from the map)%s\n",
                100.0 * static_cast<double>(big) / static_cast<double>(nq), big ? 100.0 * static_cast<double>(over) / static_cast<double>(big) : 0.0,
                P.cols() <= 50000 ? (", " + std::to_string(big ? 100 * big_np_agrees / big : 0) + " % agree with the map's nearest training point").c_str() : "");
    // Map content vs regression: exact nearest-point distance over the map's own points and over the union.
    const Eigen::Matrix3Xd Q_obs = Q(Eigen::all, observed_index(observed));
    const auto dt_obs = gather(dt, observed);
    const double rmse_np_map = rmse_of(eval_real::NearestPoint(P).distances_m(Q_obs), dt_obs);
    const Eigen::Matrix3Xd U = pixel_union.centroids();
    const double rmse_np_union = rmse_of(eval_real::NearestPoint(U).distances_m(Q_obs), dt_obs);
    std::printf("         observed subset, exact nearest point: over the map's %td points RMSE %.2f cm; over a %.0f mm voxel "
                "union of every pixel (%td voxels) RMSE %.2f cm\n", P.cols(), 100 * rmse_np_map, 1e3 * res, U.cols(),
                100 * rmse_np_union);
    std::fflush(stdout);
    out["results"].push_back({{"resolution_m", res}, {"train_points", snap->num_training_points()},
                              {"update_ms_median", pct(ms, 50)}, {"update_ms_p95", pct(ms, 95)},
                              {"update_ms_mean", msum / s.frames}, {"query_us_per_point", query_us},
                              {"distance_rmse_m", rmse}, {"distance_mae_m", mae}, {"distance_median_abs_m", pct(abs_e, 50)},
                              {"grad_cos_mean", cmean}, {"grad_cos_p05", pct(cosv, 5)}, {"grad_queries", cosv.size()},
                              {"observed_queries", abs_obs.size()}, {"observed_distance_rmse_m", rmse_obs},
                              {"observed_distance_median_abs_m", pct(abs_obs, 50)}, {"observed_grad_cos_mean", cos_obs_mean},
                              {"observed_grad_cos_p05", pct(cos_obs, 5)}, {"inserted", inserted}, {"removed", removed},
                              {"observed_nearest_map_point_rmse_m", rmse_np_map},
                              {"observed_nearest_union_point_rmse_m", rmse_np_union}, {"union_voxels", U.cols()}});
  }
  if (!a.out.empty()) std::ofstream(a.out) << out.dump(2) << '\n';
  return 0;
} catch (const std::exception& e) {
  std::cerr << "eval_replica: " << e.what() << '\n';
  return 1;
}
