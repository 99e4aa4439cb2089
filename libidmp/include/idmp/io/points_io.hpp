#pragma once
// Point files of docs/interfaces.md section 2: query CSV in, answer CSV out, and PLY for training points.
// Free functions without shared state: safe to call concurrently on different files. Writers are
// atomic (temporary sibling + rename), so a harness never reads a half-written answer file.
#include <idmp/types.hpp>

#include <span>
#include <string>

namespace idmp {

/// Reads a query CSV: header line `x,y,z`, then one `x,y,z` point per line (metres, world frame).
/// Blank lines are skipped; spaces around values are allowed. Throws InvalidInput naming file, line and
/// field on a bad header, a missing or extra value, or a non-finite number.
Eigen::Matrix3Xd read_query_csv(const std::string& path);

/// Writes a query CSV (header `x,y,z`); used by tests and tools that generate query sets.
void write_query_csv(const std::string& path, const PointsRef& points_W);

/// Writes an answer CSV: header `x,y,z,distance,gx,gy,gz,variance` (plus `signed_distance` and then
/// `observed` (0/1, ObservedSnapshot) when given), one row per point in order.
/// distance/variance hold N values, gradient 3N (x,y,z per point). Numbers are written in the shortest
/// form that reads back exactly; an infinite distance (empty map) is written as `inf`.
/// with_extras: both extra columns whatever the sizes (they must hold N values; N may be 0), so an
/// empty query set still gets the 10-column header the CLI promises (docs/interfaces.md section 2).
/// Throws InvalidInput on a size mismatch or an unwritable path.
void write_answer_csv(const std::string& path, const PointsRef& points_W, std::span<const double> distance,
                      std::span<const double> gradient, std::span<const double> variance,
                      std::span<const double> signed_distance = {},
                      std::span<const std::uint8_t> observed = {}, bool with_extras = false);

/// One parsed answer file (for tests and tools).
struct AnswerTable {
  Eigen::Matrix3Xd points_W;
  std::vector<double> distance, gradient, variance;  ///< N, 3N, N
  std::vector<double> signed_distance;                ///< N, or empty when the file has no such column
  std::vector<std::uint8_t> observed;                 ///< N (0/1), or empty when the file has no such column
};
AnswerTable read_answer_csv(const std::string& path);

/// write_points_ply stores float x, y, z while every |coordinate| is below this (metres), double otherwise.
inline constexpr double kPlyFloatLimit_m = 1024.0;
/// Writes points as a binary little-endian PLY with float x, y, z vertex properties (double beyond
/// kPlyFloatLimit_m).
void write_points_ply(const std::string& path, const PointsRef& points_W);

/// Reads the vertices of a PLY holding float or double x, y, z (binary little-endian or ascii); other
/// vertex properties are skipped. Throws InvalidInput naming the file on anything else or truncation.
Eigen::Matrix3Xd read_points_ply(const std::string& path);

}  // namespace idmp
