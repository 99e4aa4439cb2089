#pragma once
// Which leaves a refit must visit: the leaves within a radius of the changed positions, each with the
// distance to its nearest change (distance_field.cpp reads it against its thresholds).
#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "field/point_store.hpp"
#include "idmp/types.hpp"

namespace idmp::detail {

/// Appends (leaf, distance) for every leaf (edge L) within radius of a changed position; the distance
/// is to the nearest change, except that any value <= near_r stands for all of them (only thresholds at
/// or above near_r are read). A leaf may appear several times (nearest_per_leaf reduces the list).
/// Runs in parallel; the list's order depends on the thread split, its contents do not.
void add_change_candidates(const std::vector<Eigen::Vector3d>& changed, const PointStore& store, double L,
                           double radius, double near_r, std::vector<std::pair<CellKey, double>>& cand);

/// Reduces cand to one entry per leaf, its nearest distance, in key order: exactly what sorting by
/// (key, distance) and keeping each key's first entry gives. grid is scratch (kept for its capacity).
void nearest_per_leaf(std::vector<std::pair<CellKey, double>>& cand, std::vector<std::uint32_t>& grid);

}  // namespace idmp::detail
