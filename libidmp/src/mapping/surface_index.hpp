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
    return find_if(p_W, [&](PointId id) { return agrees(normals(id), n_W); });
  }
  /// The first owner of p's voxel for which agree(id) holds.
  template <class Agree>
  PointId find_if(const Eigen::Vector3d& p_W, const Agree& agree) const {
    CellKey k;
    if (!key(p_W, k)) return kNone;
    const Entry* e = voxels_.find(k);
    if (!e) return kNone;
    for (PointId id : e->ids)
      if (id != kNone && agree(id)) return id;
    return kNone;
  }
  /// Whether orientations a and b agree: only near-opposite faces stay apart (far normals are noisy);
  /// either unknown (zero) agrees with everything.
  static bool agrees(const Eigen::Vector3f& a, const Eigen::Vector3d& b) {
    return a.squaredNorm() < 0.25f || b.squaredNorm() < 0.25 || a.cast<double>().dot(b) > kOppositeCos;
  }
  static constexpr double kOppositeCos = -0.7;

  /// Makes id an owner of p's voxel if a slot for its orientation is free; returns whether it did.
  template <class Normals>
  bool claim(PointId id, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Normals& normals) {
    CellKey k;
    if (!key(p_W, k) || find(p_W, n_W, normals) != kNone) return false;
    Entry& s = voxels_.insert(k);
    PointId* free = s.ids[0] == kNone ? &s.ids[0] : s.ids[1] == kNone ? &s.ids[1] : nullptr;
    if (!free) return false;
    *free = id;
    // Grown by a quarter, not doubled: 12 bytes per id, ~1.2 MB at 2 cm (RESULTS section 40).
    if (owned_.size() <= id) owned_.resize(static_cast<std::size_t>(id) + id / 4 + 16, CellKey{kUnowned, 0, 0});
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
    const Entry* e = voxels_.find(k);
    const bool room = !e || (find(p_W, n_W, normals) == kNone && (e->ids[0] == kNone || e->ids[1] == kNone));
    if (!room && owns) return;
    release(id);
    claim(id, p_W, n_W, normals);
  }

  /// Gives up id's voxel, if it owns one.
  void release(PointId id);
  /// p's voxel; false beyond the int32 voxel range.
  bool voxel_of(const Eigen::Vector3d& p_W, CellKey& k) const { return key(p_W, k); }
  void clear() { voxels_.clear(), owned_.clear(); }
  std::size_t voxels() const { return voxels_.size(); }

 private:
  static constexpr std::int32_t kUnowned = std::numeric_limits<std::int32_t>::min();
  struct Entry {
    CellKey key;
    PointId ids[2];  // both kNone: an empty slot of the table
    bool empty() const { return ids[0] == kNone && ids[1] == kNone; }
  };
  // Open addressing with linear probing and backward-shift erase, 20 bytes per slot at a load of
  // 3/8 to 3/4: std::unordered_map took a 48-byte node plus a bucket per voxel (~4.7 MB for the 82k
  // voxels of 7-Scenes at 2 cm; RESULTS section 40). Only find, insert and erase are needed.
  class VoxelTable {
   public:
    const Entry* find(const CellKey& k) const {
      if (slots_.empty()) return nullptr;
      for (std::size_t i = home(k);; i = (i + 1) & mask_) {
        const Entry& e = slots_[i];
        if (e.empty()) return nullptr;
        if (e.key == k) return &e;
      }
    }
    /// The entry of k, added (with no ids) if absent. Invalidates pointers from find.
    Entry& insert(const CellKey& k);
    /// Removes e (an entry of this table whose ids are both kNone).
    void erase(const Entry* e);
    std::size_t size() const { return size_; }
    void clear() { slots_.clear(), slots_.shrink_to_fit(), size_ = 0, mask_ = 0; }

   private:
    std::size_t home(const CellKey& k) const {
      const std::uint64_t h = (std::uint64_t(std::uint32_t(k.x)) * 0x9E3779B97F4A7C15ull) ^
                              (std::uint64_t(std::uint32_t(k.y)) * 0xC2B2AE3D27D4EB4Full) ^
                              (std::uint64_t(std::uint32_t(k.z)) * 0x165667B19E3779F9ull);
      return static_cast<std::size_t>(h ^ (h >> 29)) & mask_;
    }
    void rehash(std::size_t capacity);
    std::vector<Entry> slots_;
    std::size_t size_ = 0, mask_ = 0;
  };
  // False beyond the int32 voxel range (1e30 m and the like): such points just own nothing.
  bool key(const Eigen::Vector3d& p, CellKey& k) const {
    const Eigen::Vector3d c = (p * inv_).array().floor();
    if (!(c.cwiseAbs().maxCoeff() < 2.0e9)) return false;
    k = {static_cast<std::int32_t>(c.x()), static_cast<std::int32_t>(c.y()), static_cast<std::int32_t>(c.z())};
    return true;
  }

  double inv_;
  VoxelTable voxels_;
  std::vector<CellKey> owned_;  // per PointId: its voxel, x = kUnowned if none
};

}  // namespace idmp::detail
