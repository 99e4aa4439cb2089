#pragma once
// Which map point stands for each observed surface voxel at the training resolution. The mapper keeps
// one point per voxel and surface orientation, like a voxel union of every frame: a sample of a voxel
// that already has its point fuses into it (a running mean that stays inside the voxel), a sample of an
// empty voxel becomes a new point. Two points may share a voxel when they face opposite ways (the two
// faces of a thin part). Points that moved into an owned voxel (snapped onto a re-observed surface) are
// simply not owners.
//
// Single-threaded mutation; find() is const and may run from many threads between mutations.
#include <Eigen/Core>

#include <limits>
#include <unordered_map>
#include <vector>

#include "idmp/types.hpp"

namespace idmp::detail {

class SurfaceIndex {
 public:
  static constexpr PointId kNone = ~PointId(0);

  explicit SurfaceIndex(double voxel_m) : inv_(1.0 / voxel_m) {}

  /// The owner of p's voxel whose orientation agrees with n (either unknown counts as agreeing).
  /// normals(id) returns a point's stored normal.
  template <class Normals>
  PointId find(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Normals& normals) const {
    CellKey k;
    if (!key(p_W, k)) return kNone;
    const auto it = voxels_.find(k);
    if (it == voxels_.end()) return kNone;
    for (PointId id : it->second.ids)
      if (id != kNone && agrees(normals(id), n_W)) return id;
    return kNone;
  }

  /// Makes id an owner of p's voxel if a slot for its orientation is free; returns whether it did.
  template <class Normals>
  bool claim(PointId id, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Normals& normals) {
    CellKey k;
    if (!key(p_W, k) || find(p_W, n_W, normals) != kNone) return false;
    Slot& s = voxels_[k];
    PointId* free = s.ids[0] == kNone ? &s.ids[0] : s.ids[1] == kNone ? &s.ids[1] : nullptr;
    if (!free) return false;
    *free = id;
    if (owned_.size() <= id) owned_.resize(2 * static_cast<std::size_t>(id) + 16, CellKey{kUnowned, 0, 0});
    owned_[id] = k;
    return true;
  }

  /// After id moved to p: it takes p's voxel if that has room for it, and otherwise keeps the voxel it
  /// had (it still stands for it: fusion moves points by at most the fusion band). Releasing the old
  /// voxel there would let the next sample of it add a second point for the same surface.
  template <class Normals>
  void move(PointId id, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Normals& normals) {
    CellKey k;
    const bool owns = id < owned_.size() && owned_[id].x != kUnowned;
    if (!key(p_W, k) || (owns && k == owned_[id])) return;
    const auto it = voxels_.find(k);
    const bool room = it == voxels_.end() || (find(p_W, n_W, normals) == kNone &&
                                              (it->second.ids[0] == kNone || it->second.ids[1] == kNone));
    if (!room && owns) return;
    release(id);
    claim(id, p_W, n_W, normals);
  }

  /// Gives up id's voxel, if it owns one.
  void release(PointId id);
  void clear() { voxels_.clear(), owned_.clear(); }
  std::size_t voxels() const { return voxels_.size(); }

 private:
  static constexpr std::int32_t kUnowned = std::numeric_limits<std::int32_t>::min();
  struct Slot {
    PointId ids[2] = {kNone, kNone};
  };
  static bool agrees(const Eigen::Vector3f& a, const Eigen::Vector3d& b) {
    return a.squaredNorm() < 0.25f || b.squaredNorm() < 0.25 || a.cast<double>().dot(b) > -0.7;  // only near-opposite faces stay apart: far normals are noisy
  }
  // False beyond the int32 voxel range (1e30 m and the like): such points just own nothing.
  bool key(const Eigen::Vector3d& p, CellKey& k) const {
    const Eigen::Vector3d c = (p * inv_).array().floor();
    if (!(c.cwiseAbs().maxCoeff() < 2.0e9)) return false;
    k = {static_cast<std::int32_t>(c.x()), static_cast<std::int32_t>(c.y()), static_cast<std::int32_t>(c.z())};
    return true;
  }

  double inv_;
  std::unordered_map<CellKey, Slot, CellKeyHash> voxels_;
  std::vector<CellKey> owned_;  // per PointId: its voxel, x = kUnowned if none
};

}  // namespace idmp::detail
