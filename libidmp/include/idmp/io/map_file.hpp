#pragma once
// Versioned binary map file: the config and the training points, enough to rebuild the exact field
// (refit is deterministic, so Mapper::reset_points(points_W) answers queries as the saved mapper did).
//
// Layout, all integers and doubles little-endian:
//   offset 0   8 bytes   magic "IDMPMAP\0"
//          8   u32       format version (kMapFileVersion)
//         12   u32       reserved, 0
//         16   u64       config JSON length L (bytes)
//         24   L bytes   config JSON (config_to_json, one line)
//     24 + L   u64       number of points N
//     32 + L   24 N      points as x y z doubles (world frame, metres), point after point
//  32 + L + 24N  12 N   (version >= 2) normals as x y z floats (unit towards the free side, or zero)
//  (version 3) the observed-space record (idmp/observed_space.hpp):
//              u32       1 if the map has a record, 0 if not (saved from bare points)
//              u32       reserved, 0
//              f64       voxel edge (m)
//              u64       number of bricks B
//              76 B      per brick: key as 3 x i32, then 8 x u64 bit words (bit x + 8 y of word z)
//     ... end  u64       FNV-1a 64-bit hash of every preceding byte
// Version 1 files (no normals) still load, with zero normals. Version 1 and 2 files (and version 3
// files saved without a record) load with LoadedMap::observed->has_record() == false: such a map
// does not know what was seen, so every point answers observed = 0 (unknown), the safe answer; the
// command line warns about it.
//
// Free functions without shared state: safe to call concurrently on different files.
#include <idmp/mapper.hpp>
#include <idmp/observed_space.hpp>

#include <cstdint>
#include <string>

namespace idmp {

inline constexpr std::uint32_t kMapFileVersion = 3;

/// Writes the map atomically (temporary sibling + rename). Throws InvalidInput naming the path if it
/// cannot be written or a point is not finite.
void save_map(const std::string& path, const MapperConfig& cfg, const Eigen::Matrix3Xd& points_W);
/// The same with the points' normals (3 x N, as Mapper::training_normals()).
void save_map(const std::string& path, const MapperConfig& cfg, const Eigen::Matrix3Xd& points_W,
              const Eigen::Matrix3Xd& normals_W);
/// The same with the observed-space record (Mapper::observed()); null writes "no record".
void save_map(const std::string& path, const MapperConfig& cfg, const Eigen::Matrix3Xd& points_W,
              const Eigen::Matrix3Xd& normals_W, const ObservedSnapshot* observed);

struct LoadedMap {
  MapperConfig config;
  Eigen::Matrix3Xd points_W;
  Eigen::Matrix3Xd normals_W;  ///< 3 x N, zero columns where unknown (and for version 1 files)
  /// Never null; has_record() false when the file holds no record (versions 1-2, or bare points).
  std::shared_ptr<const ObservedSnapshot> observed;
};

/// Reads a map file. Throws InvalidInput with one line naming the file for a missing, truncated,
/// corrupted (checksum), wrong-magic or wrong-version file, or an invalid embedded config.
LoadedMap load_map(const std::string& path);

/// The field of a loaded map, rebuilt exactly as the mapper had it (Mapper::reset_points + refit): the
/// same answers as before saving. Self-contained: it outlives `map`.
std::shared_ptr<const FieldSnapshot> map_snapshot(const LoadedMap& map);

}  // namespace idmp
