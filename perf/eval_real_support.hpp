#pragma once
// Helpers of perf/eval_real.cpp: a voxel union (centroid per voxel), exact nearest-point distances
// (nanoflann kd-tree), error statistics per reference-distance band, the query grid, and the seeded
// input degradations (pose perturbation, pixel dropout). Public API types only.
#include <idmp/camera.hpp>
#include <idmp/io/sequence_reader.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace eval_real {

/// Open-addressing hash voxel -> (sum of offsets from the voxel corner, count); the union keeps one
/// centroid per voxel, so memory grows with the number of voxels, not with the number of pixels added.
/// One 24-byte slot per voxel (key and sums together: one cache miss per insertion).
class VoxelUnion {
 public:
  explicit VoxelUnion(double voxel_m, std::size_t expected = 1024);
  void add(const Eigen::Vector3d& p_W);
  /// Adds every voxel of o (in o's slot order; merge in a fixed order for reproducible sums).
  void merge(const VoxelUnion& o);
  /// Empties the union and keeps its capacity (reused per frame without reallocating).
  void clear();
  std::size_t size() const { return used_; }
  double voxel_m() const { return voxel_m_; }
  /// One centroid per voxel hit by at least min_frames frames, ordered by voxel key (deterministic).
  Eigen::Matrix3Xd centroids(std::uint32_t min_frames = 1) const;
  /// Frames that hit the voxel holding p_W (0 if none).
  std::uint32_t frames_at(const Eigen::Vector3d& p_W) const;

 private:
  struct Slot {
    std::uint64_t key;
    float sx, sy, sz;  ///< sums of the offsets from the voxel's min corner, metres
    std::uint32_t n;       ///< points
    std::uint32_t frames;  ///< frames that hit the voxel (counted by merge(): one per merged per-frame union)
  };
  static constexpr std::uint64_t kEmpty = ~0ull;
  static constexpr std::int64_t kBias = 1048576;  // 21 bits per axis
  void add_slot(const Slot& s, bool count_frames);
  std::uint64_t key_of(const Eigen::Vector3d& p_W, Eigen::Array3d* offset) const;
  void grow();
  double voxel_m_, inv_;
  std::vector<Slot> slots_;
  std::size_t used_ = 0;
  std::uint64_t last_key_ = kEmpty;
  std::size_t last_slot_ = 0;
};

/// Exact nearest-point distance to a fixed point set (kd-tree); queries run in parallel (oneTBB).
class NearestPoint {
 public:
  explicit NearestPoint(Eigen::Matrix3Xd points_W);
  ~NearestPoint();
  NearestPoint(const NearestPoint&) = delete;
  NearestPoint& operator=(const NearestPoint&) = delete;
  std::size_t size() const { return static_cast<std::size_t>(pts_.cols()); }
  /// Distance from every column of q_W to its nearest point (infinity if the set is empty).
  std::vector<double> distances_m(const Eigen::Matrix3Xd& q_W) const;

 private:
  struct Impl;
  Eigen::Matrix3Xd pts_;
  std::unique_ptr<Impl> impl_;
};

/// Calls fn(p_W) for every valid pixel of f: finite depth within [depth_min_m, depth_max_m],
/// back-projected with the frame's intrinsics and pose T_W_C.
template <class F>
void for_each_valid_point(const idmp::DepthFrame& f, F&& fn) {
  const auto& K = f.intrinsics;
  const Eigen::Matrix3d R = f.T_W_C.linear();
  const Eigen::Vector3d t = f.T_W_C.translation();
  for (int v = 0; v < f.depth.height; ++v)
    for (int u = 0; u < f.depth.width; ++u) {
      const double z = f.depth.at(u, v);
      if (!(std::isfinite(z) && z > 0 && z >= K.depth_min_m && z <= K.depth_max_m)) continue;
      const Eigen::Vector3d p_C((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
      fn(Eigen::Vector3d(R * p_C + t));
    }
}

/// Number of valid pixels (the same test as for_each_valid_point).
std::size_t count_valid(const idmp::DepthFrame& f);

struct Band {
  double lo_m, hi_m;  ///< reference distance in [lo_m, hi_m)
};

/// Error statistics of one method in one band; error = method - reference.
struct BandStats {
  Band band{};
  std::size_t count = 0;      ///< query points in the band
  std::size_t nonfinite = 0;  ///< of them, method answered NaN/inf (left out of the statistics)
  double median_abs_m = 0, mean_signed_m = 0, rmse_m = 0;
  double p95_abs_m = 0;
  double share_over_5cm = 0;  ///< share of the finite answers with |error| > 5 cm
};

std::vector<BandStats> band_stats(const std::vector<double>& ref_m, const std::vector<double>& est_m,
                                  const std::vector<Band>& bands);

/// Regular grid with spacing step_m: points at integer multiples of step_m (world-aligned, so the grid
/// of a smaller box is a subset of the grid of a larger one) inside [lo_W, hi_W].
Eigen::Matrix3Xd grid_points(const Eigen::Vector3d& lo_W, const Eigen::Vector3d& hi_W, double step_m);

/// T_W_C * dT with dT a random rigid error: translation N(0, sigma_m / sqrt(3)) per camera axis and
/// rotation vector N(0, sigma_rad / sqrt(3)) per camera axis (about the optical centre), so that sigma_m
/// and sigma_rad are the RMS of the translation and rotation error magnitudes.
Eigen::Isometry3d perturb_pose(const Eigen::Isometry3d& T_W_C, double sigma_m, double sigma_rad, std::mt19937_64& rng);

/// Sets a share p of the valid pixels to 0 ("no return"), each pixel independently; returns how many.
std::size_t drop_pixels(idmp::DepthFrame& f, double p, std::mt19937_64& rng);

/// Seed of frame i's random stream, so a frame's degradation does not depend on the frame range.
std::uint64_t frame_seed(std::uint64_t seed, std::size_t frame, std::uint64_t stream);

/// Voxel unions of every valid pixel of frames [first, last) (camera 0, the sequence's own poses):
/// the reference at ref_voxel_m and one union per resolution, plus each frame's valid-pixel share.
struct PixelUnions {
  Eigen::Matrix3Xd ref;
  std::vector<Eigen::Matrix3Xd> at_res;  ///< one per resolution, same order
  std::vector<double> valid_share;       ///< per frame: valid pixels / pixels
  std::size_t valid_pixels = 0;
  bool from_cache = false;
};

/// Builds the unions (frames read and voxelised in parallel, merged in frame order). With a non-empty
/// cache_dir, each union is loaded from / saved to cache_dir/<sequence>_<first>-<last>_<voxel um>.bin.
/// ref_min_frames > 1 keeps only reference points whose 5 cm cell was hit by that many frames (drops
/// isolated few-frame outlier blobs; the per-resolution unions always keep every pixel).
PixelUnions pixel_unions(const idmp::SequenceReader& reader, std::size_t first, std::size_t last, double ref_voxel_m,
                         const std::vector<double>& resolutions_m, const std::string& cache_dir,
                         std::uint32_t ref_min_frames = 1);

double median(std::vector<double> v);
double share_above(const std::vector<double>& v, double threshold);

}  // namespace eval_real
