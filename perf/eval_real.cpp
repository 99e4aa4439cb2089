// Real-data fidelity evaluation (issue 11 item 4; perf, not a unit test). On a real depth sequence
// (default: 7-Scenes redkitchen frames 0-499) the reference is the exact distance to the dense union of
// every valid pixel of every frame, voxel-downsampled at 5 mm. Scored on a regular grid over the union's
// box, by reference-distance band, for each resolution:
//   - exact nearest point over the voxel union of every pixel at that resolution (the baseline),
//   - the default idmp::Mapper at that resolution (one update per frame), final snapshot,
//   - exact nearest point over that mapper's own training points (map content without GP error),
// plus map statistics: inserted/removed (false removals: the scene is static), coverage of the union's
// voxels, off-surface training points, update time. Skips (exit 0) when the data is absent.
#include <idmp/io/config_json.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <idmp/mapper.hpp>
#include <nlohmann/json.hpp>
#include <oneapi/tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "eval_real_args.hpp"
#include "eval_real_report.hpp"
#include "eval_real_support.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using idmp::InvalidInput;
using namespace eval_real;

namespace {

constexpr double kPad_m = 0.5;  // the query grid covers the reference union's box plus this margin
const std::vector<Band> kBands{{0.0, 0.1}, {0.1, 0.5}, {0.5, 1.0}};

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

int main(int argc, char** argv) try {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // line-buffered: progress shows when redirected
  Args a = parse(argc, argv);
  if (!fs::is_directory(a.data)) {
    std::cout << "eval_real: skipped (no data at " << a.data << ")\n";
    return 0;
  }
  const auto t_all = Clock::now();
  const auto limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, a.threads);
  const auto reader = idmp::SequenceReader::open(a.data, a.format);
  a.last = std::min(a.last, reader->num_frames());
  if (a.first >= a.last) throw InvalidInput("--frames: sequence has only " + std::to_string(reader->num_frames()) + " frames");
  const std::size_t nframes = a.last - a.first;
  const auto& K = reader->camera(0).intrinsics;
  std::printf("eval_real: %s, frames %zu:%zu (%zu), %dx%d, depth %.2f-%.2f m, %ld threads\n", a.data.c_str(), a.first,
              a.last, nframes, K.width, K.height, K.depth_min_m, K.depth_max_m, a.threads);

  // 1. Reference (5 mm) and per-resolution voxel unions of every valid pixel, true poses.
  auto t0 = Clock::now();
  PixelUnions unions = pixel_unions(*reader, a.first, a.last, a.ref_voxel_m, a.resolutions, a.cache, a.ref_min_frames);
  const Eigen::Matrix3Xd& ref_pts = unions.ref;
  const std::vector<double>& valid_share = unions.valid_share;
  const std::size_t valid_total = unions.valid_pixels;
  const NearestPoint ref_nn(ref_pts);
  const double t_union_s = seconds_since(t0);
  std::printf("  reference: %zu valid pixels (valid share per frame: median %.1f%%, min %.1f%%) -> %zu points at %.0f mm "
              "%s(%.1f s%s)\n", valid_total, 100 * median(valid_share), 100 * pct(valid_share, 0), ref_nn.size(),
              1e3 * a.ref_voxel_m,
              a.ref_min_frames > 1 ? ("hit by >= " + std::to_string(a.ref_min_frames) + " frames ").c_str() : "",
              t_union_s, unions.from_cache ? (", unions from the cache in " + a.cache).c_str() : "");

  // 2. Query grid over the reference box + 0.5 m, kept where the reference distance is < the last band.
  t0 = Clock::now();
  const Eigen::Vector3d lo = ref_pts.rowwise().minCoeff().array() - kPad_m, hi = ref_pts.rowwise().maxCoeff().array() + kPad_m;
  const Eigen::Matrix3Xd G = grid_points(lo, hi, a.grid_m);
  const std::vector<double> dG = ref_nn.distances_m(G);
  std::vector<Eigen::Index> keep;
  for (std::size_t i = 0; i < dG.size(); ++i)
    if (dG[i] < kBands.back().hi_m) keep.push_back(static_cast<Eigen::Index>(i));
  const Eigen::Matrix3Xd Q = G(Eigen::all, keep);
  std::vector<double> dref(keep.size());
  for (std::size_t i = 0; i < keep.size(); ++i) dref[i] = dG[static_cast<std::size_t>(keep[i])];
  const double t_grid_s = seconds_since(t0);
  std::printf("  grid %.0f mm over [%.2f %.2f %.2f]-[%.2f %.2f %.2f] m: %zu points, %zu with reference distance < %.1f m "
              "(%.1f s)\n", 1e3 * a.grid_m, lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), static_cast<std::size_t>(G.cols()),
              keep.size(), kBands.back().hi_m, t_grid_s);
  if (!a.config.empty()) std::printf("  mapper config: defaults at each resolution + %s\n", a.config.c_str());
  if (a.perturb_m > 0 || a.perturb_deg > 0 || a.dropout > 0)
    std::printf("  mapper input degraded: pose error RMS %.4f m / %.3f deg (isotropic Gaussian), dropout %.3f, seed %llu\n",
                a.perturb_m, a.perturb_deg, a.dropout, static_cast<unsigned long long>(a.seed));

  nlohmann::ordered_json out = {
      {"tool", "eval_real"}, {"data", a.data}, {"frames", {a.first, a.last}}, {"threads", a.threads},
      {"grid_m", a.grid_m}, {"ref_voxel_m", a.ref_voxel_m}, {"ref_min_frames", a.ref_min_frames},
      {"perturb_poses", {{"sigma_m", a.perturb_m}, {"sigma_deg", a.perturb_deg}}}, {"dropout", a.dropout},
      {"seed", a.seed}, {"config", a.config},
      {"reference", {{"points", ref_nn.size()}, {"valid_pixels", valid_total}, {"valid_share_median", median(valid_share)},
                     {"valid_share_min", pct(valid_share, 0)}, {"grid_points", G.cols()}, {"scored_points", keep.size()}}},
      {"results", nlohmann::json::array()}};

  for (std::size_t r = 0; r < a.resolutions.size(); ++r) {
    const double res = a.resolutions[r];
    std::printf("\nresolution %.3f m\n", res);
    // Baseline: exact nearest point over the voxel union at this resolution.
    t0 = Clock::now();
    const Eigen::Matrix3Xd& union_pts = unions.at_res[r];
    const NearestPoint union_nn(union_pts);
    std::vector<Row> rows;
    rows.push_back({"voxel union, exact nearest point", union_nn.size(), band_stats(dref, union_nn.distances_m(Q), kBands)});
    const double t_baseline_s = seconds_since(t0);

    // libidmp: default mapper at this resolution, one update per frame.
    t0 = Clock::now();
    // The CLI's rule for --config with --resolution: file keys on top of the defaults at res.
    idmp::MapperConfig cfg = idmp::MapperConfig{}.at_resolution(res);
    if (!a.config.empty()) cfg = idmp::config_from_file(a.config, cfg);
    cfg.field.resolution_m = res;
    cfg.validate();
    idmp::Mapper mapper(cfg);
    std::vector<double> ms;
    std::size_t inserted = 0, removed = 0, fused = 0, points_in = 0, dropped = 0;
    double pose_err_sq_m2 = 0, pose_err_sq_deg2 = 0;
    for (std::size_t i = a.first; i < a.last; ++i) {
      std::vector<idmp::DepthFrame> fr = reader->frame(i);
      if (a.dropout > 0) {
        std::mt19937_64 rng(frame_seed(a.seed, i, 1));
        dropped += drop_pixels(fr[0], a.dropout, rng);
      }
      if (a.perturb_m > 0 || a.perturb_deg > 0) {
        std::mt19937_64 rng(frame_seed(a.seed, i, 2));
        const Eigen::Isometry3d T = perturb_pose(fr[0].T_W_C, a.perturb_m, a.perturb_deg * M_PI / 180.0, rng);
        const Eigen::Isometry3d dT = fr[0].T_W_C.inverse() * T;
        pose_err_sq_m2 += dT.translation().squaredNorm();
        pose_err_sq_deg2 += std::pow(Eigen::AngleAxisd(dT.linear()).angle() * 180.0 / M_PI, 2);
        fr[0].T_W_C = T;
      }
      const auto tu = Clock::now();
      const idmp::UpdateStats st = mapper.update(fr);
      ms.push_back(1e3 * seconds_since(tu));
      inserted += st.inserted, removed += st.removed, fused += st.fused, points_in += st.points_in;
      if ((i + 1 - a.first) % 100 == 0 && i + 1 < a.last)
        std::printf("  mapping: %zu frames, %zu training points, %.0f s\n", i + 1 - a.first, st.train_points, seconds_since(t0));
    }
    const double t_map_s = seconds_since(t0);
    t0 = Clock::now();
    const auto snap = mapper.snapshot();
    std::vector<double> dgp(static_cast<std::size_t>(Q.cols()));
    snap->query(Q, {dgp, {}, {}});
    rows.push_back({"libidmp field (defaults)", snap->num_training_points(), band_stats(dref, dgp, kBands)});
    const double t_query_s = seconds_since(t0);
    const NearestPoint train_nn(mapper.training_points());
    const std::vector<double> dtrain = train_nn.distances_m(Q);
    rows.push_back({"libidmp training points, exact n.p.", train_nn.size(), band_stats(dref, dtrain, kBands)});
    if (!a.dump.empty()) {
      const std::vector<double> dunion = union_nn.distances_m(Q);
      std::ofstream f(a.dump, r == 0 ? std::ios::trunc : std::ios::app);
      if (r == 0) f << "res_m,x,y,z,ref_m,union_m,field_m,train_m\n";
      char line[256];
      for (std::size_t i = 0; i < dref.size(); ++i) {
        const auto q = Q.col(static_cast<Eigen::Index>(i));
        std::snprintf(line, sizeof line, "%.3f,%.3f,%.3f,%.3f,%.5f,%.5f,%.5f,%.5f\n", res, q.x(), q.y(), q.z(), dref[i],
                      dunion[i], dgp[i], dtrain[i]);
        f << line;
      }
      if (!f) throw InvalidInput(a.dump + ": cannot write");
    }
    // Coverage: union voxels with a training point within one resolution of the centroid.
    const std::vector<double> d_union_to_train = train_nn.distances_m(union_pts);
    const double coverage = 1.0 - share_above(d_union_to_train, res);
    if (!a.dump_cov.empty()) dump_coverage(a.dump_cov, res, union_pts, d_union_to_train, mapper.training_points());
    const std::vector<double> d_train_to_ref = ref_nn.distances_m(mapper.training_points());
    const double off_surface = share_above(d_train_to_ref, 2 * res);
    print_rows(rows);
    const double false_removal = inserted ? static_cast<double>(removed) / static_cast<double>(inserted) : 0.0;
    std::printf("  map: inserted %zu, removed %zu (false removal %.1f%% of inserted), fused %zu, points in %zu; final %zu "
                "training points (the snapshot's leaves hold %zu)\n", inserted, removed, 100 * false_removal, fused, points_in,
                train_nn.size(), snap->num_training_points());
    std::printf("  coverage %.1f%% of %zu union voxels (training point within %.0f mm of the centroid); off-surface %.2f%% of "
                "training points (> %.0f mm from the reference)\n", 100 * coverage, union_nn.size(), 1e3 * res,
                100 * off_surface, 2e3 * res);
    std::printf("  training point -> nearest reference point: median %.1f mm, p95 %.1f mm, max %.1f mm\n",
                1e3 * pct(d_train_to_ref, 50), 1e3 * pct(d_train_to_ref, 95), 1e3 * pct(d_train_to_ref, 100));
    std::printf("  update ms/frame: median %.1f, p95 %.1f, max %.1f; time: baseline %.1f s, mapping %.1f s, field query "
                "%.1f s (%.2f us/point)\n", pct(ms, 50), pct(ms, 95), pct(ms, 100), t_baseline_s, t_map_s, t_query_s,
                1e6 * t_query_s / static_cast<double>(std::max<Eigen::Index>(1, Q.cols())));
    if (a.dropout > 0 || a.perturb_m > 0 || a.perturb_deg > 0)
      std::printf("  degradation: %zu pixels dropped, pose error RMS %.2f mm / %.3f deg\n", dropped,
                  1e3 * std::sqrt(pose_err_sq_m2 / static_cast<double>(nframes)), std::sqrt(pose_err_sq_deg2 / static_cast<double>(nframes)));
    std::fflush(stdout);

    nlohmann::ordered_json jr = {{"resolution_m", res}, {"mapper_config", nlohmann::json::parse(idmp::config_to_json(cfg, -1))},
                                 {"rows", nlohmann::json::array()}};
    for (const auto& row : rows) jr["rows"].push_back(to_json(row));
    jr["map"] = {{"inserted", inserted}, {"removed", removed}, {"false_removal_share", false_removal}, {"fused", fused},
                 {"points_in", points_in}, {"train_points", train_nn.size()},
                 {"snapshot_points", snap->num_training_points()}, {"union_voxels", union_nn.size()},
                 {"coverage_share", coverage}, {"off_surface_share", off_surface},
                 {"train_to_ref_median_m", pct(d_train_to_ref, 50)}, {"train_to_ref_p95_m", pct(d_train_to_ref, 95)},
                 {"update_ms_median", pct(ms, 50)}, {"update_ms_p95", pct(ms, 95)}, {"update_ms_max", pct(ms, 100)},
                 {"pixels_dropped", dropped}};
    jr["timing_s"] = {{"baseline", t_baseline_s}, {"mapping", t_map_s}, {"field_query", t_query_s}};
    out["results"].push_back(jr);
  }
  out["timing_s"] = {{"unions", t_union_s}, {"grid", t_grid_s}, {"total", seconds_since(t_all)}};
  std::printf("\ntotal %.1f s\n", seconds_since(t_all));
  if (!a.out.empty()) {
    std::ofstream f(a.out);
    if (!(f << out.dump(2) << '\n')) throw InvalidInput(a.out + ": cannot write");
    std::printf("wrote %s\n", a.out.c_str());
  }
  return 0;
} catch (const std::exception& e) {
  std::cerr << "eval_real: " << e.what() << '\n';
  return 1;
}
