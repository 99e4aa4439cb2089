#include "surface_index.hpp"

namespace idmp::detail {

void SurfaceIndex::release(PointId id) {
  if (id >= owned_.size() || owned_[id].x == kUnowned) return;
  const auto it = voxels_.find(owned_[id]);
  owned_[id].x = kUnowned;
  if (it == voxels_.end()) return;
  for (PointId& o : it->second.ids)
    if (o == id) o = kNone;
  if (it->second.ids[0] == kNone && it->second.ids[1] == kNone) voxels_.erase(it);
}

}  // namespace idmp::detail
