#pragma once
// Result rows of perf/eval_real: percentiles, the printed table, the JSON rows and the coverage dump
// (split out of eval_real.cpp to keep it small).
#include <idmp/types.hpp>
#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "eval_real_support.hpp"

namespace eval_real {

inline double pct(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const auto r = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, r == 0 ? 0 : r - 1)];
}

struct Row {
  std::string name;
  std::size_t points = 0;
  std::vector<BandStats> bands;
};

inline nlohmann::ordered_json to_json(const Row& r) {
  nlohmann::ordered_json j = {{"name", r.name}, {"points", r.points}, {"bands", nlohmann::json::array()}};
  for (const auto& b : r.bands)
    j["bands"].push_back({{"lo_m", b.band.lo_m}, {"hi_m", b.band.hi_m}, {"count", b.count}, {"nonfinite", b.nonfinite},
                          {"median_abs_m", b.median_abs_m}, {"mean_signed_m", b.mean_signed_m}, {"rmse_m", b.rmse_m},
                          {"p95_abs_m", b.p95_abs_m}, {"share_over_5cm", b.share_over_5cm}});
  return j;
}

inline void print_rows(const std::vector<Row>& rows) {
  std::printf("  %-40s %8s", "row (errors in cm, bias = method - ref)", "points");
  for (const auto& b : rows.front().bands)
    std::printf(" | %-32s", (std::to_string(b.band.lo_m).substr(0, 3) + "-" + std::to_string(b.band.hi_m).substr(0, 3) +
                                " m (n=" + std::to_string(b.count) + ")").c_str());
  std::printf("\n  %-40s %8s", "", "");
  for (std::size_t i = 0; i < rows.front().bands.size(); ++i) std::printf(" | %6s %6s %6s %6s %5s", "med|e|", "bias", "RMSE", "p95", ">5cm");
  std::printf("\n");
  for (const auto& r : rows) {
    std::printf("  %-40s %8zu", r.name.c_str(), r.points);
    for (const auto& b : r.bands)
      std::printf(" | %6.2f %+6.2f %6.2f %6.2f %4.1f%%", 100 * b.median_abs_m, 100 * b.mean_signed_m, 100 * b.rmse_m,
                  100 * b.p95_abs_m, 100 * b.share_over_5cm);
    std::size_t nonfinite = 0;
    for (const auto& b : r.bands) nonfinite += b.nonfinite;
    if (nonfinite) std::printf("  (%zu non-finite answers left out)", nonfinite);
    std::printf("\n");
  }
}

// Where the map misses the union (coverage diagnosis, RESULTS.md section 30): the union voxels with their
// distance to the map, and the map's points.
inline void dump_coverage(const std::string& prefix, double res, const Eigen::Matrix3Xd& union_pts, const std::vector<double>& d_m,
                   const Eigen::Matrix3Xd& train) {
  const std::string base = prefix + "_" + std::to_string(static_cast<int>(std::lround(res * 100)));
  std::ofstream u(base + ".union.csv"), t(base + ".train.csv");
  char line[128];
  u << "x,y,z,train_m\n";
  for (Eigen::Index i = 0; i < union_pts.cols(); ++i) {
    std::snprintf(line, sizeof line, "%.5f,%.5f,%.5f,%.5f\n", union_pts(0, i), union_pts(1, i), union_pts(2, i),
                  d_m[static_cast<std::size_t>(i)]);
    u << line;
  }
  t << "x,y,z\n";
  for (Eigen::Index i = 0; i < train.cols(); ++i) {
    std::snprintf(line, sizeof line, "%.5f,%.5f,%.5f\n", train(0, i), train(1, i), train(2, i));
    t << line;
  }
  if (!u || !t) throw idmp::InvalidInput(base + ".*.csv: cannot write");
}

}  // namespace eval_real
