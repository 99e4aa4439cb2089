#include "field/point_store.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace idmp {
namespace {
std::int32_t floor_div(std::int32_t a, std::int32_t b) {
  std::int32_t q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}
std::int32_t cell(double v, double size) {
  const double c = std::floor(v / size);
  // Clamp so absurd coordinates never overflow; such points are rejected upstream anyway.
  return static_cast<std::int32_t>(std::clamp(c, -1.0e9, 1.0e9));
}
}  // namespace

PointStore::PointStore(double voxel_m, int leaf_cells, double move_tol_m)
    : voxel_m_(voxel_m), leaf_cells_(std::max(1, leaf_cells)), move_tol2_(move_tol_m * move_tol_m) {
  if (!(voxel_m > 0.0) || !std::isfinite(voxel_m)) throw InvalidInput("PointStore: voxel_m must be positive");
  if (!(move_tol_m >= 0.0) || !std::isfinite(move_tol_m)) throw InvalidInput("PointStore: move_tol_m must be >= 0");
}

CellKey PointStore::voxel_of(const Eigen::Vector3d& p) const {
  return {cell(p.x(), voxel_m_), cell(p.y(), voxel_m_), cell(p.z(), voxel_m_)};
}
CellKey PointStore::leaf_of_voxel(const CellKey& v) const {
  return {floor_div(v.x, leaf_cells_), floor_div(v.y, leaf_cells_), floor_div(v.z, leaf_cells_)};
}
CellKey PointStore::leaf_of(const Eigen::Vector3d& p) const { return leaf_of_voxel(voxel_of(p)); }
Eigen::Vector3d PointStore::leaf_center(const CellKey& k) const {
  const double s = leaf_size_m();
  return {(k.x + 0.5) * s, (k.y + 0.5) * s, (k.z + 0.5) * s};
}
Eigen::Vector3d PointStore::voxel_center(const CellKey& k) const {
  return {(k.x + 0.5) * voxel_m_, (k.y + 0.5) * voxel_m_, (k.z + 0.5) * voxel_m_};
}

PointId PointStore::insert(const Eigen::Vector3d& p_W, const Eigen::Vector3f& normal_W) {
  if (!p_W.allFinite()) throw InvalidInput("PointStore::insert: point is not finite");
  if (!normal_W.allFinite()) throw InvalidInput("PointStore::insert: normal is not finite");
  PointId id;
  if (!free_.empty()) {
    id = free_.back();
    free_.pop_back();
  } else {
    id = new_slot();
  }
  slot(id).p_W = p_W;
  slot(id).n_W = normal_W;
  attach(id);
  ++live_;
  return id;
}

PointId PointStore::new_slot() {
  const auto id = static_cast<PointId>(num_slots_);
  if (num_slots_ == chunks_.size() * kChunk) chunks_.push_back(std::make_unique<Slot[]>(kChunk));
  ++num_slots_;
  if (move_tol2_ > 0.0) fit_W_.emplace_back();
  return id;
}

void PointStore::remove(PointId id) {
  if (!alive(id)) throw InvalidInput("PointStore::remove: id " + std::to_string(id) + " is not a live point");
  detach(id);
  slot(id).index = kDead;
  free_.push_back(id);
  --live_;
}

void PointStore::move(PointId id, const Eigen::Vector3d& p_W) {
  if (!alive(id)) throw InvalidInput("PointStore::move: id " + std::to_string(id) + " is not a live point");
  if (!p_W.allFinite()) throw InvalidInput("PointStore::move: new position of id " + std::to_string(id) + " is not finite");
  const CellKey leaf = leaf_of(p_W);
  if (leaf == leaf_of(slot(id).p_W)) {
    const Eigen::Vector3d fit = fitted_position(id);
    slot(id).p_W = p_W;
    // Within the tolerance of where the fits saw it: they keep that position (no change listed).
    if (move_tol2_ > 0.0 && (p_W - fit).squaredNorm() <= move_tol2_) return;
    changed_.push_back(fit);
    changed_.push_back(p_W);
    if (move_tol2_ > 0.0) fit_W_[id] = p_W;
    dirty_.insert(leaf);
    return;
  }
  detach(id);
  slot(id).p_W = p_W;
  attach(id);
}

void PointStore::attach(PointId id) {
  Slot& s = slot(id);
  if (move_tol2_ > 0.0) fit_W_[id] = s.p_W;  // fitted where it is now
  changed_.push_back(s.p_W);
  const CellKey leaf = leaf_of(s.p_W);
  // Points come in runs of one leaf (a frame's samples in voxel order): the run's bucket is looked
  // up, and the leaf marked dirty, once.
  if (!last_bucket_.p || leaf != last_leaf_) {
    last_bucket_.p = &leaves_[leaf];
    last_leaf_ = leaf;
    dirty_.insert(leaf);
  }
  auto& bucket = *last_bucket_.p;
  s.index = static_cast<std::uint32_t>(bucket.size());
  bucket.push_back(id);
}

void PointStore::detach(PointId id) {
  Slot& s = slot(id);
  changed_.push_back(fitted_position(id));  // where the fits saw it
  const CellKey leaf = leaf_of(s.p_W);
  auto it = leaves_.find(leaf);
  auto& bucket = it->second;
  const PointId last = bucket.back();
  bucket[s.index] = last;
  slot(last).index = s.index;
  bucket.pop_back();
  dirty_.insert(leaf);
  if (bucket.empty()) {
    if (last_bucket_.p == &bucket) last_bucket_.p = nullptr;
    leaves_.erase(it);
  }
}

std::span<const PointId> PointStore::leaf_points(const CellKey& leaf) const {
  auto it = leaves_.find(leaf);
  if (it == leaves_.end()) return {};
  return it->second;
}

std::vector<CellKey> PointStore::take_dirty() {
  std::vector<CellKey> out(dirty_.begin(), dirty_.end());
  dirty_.clear();
  last_bucket_.p = nullptr;  // its leaf is no longer marked dirty
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Eigen::Vector3d> PointStore::take_changed_positions() {
  std::vector<Eigen::Vector3d> out;
  out.swap(changed_);
  return out;
}

std::vector<PointId> PointStore::ids() const {
  std::vector<PointId> out;
  out.reserve(live_);
  for (PointId i = 0; i < num_slots_; ++i)
    if (slot(i).index != kDead) out.push_back(i);
  return out;
}

}  // namespace idmp
