// The dynamic demo (README command 1): simulate a scene with a moving object, map it frame by frame with
// the default Mapper, and measure the map against the simulator's exact ground truth. Writes into --out:
// frames.csv, slice PNGs (start / middle / end), train_points.ply, summary.txt and summary.json.
#include <idmp/io/config_json.hpp>
#include <idmp/io/points_io.hpp>
#include <idmp/io/slice_render.hpp>
#include <idmp/mapper.hpp>
#include <idmp/sim/simulator.hpp>
#include <nlohmann/json.hpp>
#include <oneapi/tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "dynamic_demo_metrics.hpp"

namespace fs = std::filesystem;
using idmp::InvalidInput;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double kGridStep_m = 0.05;  // evaluation grid spacing
constexpr double kGhostNear_m = 0.02;  // "near a surface / a former volume"
constexpr int kEvalEvery = 5;          // evaluate every 5th frame (and the last)
constexpr double kSlicePixel_m = 0.005;

struct Args {
  std::string out, scenario = "ball_table";
  int frames = 0;  // 0 = the scenario's own count
  long threads = 0;
};

Args parse_args(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h") {
      std::cout << "usage: idmp_demo --out DIR [--scenario ball_table|ball_table_2cam|arm_workcell] [--frames N] [--threads N]\n";
      std::exit(0);
    }
    if (i + 1 >= argc) throw InvalidInput("argument " + k + ": missing value (or unknown argument)");
    const std::string v = argv[++i];
    auto to_int = [&](long lo) {
      std::size_t pos = 0;
      long n = -1;
      try { n = std::stol(v, &pos); } catch (const std::exception&) { pos = 0; }
      if (pos != v.size() || n < lo) throw InvalidInput("argument " + k + ": expected an integer >= " + std::to_string(lo) + ", got '" + v + "'");
      return n;
    };
    if (k == "--out") a.out = v;
    else if (k == "--scenario") a.scenario = v;
    else if (k == "--frames") a.frames = static_cast<int>(to_int(1));
    else if (k == "--threads") a.threads = to_int(1);
    else throw InvalidInput("unknown argument '" + k + "' (see --help)");
  }
  if (a.out.empty()) throw InvalidInput("--out DIR is required");
  return a;
}

// Region evaluated: the table top's footprint grown by 0.4 m, from 1 cm above the top to 1 m above it.
// Above the top, every closest surface point is on an observable face (the top, the objects, the floor
// beside the table), so the errors measure the mapper rather than what a single view cannot see.
struct Region { Eigen::Vector3d lo{-1, -0.8, 0.76}, hi{1, 0.8, 1.75}; };

Region eval_region(const idmp::sim::Scenario& s) {
  Region r;
  for (const auto& o : s.objects)
    if (const auto* b = std::get_if<idmp::sim::BoxShape>(&o.shape); b && o.name == "table_top") {
      const Eigen::Vector3d c = o.motion.pose_at(0).translation(), h = b->half_extents_m;
      r.lo = Eigen::Vector3d(c.x() - h.x() - 0.4, c.y() - h.y() - 0.4, c.z() + h.z() + 0.01);
      r.hi = Eigen::Vector3d(c.x() + h.x() + 0.4, c.y() + h.y() + 0.4, c.z() + h.z() + 1.0);
    }
  return r;
}

Eigen::Matrix3Xd grid(const Region& r, double step) {
  const Eigen::Vector3i n = ((r.hi - r.lo) / step).array().floor().cast<int>() + 1;
  Eigen::Matrix3Xd Q(3, static_cast<Eigen::Index>(n.prod()));
  Eigen::Index k = 0;
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int l = 0; l < n.z(); ++l) Q.col(k++) = r.lo + step * Eigen::Vector3d(i, j, l);
  return Q;
}

// Two slices per picture frame: vertical (x-z) and horizontal (x-y) through the first moving object's
// position at mid-sequence, with the exact surfaces (white) and the training points near the plane.
void write_slices(const fs::path& dir, int frame, const idmp::sim::Simulator& sim, const idmp::Mapper& mapper,
                  const Region& r, const Eigen::Vector3d& through_W) {
  const auto snap = mapper.snapshot();
  const Eigen::Matrix3Xd P = mapper.training_points();
  for (int axis : {1, 2}) {
    idmp::SliceRenderOptions o;
    o.axis = axis;
    o.offset_m = through_W[axis];
    o.extent_m = axis == 1 ? std::array{r.lo.x() - 0.2, r.hi.x() + 0.2, 0.0, r.hi.z()}
                           : std::array{r.lo.x() - 0.2, r.hi.x() + 0.2, r.lo.y() - 0.2, r.hi.y() + 0.2};
    o.pixel_m = kSlicePixel_m;
    o.range_m = std::array{0.0, 1.0};  // fixed, so start / middle / end compare directly
    // Exact surfaces: pixel centres whose true distance is below ~half a pixel.
    const int w = static_cast<int>(std::ceil((o.extent_m[1] - o.extent_m[0]) / o.pixel_m - 1e-9));
    const int h = static_cast<int>(std::ceil((o.extent_m[3] - o.extent_m[2]) / o.pixel_m - 1e-9));
    Eigen::Matrix3Xd C(3, static_cast<Eigen::Index>(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) C.col(static_cast<Eigen::Index>(y) * w + x) = idmp::slice_pixel_centre_W(o, x, y);
    std::vector<double> dt(static_cast<std::size_t>(C.cols()));
    sim.ground_truth(frame, C, dt);
    idmp::SliceOverlay truth{Eigen::Matrix3Xd(3, 0), 1e-9, {255, 255, 255}, 0};
    std::vector<Eigen::Index> on;
    for (Eigen::Index k = 0; k < C.cols(); ++k)
      if (dt[static_cast<std::size_t>(k)] < 0.6 * o.pixel_m) on.push_back(k);
    truth.points_W = C(Eigen::all, on);
    o.overlays.push_back(truth);
    o.overlays.push_back({P, 0.5 * mapper.config().field.resolution_m, {255, 40, 200}, 0});
    char name[64];
    std::snprintf(name, sizeof name, "slice_%s_f%03d.png", axis == 1 ? "xz" : "xy", frame);
    idmp::write_slice_png((dir / name).string(), *snap, o);
  }
}

}  // namespace

int main(int argc, char** argv) try {
  const auto t_start = Clock::now();
  const Args args = parse_args(argc, argv);
  std::unique_ptr<tbb::global_control> threads_limit;
  if (args.threads > 0)
    threads_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, args.threads);
  const long threads = static_cast<long>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));

  idmp::sim::Simulator sim(idmp::sim::builtin_scenario(args.scenario));
  const int frames = args.frames ? std::min(args.frames, sim.frame_count()) : sim.frame_count();
  const fs::path out(args.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw InvalidInput("--out " + args.out + ": cannot create directory");

  const idmp::MapperConfig cfg{};  // library defaults on purpose: the demo shows what a user gets
  idmp::Mapper mapper(cfg);
  const Region region = eval_region(sim.scenario());
  const Eigen::Matrix3Xd Q = grid(region, kGridStep_m);
  const auto nq = static_cast<std::size_t>(Q.cols());
  int first_moving = -1;
  for (std::size_t k = 0; k < sim.scenario().objects.size() && first_moving < 0; ++k)
    if (sim.scenario().objects[k].motion.kind != idmp::sim::Motion::Kind::Static) first_moving = static_cast<int>(k);
  const Eigen::Vector3d through = first_moving >= 0 ? sim.object_pose(first_moving, frames / 2).translation()
                                                    : Eigen::Vector3d(0, 0, region.lo.z() + 0.1);

  std::ofstream csv(out / "frames.csv");
  csv << "frame,points_in,train_points,fused,removed,inserted,update_ms\n";
  std::vector<double> update_ms, d(nq), g(3 * nq), dt(nq), gt(3 * nq);
  std::vector<demo::Ghosts> ghosts;
  idmp::UpdateStats stage_sum;
  auto pooled = demo::make_bands(), last = demo::make_bands();
  int evaluations = 0;
  double query_us = 0;
  std::size_t removed_total = 0;
  for (int f = 0; f < frames; ++f) {
    const auto depth = sim.render_all(f);
    const auto t0 = Clock::now();
    const idmp::UpdateStats st = mapper.update(depth);
    update_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    removed_total += st.removed;
    stage_sum.ms_points += st.ms_points, stage_sum.ms_frustum_field += st.ms_frustum_field, stage_sum.ms_cull += st.ms_cull;
    stage_sum.ms_query += st.ms_query, stage_sum.ms_rules += st.ms_rules, stage_sum.ms_refit += st.ms_refit;
    csv << f << ',' << st.points_in << ',' << st.train_points << ',' << st.fused << ',' << st.removed << ','
        << st.inserted << ',' << update_ms.back() << '\n';
    ghosts.push_back(demo::count_ghosts(sim, f, mapper.training_points(), kGhostNear_m));
    if (f % kEvalEvery == 0 || f == frames - 1) {
      const auto snap = mapper.snapshot();
      const auto tq = Clock::now();
      snap->query(Q, {d, g, {}});
      query_us = std::chrono::duration<double, std::micro>(Clock::now() - tq).count();  // keeps the last
      sim.ground_truth(f, Q, dt, gt);
      demo::accumulate(pooled, d, g, dt, gt);
      ++evaluations;
      if (f == frames - 1) demo::accumulate(last, d, g, dt, gt);
    }
    if (f == 0 || f == frames / 2 || f == frames - 1) write_slices(out, f, sim, mapper, region, through);
  }
  csv.close();
  if (!csv) throw InvalidInput((out / "frames.csv").string() + ": write failed");
  const Eigen::Matrix3Xd P = mapper.training_points();
  idmp::write_points_ply((out / "train_points.ply").string(), P);

  std::size_t ghost_max = 0, ghost_frames = 0, free_max = 0, free_frames = 0;
  int ghost_argmax = -1, free_argmax = -1;
  std::vector<std::size_t> ghost_total, ghost_free;
  for (std::size_t f = 0; f < ghosts.size(); ++f) {
    ghost_total.push_back(ghosts[f].total);
    ghost_free.push_back(ghosts[f].in_free_space());
    if (ghosts[f].total > 0) ++ghost_frames;
    if (ghosts[f].in_free_space() > 0) ++free_frames;
    if (ghosts[f].total > ghost_max) ghost_max = ghosts[f].total, ghost_argmax = static_cast<int>(f);
    if (ghosts[f].in_free_space() > free_max) free_max = ghosts[f].in_free_space(), free_argmax = static_cast<int>(f);
  }
  const double nf = static_cast<double>(frames);
  const double runtime_s = std::chrono::duration<double>(Clock::now() - t_start).count();

  nlohmann::ordered_json j;
  j["scenario"] = args.scenario;
  j["frames"] = frames;
  j["cameras"] = sim.camera_count();
  j["threads"] = threads;
  j["update_ms_median"] = demo::percentile(update_ms, 50);
  j["update_ms_p95"] = demo::percentile(update_ms, 95);
  double sum = 0;
  for (double v : update_ms) sum += v;
  j["update_ms_mean"] = sum / static_cast<double>(update_ms.size());
  j["query_us_per_point"] = query_us / static_cast<double>(nq);
  j["train_points"] = P.cols();
  j["removed_total"] = removed_total;
  j["eval"] = {{"grid_step_m", kGridStep_m}, {"grid_points", nq}, {"evaluated_frames", evaluations},
               {"region_lo_m", {region.lo.x(), region.lo.y(), region.lo.z()}},
               {"region_hi_m", {region.hi.x(), region.hi.y(), region.hi.z()}}};
  auto bands_json = [](const std::vector<demo::Band>& bands) {
    nlohmann::ordered_json b;
    for (const auto& x : bands)
      b[x.name] = {{"n", x.n}, {"rmse_m", x.rmse()}, {"mae_m", x.mae()}, {"grad_cos_mean", x.mean_cos()},
                   {"grad_cos_p05", demo::percentile(x.cos, 5)}};
    return b;
  };
  j["distance_pooled"] = bands_json(pooled);
  j["distance_last_frame"] = bands_json(last);
  j["stage_ms_mean"] = {{"points", stage_sum.ms_points / nf}, {"frustum_field", stage_sum.ms_frustum_field / nf},
                        {"cull", stage_sum.ms_cull / nf}, {"query", stage_sum.ms_query / nf},
                        {"rules", stage_sum.ms_rules / nf}, {"refit", stage_sum.ms_refit / nf}};
  j["ghosts"] = {{"near_m", kGhostNear_m}, {"max", ghost_max}, {"max_frame", ghost_argmax}, {"final", ghost_total.back()},
                 {"frames_with_ghosts", ghost_frames}, {"per_frame", ghost_total},
                 {"free_space_max", free_max}, {"free_space_max_frame", free_argmax}, {"free_space_final", ghost_free.back()},
                 {"frames_with_free_space_ghosts", free_frames}, {"free_space_per_frame", ghost_free}};
  j["runtime_s"] = runtime_s;
  j["config"] = nlohmann::json::parse(idmp::config_to_json(cfg, -1));
  std::ofstream(out / "summary.json") << j.dump(2) << '\n';

  std::ostringstream s;
  char line[512];
  std::snprintf(line, sizeof line, "idmp_demo: %s, %d frames, %d camera(s), resolution %.3f m (defaults), %ld threads\n",
                args.scenario.c_str(), frames, sim.camera_count(), cfg.field.resolution_m, threads);
  s << line;
  std::snprintf(line, sizeof line, "update ms/frame: median %.1f  p95 %.1f  mean %.1f;  query %.3f us/point;  train points %ld\n",
                j["update_ms_median"].get<double>(), j["update_ms_p95"].get<double>(), j["update_ms_mean"].get<double>(),
                j["query_us_per_point"].get<double>(), static_cast<long>(P.cols()));
  s << line;
  std::snprintf(line, sizeof line, "  stages ms/frame: points %.1f, frustum field %.1f, cull %.1f, query %.1f, rules %.1f, refit %.1f\n",
                stage_sum.ms_points / nf, stage_sum.ms_frustum_field / nf, stage_sum.ms_cull / nf, stage_sum.ms_query / nf,
                stage_sum.ms_rules / nf, stage_sum.ms_refit / nf);
  s << line;
  std::snprintf(line, sizeof line, "distance vs exact ground truth, %zu-point %.0f cm grid above the table, %d frames pooled | last frame:\n",
                nq, 100 * kGridStep_m, evaluations);
  s << line << "  band       n        RMSE cm  MAE cm  grad cos (p05) | RMSE cm  MAE cm  grad cos\n";
  for (std::size_t b = 0; b < pooled.size(); ++b) {
    const auto &p = pooled[b], &l = last[b];
    std::snprintf(line, sizeof line, "  %-9s %7zu  %7.2f  %6.2f  %6.3f (%5.3f) | %7.2f  %6.2f  %6.3f\n", p.name.c_str(), p.n,
                  100 * p.rmse(), 100 * p.mae(), p.mean_cos(), demo::percentile(p.cos, 5), 100 * l.rmse(), 100 * l.mae(), l.mean_cos());
    s << line;
  }
  std::snprintf(line, sizeof line, "ghost points (<= 2 cm of a moving object's earlier volume, > 2 cm from every current surface):\n"
                "  all:                          max %zu (frame %d), final %zu, frames with any %zu/%d\n"
                "  outside the objects' current volume: max %zu (frame %d), final %zu, frames with any %zu/%d\n"
                "  (points removed in total: %zu)\n",
                ghost_max, ghost_argmax, ghost_total.back(), ghost_frames, frames, free_max, free_argmax, ghost_free.back(),
                free_frames, frames, removed_total);
  s << line;
  std::snprintf(line, sizeof line, "wrote %s: frames.csv, slice_{xz,xy}_f*.png, train_points.ply, summary.{txt,json} (%.1f s)\n",
                out.string().c_str(), runtime_s);
  s << line;
  std::ofstream(out / "summary.txt") << s.str();
  std::cout << s.str();
  return 0;
} catch (const std::exception& e) {
  std::cerr << "idmp_demo: " << e.what() << '\n';
  return 1;
}
