// summary.json and progress display of `idmp run` (see run_report.hpp).
#include "run_report.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string_view>
#include <type_traits>

#include "commands.hpp"

namespace idmp::cli {

namespace {

double mean(const std::vector<double>& v) { return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }

// Median and nearest-rank percentile (p95 = smallest value >= 95% of the frames).
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

std::string clock_text(double s) {
  char buf[32];
  const long t = static_cast<long>(s + 0.5);
  std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

}  // namespace

void RunReport::add(const UpdateStats& st, double wall_ms) {
  update_ms.push_back(wall_ms);
  stage_frames.push_back(st);
}

// Every stage time of UpdateStats (its ms_<stage> fields) as (stage, one value per frame), in the
// visitor's order. summary.json names a stage without the "ms_" prefix ("refit" for ms_refit).
std::vector<std::pair<std::string, std::vector<double>>> RunReport::stage_columns() const {
  std::vector<std::pair<std::string, std::vector<double>>> cols;
  UpdateStats{}.for_each_field([&](std::string_view name, const auto& v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>)
      if (name.starts_with("ms_")) cols.emplace_back(std::string(name.substr(3)), std::vector<double>{});
  });
  for (const UpdateStats& st : stage_frames) {
    std::size_t k = 0;
    st.for_each_field([&](std::string_view name, const auto& v) {
      if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>)
        if (name.starts_with("ms_")) cols[k++].second.push_back(v);
    });
  }
  return cols;
}

// Medians per stage: a profile reader compares stages frame by frame, and the first frames (empty map)
// or a single slow frame would pull a mean away from the typical frame.
nlohmann::ordered_json RunReport::stage_medians() const {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (auto& [stage, ms] : stage_columns()) j[stage] = median(std::move(ms));
  return j;
}

nlohmann::ordered_json RunReport::stage_means() const {
  const double n = static_cast<double>(std::max<std::size_t>(update_ms.size(), 1));
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [stage, ms] : stage_columns()) j[stage] = std::accumulate(ms.begin(), ms.end(), 0.0) / n;
  return j;
}

void RunReport::measure_sample_queries(const FieldSnapshot& field, const Eigen::Matrix3Xd& P) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(-0.5), hi = Eigen::Vector3d::Constant(0.5);
  if (P.cols() > 0) {
    lo = P.rowwise().minCoeff().array() - 0.5;
    hi = P.rowwise().maxCoeff().array() + 0.5;
  }
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Matrix3Xd Q(3, 10000);
  for (Eigen::Index i = 0; i < Q.cols(); ++i)
    for (int k = 0; k < 3; ++k) Q(k, i) = lo[k] + u(rng) * (hi[k] - lo[k]);
  std::vector<double> d, g, v;
  query_us = answer_queries(field, Q, d, g, v);
  query_points = static_cast<std::size_t>(Q.cols());
  query_source = "bbox_sample";
}

void RunReport::write_summary(const std::string& path, Eigen::Index train_points, const nlohmann::ordered_json& extra) const {
  nlohmann::ordered_json j = {
      {"frames", update_ms.size()},
      {"update_ms_mean", mean(update_ms)},
      {"update_ms_median", median(update_ms)},
      {"update_ms_p95", percentile(update_ms, 95.0)},
      {"update_ms_max", update_ms.empty() ? 0.0 : *std::max_element(update_ms.begin(), update_ms.end())},
      {"load_ms_mean", mean(load_ms)},
      {"stage_ms_mean", stage_means()},
      {"stages_ms_median", stage_medians()},
      {"query_us_per_point", query_points ? query_us / static_cast<double>(query_points) : 0.0},
      {"query_points", query_points},
      {"query_source", query_source},
      {"train_points", train_points},
  };
  j.update(extra);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) throw InvalidInput("cannot write '" + path + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw InvalidInput("cannot write '" + path + "'");
}

void write_frames_csv_header(std::ostream& out) {
  out << "frame";
  for (const char* name : kFramesCsvCounts) out << ',' << name;
  out << ",update_ms\n";
}

void write_frames_csv_row(std::ostream& out, std::size_t frame, const UpdateStats& st, double update_ms) {
  out << frame;
  for (std::string_view col : kFramesCsvCounts)
    st.for_each_field([&](std::string_view name, const auto& v) {
      if (name == col) out << ',' << v;
    });
  out << ',' << update_ms << '\n';
}

Progress::Progress(std::size_t total, bool quiet) : total_(total), tty_(::isatty(STDERR_FILENO) == 1), quiet_(quiet) {}

void Progress::tick(std::size_t train_points) {
  ++done_;
  if (quiet_) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double fps = s > 0 ? static_cast<double>(done_) / s : 0.0;
  const double eta = fps > 0 ? static_cast<double>(total_ - done_) / fps : 0.0;
  if (tty_) {
    const int width = 30, filled = static_cast<int>(width * done_ / std::max<std::size_t>(total_, 1));
    std::fprintf(stderr, "\r[%s%s] %zu/%zu  %.1f frames/s  ETA %s  %zu train points \x1b[K",
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done_, total_, fps,
                 clock_text(eta).c_str(), train_points);
    std::fflush(stderr);
    return;
  }
  const std::size_t every = std::max<std::size_t>(1, total_ / 20);
  if (done_ % every == 0 || done_ == total_)
    std::fprintf(stderr, "idmp run: frame %zu/%zu, %.1f frames/s, ETA %s, %zu train points\n", done_, total_, fps,
                 clock_text(eta).c_str(), train_points);
}

void Progress::finish() {
  if (tty_ && !quiet_) std::fprintf(stderr, "\n");
}

}  // namespace idmp::cli
