#pragma once
// Library-internal access to the field's private parts, for the mapper, tests and benchmarks that pin
// the fast paths. Not installed: users see only DistanceField / FieldSnapshot.
#include <memory>
#include <vector>

#include "field/field_memory.hpp"
#include "field/leaf_model.hpp"
#include "field/point_store.hpp"
#include "idmp/distance_field.hpp"

namespace idmp::detail {

struct FieldAccess {
  static const PointStore& store(const DistanceField& f);
  /// The field's variance budget and index recycler; share_memory makes f draw from another field's
  /// (the mapper's Frustum Fields reuse the map's index storage). Call before f's first refit.
  static const FieldMemory& memory(const DistanceField& f);
  static void share_memory(DistanceField& f, const FieldMemory& from);
  /// f's snapshots answer the raw log-GP distance, not capped at the nearest training point (see
  /// SnapshotState::cap_at_nearest; the mapper's Frustum Fields, whose removal rules were tuned on it).
  /// Call before f's first refit.
  static void uncap(DistanceField& f);
  static const std::vector<std::shared_ptr<const LeafModel>>& leaves(const FieldSnapshot& s);
};

}  // namespace idmp::detail
