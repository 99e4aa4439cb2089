#pragma once
// Library-internal access to the field's private parts, for the mapper, tests and benchmarks that pin
// the fast paths. Not installed: users see only DistanceField / FieldSnapshot.
#include <memory>
#include <vector>

#include "field/leaf_model.hpp"
#include "field/point_store.hpp"
#include "idmp/distance_field.hpp"

namespace idmp::detail {

struct FieldAccess {
  static const PointStore& store(const DistanceField& f);
  static const std::vector<std::shared_ptr<const LeafModel>>& leaves(const FieldSnapshot& s);
};

}  // namespace idmp::detail
