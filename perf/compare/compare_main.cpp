// idmp_compare: runs ONE method on ONE input in this process and prints one JSON line of metrics.
// run.sh starts one process per (method, resolution, threads, repetition) so ru_maxrss is per method.
//
//   idmp_compare --method idmp|octomap_edt|kdtree|kdtree_all --res 0.05 --scene ball_table [--threads 1] [--rep 0]
//   idmp_compare --method ... --res 0.05 --scene replica:/path/to/replica-office0 [--every 20] [--frames 50]
//   idmp_compare --method ... --res 0.05 --scene 7scenes:/path/to/redkitchen --frames 100   (speed only)
//
// Scenes with ground truth (simulator): ball_table (fixed camera, moving ball) and replica (the office0
// mesh rendered by idmp::sim along every --every-th pose of traj.txt). A replica folder without the mesh
// or the trajectory prints a note on stderr and exits 0 without a JSON line (run.sh skips it anyway).
#include <idmp/io/mesh_io.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <idmp/sim/scenario.hpp>
#include <idmp/sim/simulator.hpp>
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <string>

#include "mapping/backproject.hpp"
#include "method.hpp"

namespace {
using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
double maxrss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}
double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Queries for one evaluation frame: half uniform in the box, half within 0.1 m of the surfaces
// (around that frame's points downsampled at a fixed 2 cm, so every method and resolution gets the
// same queries).
Eigen::Matrix3Xd make_queries(const Eigen::Matrix3Xd& surf, const cmp::Box& box, int n_each, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1), um1(-1, 1);
  Eigen::Matrix3Xd q(3, 2 * n_each);
  for (int i = 0; i < n_each; ++i)
    for (int k = 0; k < 3; ++k) q(k, i) = box.lo[k] + u01(rng) * (box.hi[k] - box.lo[k]);
  std::uniform_int_distribution<Eigen::Index> pick(0, surf.cols() - 1);
  for (int i = 0; i < n_each; ++i) {
    Eigen::Vector3d o;
    do o = {um1(rng), um1(rng), um1(rng)};
    while (o.squaredNorm() > 1);
    Eigen::Vector3d x = surf.col(pick(rng)) + 0.1 * o;
    x = x.cwiseMax(box.lo).cwiseMin(box.hi);
    q.col(n_each + i) = x;
  }
  return q;
}

struct Band {
  double lo, hi;
  double se = 0, ae = 0, cos = 0;
  std::size_t n = 0, ncos = 0, invalid = 0;
};

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// Every depth sample seen so far, as a sorted set of 1 cm cell keys (8 bytes per cell, so the
// evaluation adds little to the method's peak RSS). A query counts as "observed" on a moving-camera
// scene when a sample lies in the 3x3x3 cells around its exact closest surface point (1-3.5 cm).
class SeenSurface {
 public:
  static constexpr double kCell = 0.01;
  void add(const idmp::DepthFrame& f, int stride) {
    const auto& K = f.intrinsics;
    const Eigen::Matrix3d R = f.T_W_C.linear();
    const Eigen::Vector3d t = f.T_W_C.translation();
    std::vector<std::uint64_t> k;
    for (int v = 0; v < K.height; v += stride)
      for (int u = 0; u < K.width; u += stride) {
        const double z = f.depth.at(u, v);
        if (!(z > K.depth_min_m && z < K.depth_max_m)) continue;
        const Eigen::Vector3d p = R * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z) + t;
        k.push_back(key(p));
      }
    std::sort(k.begin(), k.end());
    k.erase(std::unique(k.begin(), k.end()), k.end());
    std::vector<std::uint64_t> merged;
    merged.reserve(keys_.size() + k.size());
    std::set_union(keys_.begin(), keys_.end(), k.begin(), k.end(), std::back_inserter(merged));
    keys_.swap(merged);
  }
  bool near(const Eigen::Vector3d& c) const {
    const Eigen::Vector3d g = (c / kCell).array().floor();
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (std::binary_search(keys_.begin(), keys_.end(), pack(g.x() + dx, g.y() + dy, g.z() + dz))) return true;
    return false;
  }
  std::size_t size() const { return keys_.size(); }

 private:
  static std::uint64_t pack(double x, double y, double z) {
    constexpr std::int64_t off = 1 << 20;  // +-10 km at 1 cm
    return (static_cast<std::uint64_t>(static_cast<std::int64_t>(x) + off) << 42) |
           (static_cast<std::uint64_t>(static_cast<std::int64_t>(y) + off) << 21) |
           static_cast<std::uint64_t>(static_cast<std::int64_t>(z) + off);
  }
  static std::uint64_t key(const Eigen::Vector3d& p) {
    const Eigen::Vector3d g = (p / kCell).array().floor();
    return pack(g.x(), g.y(), g.z());
  }
  std::vector<std::uint64_t> keys_;
};

// traj.txt: one flattened row-major 4x4 T_W_C per line. The rotation is re-orthonormalised (the text
// keeps ~16 digits, the simulator rejects non-rigid poses).
std::vector<Eigen::Isometry3d> read_replica_traj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<Eigen::Isometry3d> out;
  for (std::string line; std::getline(in, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream s(line);
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i)
      if (!(s >> M(i / 4, i % 4))) throw std::runtime_error(path + ": line " + std::to_string(out.size() + 1) + ": expected 16 numbers");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    T.linear() = svd.matrixU() * svd.matrixV().transpose();
    T.translation() = M.topRightCorner<3, 1>();
    out.push_back(T);
  }
  return out;
}
}  // namespace

int main(int argc, char** argv) try {
  const auto t_start = Clock::now();
  std::map<std::string, std::string> a{{"--method", "idmp"}, {"--res", "0.05"}, {"--scene", "ball_table"},
                                       {"--threads", "1"}, {"--frames", "0"}, {"--queries", "4000"},
                                       {"--edt-max-dist", "2.0"}, {"--every", "20"}, {"--rep", "0"},
                                       {"--replica-depth-max", "8.0"}};
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!a.count(argv[i])) { std::cerr << "unknown option " << argv[i] << "\n"; return 2; }
    a[argv[i]] = argv[i + 1];
  }
  const std::string method = a["--method"], scene = a["--scene"];
  const double res = std::stod(a["--res"]), edt_max = std::stod(a["--edt-max-dist"]);
  const int threads = std::stoi(a["--threads"]), n_each = std::stoi(a["--queries"]);
  const int every = std::max(1, std::stoi(a["--every"])), rep = std::stoi(a["--rep"]);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));

  const bool is_7s = scene.rfind("7scenes:", 0) == 0, is_replica = scene.rfind("replica:", 0) == 0;
  const bool sim = !is_7s;
  std::string scene_name = scene;
  std::unique_ptr<idmp::sim::Simulator> simu;
  std::unique_ptr<idmp::SequenceReader> seq;
  int frames = std::stoi(a["--frames"]);
  cmp::Box box;
  int ball = -1;
  double ball_r = 0;
  std::ostringstream extra;  // scene-specific JSON fields
  if (is_replica) {
    // Replica office0: the ground-truth mesh rendered by the project's simulator along traj.txt.
    const fs::path dir = scene.substr(8);
    if (!fs::exists(dir / "office0_mesh.ply") || !fs::exists(dir / "traj.txt") || !fs::exists(dir / "cam_params.json")) {
      std::cerr << "idmp_compare: skipped (no Replica office0 data at " << dir.string() << ")\n";
      return 0;
    }
    scene_name = "replica-office0";
    // Intrinsics through the library's replica reader (cam_params.json); it also gives the dataset's own
    // depth for the few shipped frames, used below to check the pose convention.
    const auto reader = idmp::SequenceReader::open(dir.string(), "replica");
    idmp::PinholeIntrinsics K = reader->camera(0).intrinsics;
    K.depth_max_m = std::stod(a["--replica-depth-max"]);  // office0 is ~5 m across (eval_replica: 8 m)
    const auto traj = read_replica_traj((dir / "traj.txt").string());
    std::vector<idmp::sim::Keyframe> keys;
    for (std::size_t i = 0; i < traj.size() && (frames <= 0 || static_cast<int>(keys.size()) < frames); i += static_cast<std::size_t>(every))
      keys.push_back({static_cast<double>(keys.size()), traj[i]});
    frames = static_cast<int>(keys.size());
    idmp::sim::Scenario s;
    s.name = scene_name;
    s.frames = frames;
    s.dt_s = 1.0;  // frame i sits exactly on key i
    idmp::TriangleMesh mesh = idmp::load_mesh((dir / "office0_mesh.ply").string());
    box.lo = mesh.vertices.cast<double>().rowwise().minCoeff();
    box.hi = mesh.vertices.cast<double>().rowwise().maxCoeff();
    s.objects.push_back({"office0", std::move(mesh), idmp::sim::Motion::fixed(Eigen::Isometry3d::Identity())});
    idmp::sim::SimCamera cam;
    cam.name = "cam0";
    cam.intrinsics = K;
    cam.motion = idmp::sim::Motion::keyframed(keys, idmp::sim::Motion::Interpolation::Step);
    s.cameras.push_back(cam);
    simu = std::make_unique<idmp::sim::Simulator>(std::move(s));
    // Pose convention check: our render of traj pose 0 against the dataset's depth000000.png.
    double dz_med = NAN;
    if (reader->num_frames() > 0 && reader->timestamp_s(0) == 0.0) {
      const auto ref = reader->frame(0);
      const auto ren = simu->render(0, 0);
      std::vector<double> dz;
      for (std::size_t i = 0; i < ren.depth.depth_m.size() && i < ref[0].depth.depth_m.size(); ++i)
        if (ren.depth.depth_m[i] > 0 && ref[0].depth.depth_m[i] > 0) dz.push_back(std::abs(ren.depth.depth_m[i] - ref[0].depth.depth_m[i]));
      dz_med = median(dz);
    }
    extra << ",\"first_pose\":0,\"last_pose\":" << every * (frames - 1) << ",\"every\":" << every << ",\"traj_poses\":" << traj.size() << ",\"depth_max_m\":" << K.depth_max_m
          << ",\"frame0_vs_dataset_dz_median_mm\":" << num(1e3 * dz_med);
  } else if (sim) {
    simu = std::make_unique<idmp::sim::Simulator>(idmp::sim::resolve_scenario(scene));
    if (frames <= 0) frames = simu->frame_count();
    // Workspace around the table, floor included: 2.4 x 2.2 x 2 m (queries up to 2 m from surfaces).
    box = {{-1.2, -1.0, 0.0}, {1.2, 1.2, 2.0}};
    const auto& objs = simu->scenario().objects;
    for (std::size_t i = 0; i < objs.size(); ++i)
      if (objs[i].name == "ball") {
        ball = static_cast<int>(i);
        ball_r = std::get<idmp::sim::SphereShape>(objs[i].shape).radius_m;
      }
  } else {
    seq = idmp::SequenceReader::open(scene.substr(8), "7scenes");
    scene_name = "7scenes-redkitchen";
    if (frames <= 0) frames = static_cast<int>(seq->num_frames());
    frames = std::min<int>(frames, static_cast<int>(seq->num_frames()));
    // Box of every 10th frame's points (untimed pre-pass) padded by 0.3 m.
    box.lo.setConstant(1e9);
    box.hi.setConstant(-1e9);
    for (int f = 0; f < frames; f += 10) {
      auto fr = seq->frame(static_cast<std::size_t>(f));
      auto p = idmp::detail::backproject_downsample(fr, 0.1, 4);
      if (p.cols()) { box.lo = box.lo.cwiseMin(p.rowwise().minCoeff()); box.hi = box.hi.cwiseMax(p.rowwise().maxCoeff()); }
    }
    box.lo.array() -= 0.3;
    box.hi.array() += 0.3;
  }
  auto get_frames = [&](int f) { return sim ? simu->render_all(f) : seq->frame(static_cast<std::size_t>(f)); };
  (void)get_frames(0);  // warm up the renderer / reader so the baseline includes them
  const double rss_base = maxrss_mb();

  std::unique_ptr<cmp::Method> m;
  if (method == "idmp") m = cmp::make_idmp(res);
  else if (method == "octomap_edt") m = cmp::make_octomap_edt(res, box, edt_max);
  else if (method == "kdtree") m = cmp::make_kdtree(res);
  else if (method == "kdtree_all") m = cmp::make_kdtree_all(res);
  else { std::cerr << "unknown method " << method << "\n"; return 2; }

  std::vector<Band> bands{{0.0, 0.1}, {0.1, 0.5}, {0.5, 2.0}};
  // Same bands restricted to queries whose nearest surface was observed. ball_table (fixed camera, the
  // ball moves): the camera sees it in this frame, i.e. exact distance within 1 cm of the distance to the
  // frame's dense (1 cm) back-projection. replica (static scene, moving camera): some frame so far saw
  // it (SeenSurface). The unfiltered bands also score surfaces no method ever observed.
  std::vector<Band> vbands = bands;
  auto dense = cmp::make_kdtree(0.01);
  SeenSurface seen;
  std::vector<double> dd, dg;
  std::vector<double> upd_ms, d, g, gt_d, gt_g;
  double q_ms = 0;
  std::size_t q_n = 0;
  int n_eval = 0;
  std::vector<long> ghosts_all(static_cast<std::size_t>(frames), 0), ghosts_f0(static_cast<std::size_t>(frames), 0);
  std::vector<Eigen::Vector3d> ball_c;
  std::size_t map_size = 0;
  // Order-independent digest of the raw answers (distance + gradient bits) at every evaluation frame,
  // for the determinism check across repetitions and thread counts.
  std::uint64_t digest = 1469598103934665603ull;
  auto mix = [&](double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, 8);
    digest = (digest ^ b) * 1099511628211ull;
  };

  for (int f = 0; f < frames; ++f) {
    const auto fr = get_frames(f);
    const auto t0 = Clock::now();
    m->update(fr);
    upd_ms.push_back(ms_since(t0));
    if (is_replica) for (const auto& x : fr) seen.add(x, 2);

    const bool eval = sim ? (f % 10 == 9 || f == frames - 1) : (f == frames - 1);
    if (sim && ball >= 0) {
      // Ghosts: map points within 2 cm of the ball's volume at an earlier frame that lie on no current
      // surface (exact distance > 2 cm + half a voxel diagonal).
      ball_c.push_back(simu->object_pose(ball, f).translation());
      const Eigen::Matrix3Xd mp = m->map_points();
      map_size = static_cast<std::size_t>(mp.cols());
      std::vector<Eigen::Index> cand_all;
      std::vector<char> in_f0;
      for (Eigen::Index i = 0; i < mp.cols(); ++i) {
        bool near_prev = false;
        for (int k = 0; k < f && !near_prev; ++k) near_prev = (mp.col(i) - ball_c[static_cast<std::size_t>(k)]).norm() <= ball_r + 0.02;
        if (near_prev) {
          cand_all.push_back(i);
          in_f0.push_back((mp.col(i) - ball_c[0]).norm() <= ball_r + 0.02);
        }
      }
      if (!cand_all.empty()) {
        Eigen::Matrix3Xd c(3, static_cast<Eigen::Index>(cand_all.size()));
        for (std::size_t i = 0; i < cand_all.size(); ++i) c.col(static_cast<Eigen::Index>(i)) = mp.col(cand_all[i]);
        std::vector<double> gd(cand_all.size());
        simu->ground_truth(f, c, gd);
        const double tol = 0.02 + m->point_extent_m();
        for (std::size_t i = 0; i < gd.size(); ++i)
          if (gd[i] > tol) {
            ++ghosts_all[static_cast<std::size_t>(f)];
            if (in_f0[i]) ++ghosts_f0[static_cast<std::size_t>(f)];
          }
      }
    }
    if (!eval) continue;
    const Eigen::Matrix3Xd surf = idmp::detail::backproject_downsample(fr, 0.02, 1);
    if (surf.cols() == 0) continue;
    const Eigen::Matrix3Xd q = make_queries(surf, box, n_each, 1000u + static_cast<unsigned>(f));
    ++n_eval;
    const auto tq = Clock::now();
    m->query(q, d, g);
    const double this_q = ms_since(tq);
    q_ms += this_q;
    q_n += static_cast<std::size_t>(q.cols());
    for (std::size_t i = 0; i < d.size(); ++i) {
      mix(d[i]);
      for (int k = 0; k < 3; ++k) mix(g[3 * i + static_cast<std::size_t>(k)]);
    }
    if (!sim) continue;
    gt_d.resize(d.size());
    gt_g.resize(g.size());
    simu->ground_truth(f, q, gt_d, gt_g);
    std::vector<char> obs(d.size(), 0);
    if (is_replica) {
      for (std::size_t i = 0; i < d.size(); ++i) {
        const Eigen::Vector3d gq(gt_g[3 * i], gt_g[3 * i + 1], gt_g[3 * i + 2]);
        obs[i] = seen.near(q.col(static_cast<Eigen::Index>(i)) - gt_d[i] * gq);
      }
    } else {
      dense->update(fr);
      dense->query(q, dd, dg);
      for (std::size_t i = 0; i < d.size(); ++i) obs[i] = std::abs(dd[i] - gt_d[i]) < 0.01;
    }
    for (std::size_t i = 0; i < d.size(); ++i)
      for (int set = 0; set < 2; ++set)
      for (auto& b : set ? vbands : bands) {
        if (set && !obs[i]) continue;
        if (!(gt_d[i] >= b.lo && gt_d[i] < b.hi)) continue;
        if (!std::isfinite(d[i]) || d[i] < 0) { ++b.invalid; continue; }
        const double e = d[i] - gt_d[i];
        b.se += e * e;
        b.ae += std::abs(e);
        ++b.n;
        if (gt_d[i] >= 0.01) {
          // Cosine similarity: both gradients normalised (IDMP's is the true derivative, not unit length).
          double c = 0, n1 = 0, n2 = 0;
          for (int k = 0; k < 3; ++k) {
            const double x = g[3 * i + static_cast<std::size_t>(k)], y = gt_g[3 * i + static_cast<std::size_t>(k)];
            c += x * y; n1 += x * x; n2 += y * y;
          }
          b.cos += (n1 > 0 && n2 > 0) ? c / std::sqrt(n1 * n2) : 0.0;
          ++b.ncos;
        }
      }
  }

  map_size = static_cast<std::size_t>(m->map_points().cols());
  // Frame from which the ghosts of the ball's frame-0 volume stay at 0; and the ideal (the frame the
  // ball itself has moved 2 cm clear of its frame-0 volume).
  int clear_f0 = -1, ideal_f0 = -1;
  if (sim && ball >= 0) {
    for (int f = frames - 1; f >= 0; --f)
      if (ghosts_f0[static_cast<std::size_t>(f)] > 0) { clear_f0 = f + 1; break; }
    if (clear_f0 < 0) clear_f0 = 0;
    for (int f = 0; f < frames; ++f)
      if ((ball_c[static_cast<std::size_t>(f)] - ball_c[0]).norm() > 2 * ball_r + 0.02) { ideal_f0 = f; break; }
  }
  long gmax = 0;
  double gmean = 0;
  for (long v : ghosts_all) { gmax = std::max(gmax, v); gmean += static_cast<double>(v); }
  gmean /= std::max(1, frames);

  std::ostringstream o;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(digest));
  o << "{\"method\":\"" << method << "\",\"res\":" << res << ",\"scene\":\"" << scene_name << "\",\"frames\":" << frames
    << ",\"threads\":" << threads << ",\"rep\":" << rep << ",\"update_ms_median\":" << num(median(upd_ms))
    << ",\"update_ms_mean\":" << num(std::accumulate(upd_ms.begin(), upd_ms.end(), 0.0) / static_cast<double>(upd_ms.size()))
    << ",\"update_ms_total\":" << num(std::accumulate(upd_ms.begin(), upd_ms.end(), 0.0))
    << ",\"query_us_per_point\":" << num(q_n ? 1000.0 * q_ms / static_cast<double>(q_n) : NAN)
    << ",\"queries\":" << q_n << ",\"eval_frames\":" << n_eval << ",\"queries_per_half\":" << n_each << ",\"map_points\":" << map_size << ",\"rss_peak_mb\":" << num(maxrss_mb())
    << ",\"rss_base_mb\":" << num(rss_base) << ",\"wall_s\":" << num(ms_since(t_start) / 1000.0) << ",\"answer_digest\":\"" << hex << "\"" << extra.str() << m->extra_json();
  if (is_replica) o << ",\"seen_cells_1cm\":" << seen.size();
  if (sim) {
    for (std::size_t b = 0; b < bands.size(); ++b) {
      const auto& B = bands[b];
      o << ",\"rmse_" << b << "\":" << num(std::sqrt(B.se / static_cast<double>(B.n))) << ",\"mae_" << b << "\":" << num(B.ae / static_cast<double>(B.n))
        << ",\"cos_" << b << "\":" << num(B.cos / static_cast<double>(B.ncos)) << ",\"n_" << b << "\":" << B.n << ",\"invalid_" << b
        << "\":" << B.invalid;
    }
    for (std::size_t b = 0; b < vbands.size(); ++b) {
      const auto& B = vbands[b];
      o << ",\"vrmse_" << b << "\":" << num(std::sqrt(B.se / static_cast<double>(B.n))) << ",\"vmae_" << b << "\":" << num(B.ae / static_cast<double>(B.n))
        << ",\"vcos_" << b << "\":" << num(B.cos / static_cast<double>(B.ncos)) << ",\"vn_" << b << "\":" << B.n;
    }
    if (ball >= 0) {
      o << ",\"ghost_max\":" << gmax << ",\"ghost_mean\":" << num(gmean) << ",\"ghost_last\":" << ghosts_all.back()
        << ",\"f0_clear_frame\":" << clear_f0 << ",\"ball_leaves_f0_frame\":" << ideal_f0 << ",\"ghosts_per_frame\":[";
      for (int f = 0; f < frames; ++f) o << (f ? "," : "") << ghosts_all[static_cast<std::size_t>(f)];
      o << "]";
    }
  }
  o << "}";
  std::cout << o.str() << std::endl;
  return 0;
} catch (const std::exception& e) {
  std::cerr << "idmp_compare: " << e.what() << "\n";
  return 1;
}
