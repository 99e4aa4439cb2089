// Dynamic-scene fidelity against what the cameras have actually seen (issue 11, open-background arm).
//
// The exact scene distance (the demo's reference) also counts surfaces no camera ever saw (backs of
// boxes, the table's underside), which no map can hold. Here the reference in frame k is the exact
// nearest-point distance to a 5 mm voxel union of
//   * every noise-free pixel of a static object seen in frames 0..k (static content stays known), and
//   * the noise-free pixels of moving objects in frame k only (what a moving object left must clear),
// rendered from the same cameras. The mapper itself sees the scenario's noisy frames. Rows: the field,
// and the exact nearest point over the map's own training points (map content without regression).
// Ghosts: training points more than 2 / 5 cm from that reference.
#include <idmp/io/config_json.hpp>
#include <idmp/mapper.hpp>
#include <idmp/sim/simulator.hpp>
#include <nlohmann/json.hpp>
#include <oneapi/tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "eval_real_support.hpp"

using idmp::InvalidInput;

namespace {

constexpr double kRefVoxel_m = 0.005;
constexpr double kStaticTol_m = 0.002;  // a noise-free pixel this close to a static object is static
constexpr double kGridStep_m = 0.05;

struct Args {
  std::string scenario = "arm_workcell", config, out, dump;
  double resolution_m = 0.02, within_m = 0.5;
  int every = 5;
  long threads = 2;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help") {
      std::cout << "usage: eval_dynamic [--scenario NAME|FILE] [--resolution M] [--within M] [--every K]\n"
                   "                    [--threads N] [--config MAPPER.json] [--out RESULT.json] [--dump LAST.csv]\n"
                   "  --dump CSV  the last frame's queries: x,y,z,reference,field,own_points,path distance (m);\n"
                   "              CSV.ghosts.csv: its training points more than 2 cm from the reference\n";
      std::exit(0);
    }
    if (i + 1 >= argc) throw InvalidInput(k + ": missing value (or unknown argument)");
    const std::string v = argv[++i];
    auto num = [&](double lo) {
      std::size_t pos = 0;
      double x = std::nan("");
      try { x = std::stod(v, &pos); } catch (const std::exception&) { pos = 0; }
      if (pos != v.size() || !(x >= lo) || !std::isfinite(x))
        throw InvalidInput(k + ": expected a number >= " + std::to_string(lo) + ", got '" + v + "'");
      return x;
    };
    if (k == "--scenario") a.scenario = v;
    else if (k == "--config") a.config = v;
    else if (k == "--out") a.out = v;
    else if (k == "--dump") a.dump = v;
    else if (k == "--resolution") a.resolution_m = num(0.005);
    else if (k == "--within") a.within_m = num(0.01);
    else if (k == "--every") a.every = static_cast<int>(num(1));
    else if (k == "--threads") a.threads = static_cast<long>(num(1));
    else throw InvalidInput("unknown argument '" + k + "' (see --help)");
  }
  return a;
}

idmp::sim::Scenario noise_free(idmp::sim::Scenario s, bool static_only) {
  for (auto& c : s.cameras) c.noise_sigma_m = c.noise_sigma_per_m2 = c.dropout_prob = 0.0;
  if (static_only)
    std::erase_if(s.objects, [](const idmp::sim::SimObject& o) { return o.motion.kind != idmp::sim::Motion::Kind::Static; });
  return s;
}

Eigen::Matrix3Xd concat(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  Eigen::Matrix3Xd c(3, a.cols() + b.cols());
  c << a, b;
  return c;
}

struct Rms {
  double sq = 0, sum = 0;
  std::size_t n = 0;
  void add(double e) { sq += e * e, sum += e, ++n; }
  double value() const { return n ? std::sqrt(sq / static_cast<double>(n)) : std::nan(""); }
  double mean() const { return n ? sum / static_cast<double>(n) : std::nan(""); }
};

}  // namespace

int main(int argc, char** argv) try {
  const Args a = parse(argc, argv);
  tbb::global_control threads_limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(a.threads));
  const idmp::sim::Scenario scenario = idmp::sim::resolve_scenario(a.scenario);
  idmp::sim::Simulator sim(scenario), clean(noise_free(scenario, false));
  const idmp::sim::Scenario statics = noise_free(scenario, true);
  if (statics.objects.empty()) throw InvalidInput(a.scenario + ": no static object to keep");
  idmp::sim::Simulator static_sim(statics);

  idmp::MapperConfig cfg = idmp::MapperConfig{}.at_resolution(a.resolution_m);
  if (!a.config.empty()) cfg = idmp::config_from_file(a.config, cfg);
  idmp::Mapper mapper(cfg);

  eval_real::VoxelUnion seen_static(kRefVoxel_m, 1 << 18), moving_now(kRefVoxel_m, 1 << 14);
  eval_real::VoxelUnion moving_ever(a.within_m / 5, 1 << 12);  // marks the moving objects' path
  nlohmann::ordered_json rows = nlohmann::json::array();
  Rms pooled_field[2], pooled_own[2], pooled_path_field[2];  // [0] moving object in view, [1] not
  std::printf("frame moving_px train_pts | RMSE cm within %.2f m: field / own points | near path: field (mean) | ghosts >2cm >5cm\n",
              a.within_m);
  for (int f = 0; f < sim.frame_count(); ++f) {
    mapper.update(sim.render_all(f));
    moving_now.clear();
    std::size_t moving_px = 0;
    for (const auto& frame : clean.render_all(f)) {
      std::vector<Eigen::Vector3d> px;
      eval_real::for_each_valid_point(frame, [&](const Eigen::Vector3d& p) { px.push_back(p); });
      Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(px.size()));
      for (std::size_t i = 0; i < px.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = px[i];
      std::vector<double> d_static(px.size());
      static_sim.ground_truth(f, P, d_static);
      for (std::size_t i = 0; i < px.size(); ++i) {
        if (d_static[i] <= kStaticTol_m) {
          seen_static.add(px[i]);
        } else {
          moving_now.add(px[i]), moving_ever.add(px[i]), ++moving_px;
        }
      }
    }
    if (f % a.every != 0 && f != sim.frame_count() - 1) continue;

    const Eigen::Matrix3Xd R = concat(seen_static.centroids(), moving_now.centroids());
    const eval_real::NearestPoint ref(R);
    const Eigen::Matrix3Xd train = mapper.training_points();
    const eval_real::NearestPoint own(train);
    const Eigen::Vector3d lo = R.rowwise().minCoeff().array() - a.within_m, hi = R.rowwise().maxCoeff().array() + a.within_m;
    const Eigen::Matrix3Xd G = eval_real::grid_points(lo, hi, kGridStep_m);
    const std::vector<double> dref = ref.distances_m(G);
    std::vector<Eigen::Index> keep;
    for (Eigen::Index k = 0; k < G.cols(); ++k)
      if (dref[static_cast<std::size_t>(k)] <= a.within_m) keep.push_back(k);
    const Eigen::Matrix3Xd Q = G(Eigen::all, keep);
    std::vector<double> d_field(keep.size());
    mapper.snapshot()->query(Q, {d_field, {}, {}});
    const std::vector<double> d_own = own.distances_m(Q);
    const Eigen::Matrix3Xd path = moving_ever.centroids();
    const eval_real::NearestPoint near_path(path);
    const std::vector<double> d_path = near_path.distances_m(Q);

    const int slot = moving_px > 0 ? 0 : 1;
    Rms field, own_pts, path_field;
    for (std::size_t i = 0; i < keep.size(); ++i) {
      const double r = dref[static_cast<std::size_t>(keep[i])];
      field.add(d_field[i] - r), own_pts.add(d_own[i] - r);
      pooled_field[slot].add(d_field[i] - r), pooled_own[slot].add(d_own[i] - r);
      if (d_path[i] <= a.within_m) path_field.add(d_field[i] - r), pooled_path_field[slot].add(d_field[i] - r);
    }
    if (!a.dump.empty() && f == sim.frame_count() - 1) {
      std::ofstream csv(a.dump);
      csv << "x,y,z,reference,field,own_points,path\n";
      for (std::size_t i = 0; i < keep.size(); ++i)
        csv << Q(0, static_cast<Eigen::Index>(i)) << ',' << Q(1, static_cast<Eigen::Index>(i)) << ','
            << Q(2, static_cast<Eigen::Index>(i)) << ',' << dref[static_cast<std::size_t>(keep[i])] << ',' << d_field[i]
            << ',' << d_own[i] << ',' << d_path[i] << '\n';
      if (!csv) throw InvalidInput("--dump " + a.dump + ": write failed");
    }
    const std::vector<double> d_train = ref.distances_m(train);
    std::size_t g2 = 0, g5 = 0;
    for (double d : d_train) g2 += d > 0.02, g5 += d > 0.05;
    if (!a.dump.empty() && f == sim.frame_count() - 1) {
      std::ofstream csv(a.dump + ".ghosts.csv");
      csv << "x,y,z,reference\n";
      for (std::size_t i = 0; i < d_train.size(); ++i)
        if (d_train[i] > 0.02)
          csv << train(0, static_cast<Eigen::Index>(i)) << ',' << train(1, static_cast<Eigen::Index>(i)) << ','
              << train(2, static_cast<Eigen::Index>(i)) << ',' << d_train[i] << '\n';
    }
    const double nt = static_cast<double>(std::max<Eigen::Index>(train.cols(), 1));
    std::printf("%5d %9zu %9td | %6.3f / %6.3f | %6.3f (%+6.3f) | %5zu (%.2f%%) %5zu (%.2f%%)\n", f, moving_px, train.cols(),
                100 * field.value(), 100 * own_pts.value(), 100 * path_field.value(), 100 * path_field.mean(), g2, 100 * g2 / nt, g5, 100 * g5 / nt);
    rows.push_back({{"frame", f}, {"moving_pixels", moving_px}, {"train_points", train.cols()}, {"queries", keep.size()},
                    {"rmse_field_m", field.value()}, {"rmse_own_points_m", own_pts.value()},
                    {"rmse_field_near_path_m", path_field.value()}, {"ghosts_over_2cm", g2}, {"ghosts_over_5cm", g5}});
  }
  const char* names[2] = {"moving object in view", "moving object out of view"};
  for (int s = 0; s < 2; ++s)
    std::printf("pooled, %s: field %.3f cm, own points %.3f cm, near path %.3f cm (%zu queries)\n", names[s],
                100 * pooled_field[s].value(), 100 * pooled_own[s].value(), 100 * pooled_path_field[s].value(), pooled_field[s].n);
  if (!a.out.empty()) {
    nlohmann::ordered_json j{{"scenario", a.scenario}, {"resolution_m", a.resolution_m}, {"within_m", a.within_m}, {"frames", rows}};
    for (int s = 0; s < 2; ++s)
      j[s == 0 ? "pooled_in_view" : "pooled_out_of_view"] = {{"rmse_field_m", pooled_field[s].value()},
                                                              {"rmse_own_points_m", pooled_own[s].value()},
                                                              {"rmse_field_near_path_m", pooled_path_field[s].value()}};
    std::ofstream(a.out) << j.dump(1) << '\n';
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "eval_dynamic: %s\n", e.what());
  return 1;
}
