#pragma once
// Selects the map leaves that may hold points inside any camera frustum.
#include <memory>
#include <vector>

#include "frustum.hpp"
#include "idmp/mapper.hpp"
#include "field/point_store.hpp"

namespace idmp::detail {

/// Plain octree traversal: leaves grouped into coarse 8x8x8 super-cells; a super-cell outside every
/// frustum discards its leaves with one box test.
std::vector<CellKey> cull_leaves_octree(const PointStore& store, const std::vector<Frustum>& frustums);

/// Embree: leaf boxes in an Embree user-geometry BVH, collected by rtcPointQuery over each frustum's
/// bounding sphere, then tested exactly. Same result set as the octree traversal (sorted).
/// Owns one Embree device for its lifetime (device creation costs milliseconds). Not thread safe.
class EmbreeLeafCuller {
 public:
  EmbreeLeafCuller();
  ~EmbreeLeafCuller();
  EmbreeLeafCuller(const EmbreeLeafCuller&) = delete;
  EmbreeLeafCuller& operator=(const EmbreeLeafCuller&) = delete;
  std::vector<CellKey> cull(const PointStore& store, const std::vector<Frustum>& frustums);

 private:
  void* device_;  // RTCDevice, kept opaque so this header needs no Embree include
};

}  // namespace idmp::detail
