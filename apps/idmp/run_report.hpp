#pragma once
// Timing statistics, summary.json and the progress display of `idmp run`. Main-thread only.
#include <idmp/field_snapshot.hpp>
#include <idmp/mapper.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace idmp::cli {

struct RunReport {
  std::vector<double> update_ms, load_ms;
  std::vector<UpdateStats> stage_frames;  ///< per-frame stats, kept for the stage means and medians (a few KB per 100 frames)
  double query_us = 0.0;  ///< wall time of the timed batch queries
  std::size_t query_points = 0;
  std::string query_source = "queries";  ///< or "bbox_sample" when no --queries was given

  void add(const UpdateStats& st, double wall_ms);
  /// Median milliseconds per stage over the frames (summary.json "stages_ms_median").
  nlohmann::ordered_json stage_medians() const;
  /// Mean milliseconds per stage over the frames (summary.json "stage_ms_mean").
  nlohmann::ordered_json stage_means() const;
  /// Each UpdateStats stage time (ms_<stage>) as (stage, value per frame), in UpdateStats' field order.
  std::vector<std::pair<std::string, std::vector<double>>> stage_columns() const;
  /// Without --queries, query_us_per_point is measured on 10000 seeded uniform points in the map's box
  /// (grown by 0.5 m), so summary.json always reports a query cost.
  void measure_sample_queries(const FieldSnapshot& field, const Eigen::Matrix3Xd& points_W);
  /// Writes summary.json atomically: the timing keys plus everything in `extra` (config, version, ...).
  void write_summary(const std::string& path, Eigen::Index train_points, const nlohmann::ordered_json& extra) const;
};

/// frames.csv (interfaces.md): "frame", the UpdateStats counts in kFramesCsvCounts order, "update_ms"
/// (the wall time of the update).
inline constexpr const char* kFramesCsvCounts[] = {"points_in", "train_points", "fused", "removed", "inserted"};
void write_frames_csv_header(std::ostream& out);
void write_frames_csv_row(std::ostream& out, std::size_t frame, const UpdateStats& st, double update_ms);

/// A one-line progress bar with frames/s and ETA when stderr is a terminal; otherwise a plain log line
/// every ~5% of the frames, so CI logs stay short.
class Progress {
 public:
  Progress(std::size_t total, bool quiet);
  void tick(std::size_t train_points);
  void finish();

 private:
  std::size_t total_, done_ = 0;
  bool tty_, quiet_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace idmp::cli
