#include "surface_index.hpp"

namespace idmp::detail {

void SurfaceIndex::release(PointId id) {
  if (id >= owned_.size() || owned_[id].x == kUnowned) return;
  const Entry* found = voxels_.find(owned_[id]);
  owned_[id].x = kUnowned;
  if (!found) return;
  Entry* e = const_cast<Entry*>(found);  // the table's own slot
  for (PointId& o : e->ids)
    if (o == id) o = kNone;
  if (e->empty()) voxels_.erase(e);
}

SurfaceIndex::Entry& SurfaceIndex::VoxelTable::insert(const CellKey& k) {
  if (4 * (size_ + 1) > 3 * slots_.size()) rehash(slots_.empty() ? 1024 : 2 * slots_.size());
  std::size_t i = home(k);
  for (; !slots_[i].empty(); i = (i + 1) & mask_)
    if (slots_[i].key == k) return slots_[i];
  slots_[i].key = k;
  ++size_;
  return slots_[i];  // ids still kNone: the caller claims one at once
}

void SurfaceIndex::VoxelTable::erase(const Entry* e) {
  // Backward shift: later entries of the probe run move up so that no lookup stops early at the hole.
  auto i = static_cast<std::size_t>(e - slots_.data());
  for (std::size_t j = (i + 1) & mask_; !slots_[j].empty(); j = (j + 1) & mask_) {
    const std::size_t h = home(slots_[j].key);
    // Move j into the hole at i unless its home lies cyclically in (i, j].
    if (((j - h) & mask_) >= ((j - i) & mask_)) {
      slots_[i] = slots_[j];
      i = j;
    }
  }
  slots_[i].ids[0] = slots_[i].ids[1] = kNone;
  --size_;
}

void SurfaceIndex::VoxelTable::rehash(std::size_t capacity) {
  std::vector<Entry> old;
  old.swap(slots_);
  slots_.assign(capacity, Entry{{0, 0, 0}, {kNone, kNone}});
  mask_ = capacity - 1;
  for (const Entry& e : old) {
    if (e.empty()) continue;
    std::size_t i = home(e.key);
    while (!slots_[i].empty()) i = (i + 1) & mask_;
    slots_[i] = e;
  }
}

}  // namespace idmp::detail
