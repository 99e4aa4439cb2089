#include "idmp/distance_field.hpp"

#include "field/field_access.hpp"
#include "field/leaf_fit.hpp"
#include "field/refit_candidates.hpp"
#include "field/snapshot_state.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_set>

#include <Eigen/Geometry>

namespace idmp {
namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
// A leaf whose margin alphas moved by at most this much in sum since its fit keeps its model (see
// refit): its right-hand side then differs by <= this in every entry, well below the depth noise.
constexpr double kMarginAlphaTol = 1e-4;
int leaf_cells(const FieldConfig& c) { return std::max(1, static_cast<int>(std::lround(c.leaf_size_m / c.min_spacing_m))); }
std::shared_ptr<const FieldSnapshot> make_snapshot(const FieldConfig& cfg, std::vector<std::shared_ptr<const LeafModel>> leaves,
                                                   const detail::FieldMemory& mem, bool cap_at_nearest) {
  auto state = std::make_shared<detail::SnapshotState>(cfg, std::move(leaves), mem.indexes);
  state->cap_at_nearest = cap_at_nearest;
  return std::make_shared<const FieldSnapshot>(std::shared_ptr<const detail::SnapshotState>(std::move(state)));
}
}  // namespace

struct DistanceField::Impl {
  explicit Impl(const FieldConfig& cfg);
  std::vector<PointId> insert(const PointsRef& points_W);
  std::vector<PointId> insert(const PointsRef& points_W, const PointsRef& normals_W);
  void remove(std::span<const PointId> ids);
  void move(std::span<const PointId> ids, const PointsRef& new_points_W);
  RefitStats refit();
  void thin_leaf(const CellKey& key, detail::ThinnedLeaf& out) const;

  FieldConfig cfg_;
  KernelParams kp_;
  PointStore store_;
  int margin_leaves_ = 1;
  double reach_m_ = 0.0;
  // Thinned training points (one per voxel) of each leaf with cached row sums (leaf_fit.hpp).
  std::unordered_map<CellKey, detail::ThinnedLeaf, CellKeyHash> thinned_;
  std::unordered_map<CellKey, std::shared_ptr<const LeafModel>, CellKeyHash> models_;
  std::shared_ptr<const FieldSnapshot> snapshot_;
  std::vector<std::uint32_t> cand_grid_;  // refit's scratch (nearest_per_leaf), kept for its capacity
  detail::FieldMemory memory_;  // shared with the snapshots and leaf GPs (field_memory.hpp)
  bool cap_at_nearest_ = true;  // SnapshotState::cap_at_nearest of the snapshots it publishes
};

DistanceField::Impl::Impl(const FieldConfig& cfg)
    : cfg_(cfg), kp_((cfg.validate(), cfg)), store_(cfg.min_spacing_m, leaf_cells(cfg), cfg.refit_move_tol_m) {
  // Row sums reach kernel values down to 1e-4 (SE: 4.3 l; Matern decays slower: 7.3 l).
  reach_m_ = (cfg_.kernel == KernelType::SquaredExponential ? std::sqrt(2.0 * std::log(1e4)) : 7.3) * cfg_.length_scale_m;
  margin_leaves_ = std::max(1, static_cast<int>(std::ceil((cfg_.margin_m + reach_m_) / store_.leaf_size_m())));
  std::atomic_store(&snapshot_, make_snapshot(cfg_, {}, memory_, cap_at_nearest_));
}

std::vector<PointId> DistanceField::Impl::insert(const PointsRef& points_W) {
  require_finite(points_W, "insert points_W");
  // Only into an empty store: reserving the exact size of every batch would defeat the doubling.
  if (store_.size() == 0) store_.reserve_more(static_cast<std::size_t>(points_W.cols()));
  std::vector<PointId> ids(static_cast<std::size_t>(points_W.cols()));
  for (Eigen::Index i = 0; i < points_W.cols(); ++i) ids[i] = store_.insert(points_W.col(i));
  return ids;
}

std::vector<PointId> DistanceField::Impl::insert(const PointsRef& points_W, const PointsRef& normals_W) {
  if (normals_W.cols() != points_W.cols())
    throw InvalidInput("insert: " + std::to_string(points_W.cols()) + " points but " + std::to_string(normals_W.cols()) +
                       " normals");
  require_finite(points_W, "insert points_W");
  require_finite(normals_W, "insert normals_W");
  std::vector<PointId> ids(static_cast<std::size_t>(points_W.cols()));
  for (Eigen::Index i = 0; i < points_W.cols(); ++i)
    ids[i] = store_.insert(points_W.col(i), normals_W.col(i).cast<float>());
  return ids;
}

void DistanceField::Impl::remove(std::span<const PointId> ids) {
  std::unordered_set<PointId> seen;
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (!store_.alive(ids[i]) || !seen.insert(ids[i]).second)
      throw InvalidInput("remove: ids[" + std::to_string(i) + "] = " + std::to_string(ids[i]) +
                         " is not a live point (or repeated)");
  for (PointId id : ids) store_.remove(id);
}

void DistanceField::Impl::move(std::span<const PointId> ids, const PointsRef& new_points_W) {
  if (static_cast<Eigen::Index>(ids.size()) != new_points_W.cols())
    throw InvalidInput("move: " + std::to_string(ids.size()) + " ids but " + std::to_string(new_points_W.cols()) + " points");
  require_finite(new_points_W, "move new_points_W");
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (!store_.alive(ids[i]))
      throw InvalidInput("move: ids[" + std::to_string(i) + "] = " + std::to_string(ids[i]) + " is not a live point");
  for (std::size_t i = 0; i < ids.size(); ++i) store_.move(ids[i], new_points_W.col(static_cast<Eigen::Index>(i)));
}

// One training point per voxel: the one nearest the voxel centre (ties broken by coordinates), so the
// choice depends only on the positions present, never on insertion order or ids.
void DistanceField::Impl::thin_leaf(const CellKey& key, detail::ThinnedLeaf& out) const {
  const auto ids = store_.leaf_points(key);
  struct Cand {
    CellKey voxel;
    double d2;
    Eigen::Vector3d p;
    Eigen::Vector3f n;
  };
  thread_local std::vector<Cand> c;  // per-thread scratch, reused across leaves
  c.clear();
  for (PointId id : ids) {
    const Eigen::Vector3d p = store_.fitted_position(id);  // a move within refit_move_tol_m is not seen
    const CellKey v = store_.voxel_of(p);
    c.push_back({v, (p - store_.voxel_center(v)).squaredNorm(), p, store_.normal(id)});
  }
  // Sorted by voxel, the best candidate of each voxel first: output in voxel order, as before.
  std::sort(c.begin(), c.end(), [](const Cand& a, const Cand& b) {
    if (a.voxel != b.voxel) return a.voxel < b.voxel;
    if (a.d2 != b.d2) return a.d2 < b.d2;
    return std::lexicographical_compare(a.p.data(), a.p.data() + 3, b.p.data(), b.p.data() + 3);
  });
  // Exactly as many as the leaf keeps: grown by push_back and reused across re-thinnings, the
  // vectors held ~50% spare (1.8 MB of the 2 cm map's 3.5 MB of thinned points, RESULTS section 47).
  std::size_t kept = 0;
  for (std::size_t i = 0; i < c.size(); ++i) kept += i == 0 || c[i].voxel != c[i - 1].voxel;
  if (out.points_W.capacity() != kept) {
    std::vector<Eigen::Vector3d>().swap(out.points_W);
    std::vector<Eigen::Vector3f>().swap(out.normals_W);
    out.points_W.reserve(kept);
    out.normals_W.reserve(kept);
  }
  out.points_W.clear();
  out.normals_W.clear();
  for (std::size_t i = 0; i < c.size(); ++i)
    if (i == 0 || c[i].voxel != c[i - 1].voxel) out.points_W.push_back(c[i].p), out.normals_W.push_back(c[i].n);
}

RefitStats DistanceField::Impl::refit() {
  RefitStats st;
  auto t0 = std::chrono::steady_clock::now();
  const std::vector<CellKey> dirty = store_.take_dirty();
  st.dirty_leaves = dirty.size();
  // Entries are created serially, then filled in parallel (no rehash while threads write).
  std::vector<detail::ThinnedLeaf*> slots(dirty.size(), nullptr);
  for (std::size_t i = 0; i < dirty.size(); ++i) {
    if (store_.leaf_points(dirty[i]).empty()) thinned_.erase(dirty[i]);
    else slots[i] = &thinned_[dirty[i]];
  }
  tbb::parallel_for(std::size_t(0), dirty.size(), [&](std::size_t i) {
    if (slots[i]) thin_leaf(dirty[i], *slots[i]);
  });
  // A change reaches the row sums of thinned points within reach of it (and the voxel it may have
  // re-thinned), and the fits of leaves holding those points or it in their margin: refit exactly the
  // leaves whose box lies within that radius of a changed position.
  // Candidates with their distance to the nearest change: row sums are recomputed only within
  // reach_r of one, fits within radius.
  std::vector<std::pair<CellKey, double>> cand;
  for (const auto& k : dirty) cand.emplace_back(k, 0.0);
  const double slack = std::sqrt(3.0) * cfg_.min_spacing_m;
  const double radius = cfg_.margin_m + reach_m_ + slack, reach_r = reach_m_ + slack;
  // Within force_r of a change a leaf's own or margin points may have changed: it is always refitted.
  // Beyond, only its margin points' row sums can have, and it is refitted when their alphas moved.
  const double force_r = cfg_.margin_m + slack;
  const double L = store_.leaf_size_m();
  const std::vector<Eigen::Vector3d> changed = store_.take_changed_positions();
  if (models_.empty()) {
    // A fresh field (e.g. the mapper's Frustum Field): every leaf is new.
    for (const auto& kv : thinned_) cand.emplace_back(kv.first, 0.0);
  } else {
    // Per leaf box of changes, the leaves within radius with the distance to the nearest change.
    detail::add_change_candidates(changed, store_, L, radius, force_r, cand);
  }
  detail::nearest_per_leaf(cand, cand_grid_);
  // Each candidate's entries looked up in parallel (read-only), then compacted in key order.
  std::vector<detail::ThinnedLeaf*> cand_slot(cand.size(), nullptr);
  std::vector<char> cand_model(cand.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cand.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      if (auto t = thinned_.find(cand[i].first); t != thinned_.end()) cand_slot[i] = &t->second;
      cand_model[i] = models_.count(cand[i].first) != 0;
    }
  });
  std::vector<CellKey> keys;
  std::vector<char> need_rowsums, may_keep;
  std::vector<detail::ThinnedLeaf*> fit_slots;
  for (std::size_t i = 0; i < cand.size(); ++i) {
    detail::ThinnedLeaf* t = cand_slot[i];
    if (!t && !cand_model[i]) continue;
    keys.push_back(cand[i].first);
    fit_slots.push_back(t);
    may_keep.push_back(cand[i].second > force_r && t && cand_model[i]);
    need_rowsums.push_back(t && (cand[i].second <= reach_r || t->rowsum.size() != t->points_W.size()));
  }
  const int fit_rings = static_cast<int>(std::ceil(std::max(reach_m_, cfg_.margin_m) / store_.leaf_size_m()));
  const detail::LeafFitContext ctx{&thinned_, kp_, store_.leaf_size_m(), cfg_.margin_m, reach_m_, fit_rings, memory_.factors};
  // In place (a row sum reads only thinned points, never another leaf's row sums): each leaf keeps its
  // vector rather than swapping in a fresh one every frame.
  // Each leaf's neighbourhood is looked up once, here, and shared by its row sums, keep test and fit.
  std::vector<detail::LeafHood> hoods(keys.size());
  tbb::parallel_for(std::size_t(0), keys.size(), [&](std::size_t i) {
    detail::find_hood(ctx, keys[i], hoods[i]);
    if (need_rowsums[i]) detail::leaf_rowsums(ctx, keys[i], hoods[i], fit_slots[i]->rowsum);
  });
  std::vector<std::shared_ptr<const LeafModel>> fitted(keys.size());
  tbb::parallel_for(std::size_t(0), keys.size(), [&](std::size_t i) {
    auto prev = models_.find(keys[i]);  // read-only (no writer in this loop)
    if (may_keep[i] && detail::margin_alphas_within(ctx, keys[i], hoods[i], kMarginAlphaTol)) {
      fitted[i] = prev->second;
      return;
    }
    fitted[i] = detail::fit_leaf(ctx, keys[i], hoods[i], fit_slots[i] ? &fit_slots[i]->fit_alpha_m : nullptr,
                                 prev == models_.end() ? nullptr : prev->second.get());
  });
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (fitted[i]) models_[keys[i]] = std::move(fitted[i]);
    else models_.erase(keys[i]);
  }
  st.fitted_leaves = keys.size();
  st.fit_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  std::vector<std::shared_ptr<const LeafModel>> all;
  all.reserve(models_.size());
  for (const auto& kv : models_) all.push_back(kv.second);
  // Deterministic leaf order keeps the BVH, and so every query, independent of hash-map history.
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a->key < b->key; });
  auto snap = make_snapshot(cfg_, std::move(all), memory_, cap_at_nearest_);
  st.train_points = snap->num_training_points();
  std::atomic_store(&snapshot_, std::shared_ptr<const FieldSnapshot>(std::move(snap)));
  st.index_ms = ms_since(t0);
  return st;
}

DistanceField::DistanceField(const FieldConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
DistanceField::~DistanceField() = default;
DistanceField::DistanceField(DistanceField&&) noexcept = default;
DistanceField& DistanceField::operator=(DistanceField&&) noexcept = default;
std::vector<PointId> DistanceField::insert(const PointsRef& points_W) { return impl_->insert(points_W); }
std::vector<PointId> DistanceField::insert(const PointsRef& points_W, const PointsRef& normals_W) {
  return impl_->insert(points_W, normals_W);
}
void DistanceField::remove(std::span<const PointId> ids) { impl_->remove(ids); }
void DistanceField::move(std::span<const PointId> ids, const PointsRef& new_points_W) { impl_->move(ids, new_points_W); }
RefitStats DistanceField::refit() { return impl_->refit(); }
std::shared_ptr<const FieldSnapshot> DistanceField::snapshot() const { return std::atomic_load(&impl_->snapshot_); }
std::size_t DistanceField::num_points() const { return impl_->store_.size(); }
double DistanceField::leaf_size_m() const { return impl_->store_.leaf_size_m(); }
const FieldConfig& DistanceField::config() const { return impl_->cfg_; }

const PointStore& detail::FieldAccess::store(const DistanceField& f) { return f.impl_->store_; }
const detail::FieldMemory& detail::FieldAccess::memory(const DistanceField& f) { return f.impl_->memory_; }
void detail::FieldAccess::share_memory(DistanceField& f, const FieldMemory& from) { f.impl_->memory_ = from; }
void detail::FieldAccess::uncap(DistanceField& f) { f.impl_->cap_at_nearest_ = false; }

}  // namespace idmp
