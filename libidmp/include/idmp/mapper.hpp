#pragma once
// The IDMP update: Frustum Field from the current frame(s), fusion, visibility-checked dynamic removal,
// insertion, refit, and publication of an immutable snapshot.
#include <memory>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "idmp/camera.hpp"
#include "idmp/config.hpp"
#include "idmp/distance_field.hpp"
#include "idmp/observed_space.hpp"

namespace idmp {

enum class CullMethod { Octree, Embree };

/// Mapper parameters. Lengths default to multiples of the field resolution (see at_resolution()).
struct MapperRatios {
  static constexpr double eta_fuse = 0.5;        // fusion band, in resolutions
  static constexpr double eta_dyn = 1.0;         // removal threshold on the Frustum Field distance
  static constexpr double visibility_margin = 1.0;  // measured depth must lie this far behind the point
  static constexpr double insert_tangent_radius = 0.75;  // far-range noise match: disc around the ray
  static constexpr double fuse_min_step = 0.05;
};

struct MapperConfig {
  FieldConfig field{};
  double eta_fuse_m = MapperRatios::eta_fuse * FieldConfig::kDefaultResolution_m;
  double eta_dyn_m = MapperRatios::eta_dyn * FieldConfig::kDefaultResolution_m;
  double visibility_margin_m = MapperRatios::visibility_margin * FieldConfig::kDefaultResolution_m;
  /// The map keeps one point per observed surface voxel of the training resolution and orientation
  /// (a voxel union of every frame; each point is the running mean of its own voxel's samples). Where
  /// 3 sigma of depth noise exceeds a voxel, a sample of an empty voxel first looks along its camera ray
  /// within 3 sigma for a point of the same surface within this radius of the ray (or 3/4 of 3 sigma)
  /// and is represented by it: noise alone must not stack a far wall into a slab of voxels.
  double insert_tangent_radius_m = MapperRatios::insert_tangent_radius * FieldConfig::kDefaultResolution_m;
  /// Depth noise model of the sensors, sigma(range) = depth_noise_m_per_m2 * range^2 (structured
  /// light and stereo grow quadratically; Kinect-class ~0.0015-0.002). Thresholds never go below
  /// 3 sigma at the point's range: removal needs d > max(eta_dyn_m, 3 sigma) and a depth more than max(visibility_margin_m,
  /// 3 sigma) behind the point. Otherwise noise at 3-4 m keeps adding and removing points every frame.
  /// A sensor property: not rescaled with the resolution; 0 = off.
  double depth_noise_m_per_m2 = 0.0015;
  /// A depth jump between neighbouring pixels beyond depth_edge_ratio * z + 4 sigma(z) is a depth edge
  /// (0.02: surfaces up to ~84 deg incidence at 585 px focal length stay continuous). A pixel with such a
  /// jump to both neighbours along an image axis is dropped when it lies between them (a flying pixel
  /// between two surfaces) or when the other axis has no neighbour within 2 sigma(z) of it (an isolated
  /// spike). A spike with such support is kept: a pole or bar one pixel wide, or the zig-zag of a
  /// structured-light depth edge, whose pixels read the near or the far surface exactly (7-Scenes 0-249
  /// at 2 cm: far-band medians 0.29 / 0.20 -> 0.25 / 0.17 cm, perf/RESULTS.md section 74). Trade-off:
  /// two blended (time-of-flight) edge pixels of similar depth support each other and stay. A sensor and
  /// scene property: not rescaled with the resolution.
  double depth_edge_ratio = 0.02;
  /// Mixed pixels (a time-of-flight or stereo pixel straddling a depth edge reads a blend of the two
  /// surfaces: a point in the free space between them). Along an image axis, a pixel whose neighbours
  /// are split by a depth edge (they differ by more than the depth-edge jump above), that lies more
  /// than depth_mixed_sigmas sigma(z) from both of them and that continues neither side's slope (the
  /// pixel beyond that neighbour) within that margin is dropped, even within the depth-edge jump of one
  /// side. Thin structure in front stays (a pole's pixels lie within noise of each other), and so do
  /// slanted surfaces up to their silhouette (their pixels continue the slope). Trade-off
  /// (perf/RESULTS.md section 61): on slants steeper than max(depth_mixed_sigmas sigma, half the
  /// depth-edge jump) per pixel (~84 deg incidence at 2 m), pixels that noise moves off the slope by more
  /// than the margin go too. A sensor property: not rescaled with the resolution; 0 = off.
  double depth_mixed_sigmas = 3.0;
  /// At a pixel stride above 1 (coarse resolutions), also sample the voxels the strided lattice missed
  /// from the pixels it skipped (one sample per missed voxel, noise tails of sampled surfaces left out).
  /// On 7-Scenes at 5 cm it lowers the far-band medians by ~18% (perf/RESULTS.md section 62) for a few
  /// percent of the update time (section 68). No effect at stride 1 (the default at 2 cm).
  bool fill_stride_gaps = true;
  /// Pose error the removal rule tolerates (translation; rotation in radians). A point is removed only
  /// when every valid reading within the pixel neighbourhood its projection could move by under this
  /// error lies behind it (by the visibility margin, 3 sigma and the translation error), so pose error,
  /// noise and depth edges do not delete static structure. Sensor/tracking properties: not rescaled.
  /// Trade-off (perf/RESULTS.md section 14): on 7-Scenes, whose static surfaces reappear several cm
  /// deeper from later views, 2 cm / 1 deg halves the false removal (4.2% -> 2.0% of inserted points,
  /// frames 0-249 at 2 cm) but widens the band around current surfaces where no-return evidence cannot
  /// clear, and arm_workcell then keeps 1% ghosts (0.03% at the defaults). Ghosts clearing wins.
  /// Beyond this tolerance, each update estimates the view's rigid residual pose error from the map points
  /// near the current surfaces and requires seen-through and no-return evidence to hold where that motion
  /// puts the point too; the motion is used when it moves some point by 0.3-6 times the translation
  /// tolerance (perf/RESULTS.md section 35; a misregistered frame no longer deletes what it misplaces).
  double removal_pose_tolerance_m = 0.01;
  double removal_pose_tolerance_rad = 0.0087;  // 0.5 deg
  /// Seen-through evidence removes a point when every reading around it lies at least
  /// removal_immediate_gap_m behind it and more than 90% of its neighbourhood returned (holes sit at
  /// depth edges, dark and specular surfaces), or when the current surface is farther than that (a moved
  /// object). A point seen through nearer than that is moved onto the current surface instead: real
  /// depth with pose drift and calibration error displaces static surfaces by a few cm between views,
  /// and deleting them would open phantom free space. Rescaled with the resolution (4 resolutions).
  /// A camera that moved since the point was last on or near a surface (by more than a tenth of the
  /// removal pose tolerances) sees it under another pose error than then: its seen-through evidence
  /// removes the point only if the update before saw it through as well, or if no-return evidence
  /// follows it in the next update (until then the point is snapped or kept). Trade-off: an object
  /// leaving in front of a moving camera goes one update later; on 7-Scenes 0-249 at 2 cm false
  /// removal fell 1.6% -> 0.8% (perf/RESULTS.md section 51). Fixed cameras are unchanged.
  /// Such a camera's seen-through evidence with a current surface within two pose reaches
  /// (removal_pose_tolerance_m + z removal_pose_tolerance_rad) of a settled point (fused in 2 updates,
  /// or its view's pose error measured) does not count at all: the point is neither snapped nor
  /// removed (coverage 89.1% -> 94.4% there, perf/RESULTS.md section 55); within three pose reaches
  /// when the view alignment measured the view's pose error (a trusted correction, section 69). Trade-off: an object nudged
  /// by less than that in front of a moving camera keeps its old surface beside the new one.
  double removal_immediate_gap_m = 0.08;
  /// No-return clearing: a map point whose whole pixel neighbourhood returned nothing (open space
  /// beyond range), within this depth of the camera, in no_return_clear_frames consecutive updates,
  /// and seen by no camera as a surface, is removed; one update more when the point was on or near a
  /// current surface in the update right before the streak (a surface dropping out rather than an
  /// object that left, perf/RESULTS.md section 21). Trade-off: dark or specular surfaces also return
  /// nothing, and clearing them makes phantom free space, which is worse for safety than a ghost; so
  /// the range is short, the evidence must cover the neighbourhood and repeat, and a camera whose
  /// share of valid pixels collapses (covered, blinded, unplugged) clears nothing. 0 = off.
  /// Each point remembers when it was last on or near a current surface, and the mapper the cameras'
  /// poses since. A camera that has not moved since then (within a tenth of the removal pose
  /// tolerances) clears also within the pose reach of a current surface, where a moving camera's
  /// evidence does not count (its pose error may displace a static edge by that much; a fixed camera's
  /// cannot, between its own views). A camera that has moved needs one more update per pose reach
  /// (removal_pose_tolerance_m + range * removal_pose_tolerance_rad) it moved since then, at most
  /// no_return_moving_frames more: a static dark or specular patch drops out from some viewpoints only
  /// (perf/RESULTS.md section 49: 7-Scenes false removal 2.7% -> 1.6% at 2 cm, arm_workcell ghosts
  /// > 5 cm 36 -> 21), and a slowly moving camera pays little (section 51). Streaks count to 127
  /// updates at most (longer requirements act as 127).
  double no_return_clear_range_m = 2.0;
  /// No-return clearing by a camera that has not moved since the point was last on or near a surface
  /// reaches this depth (when larger than no_return_clear_range_m; the rest of the rule is the same).
  /// A fixed camera's pixel that returned before and now returns nothing across its neighbourhood, in
  /// consecutive updates, saw its object leave; a moving camera's far dropouts are mostly static
  /// surfaces seen from a new angle, so they stay within no_return_clear_range_m. The default covers a
  /// person reaching into a workcell from beyond a depth camera's range (perf/RESULTS.md section 79).
  /// Off with no_return_clear_range_m = 0.
  double no_return_still_range_m = 4.0;
  int no_return_clear_frames = 2;
  int no_return_moving_frames = 4;
  /// Robot self-filter (update() with robot spheres): readings within a sphere's radius plus this margin
  /// are not mapped, and map points in that zone are removed (the robot occupies that space). The
  /// margin covers depth noise, joint-state latency and sphere-model error. A robot property: not rescaled.
  double self_filter_margin_m = 0.03;
  /// Back-projection keeps every pixel_stride-th pixel in u and v before downsampling (0 = auto:
  /// about three pixels per voxel side at 3 m: every pixel at 2 cm, every third at 5 cm; sparser
  /// sampling left voxels at grazing views unobserved and made centroids noisier). Above 1, the kept
  /// pixel of each pixel_stride x pixel_stride block moves every update, so a view samples every pixel
  /// within pixel_stride^2 updates (on 7-Scenes at 5 cm the fixed lattice never sampled 10% of the
  /// observed voxels: perf/RESULTS.md section 45); fill_stride_gaps samples what each frame's lattice
  /// still misses.
  int pixel_stride = 0;
  /// Fusion moves a point by d / (1 + n) after n earlier fusions (a running mean of the observed
  /// surfaces), with n capped here so the map keeps following slow changes.
  int fuse_max_observations = 10;
  /// Fusion moves shorter than this are skipped: they are below the noise and would only make the
  /// leaf dirty (a refit) for nothing.
  double fuse_min_step_m = MapperRatios::fuse_min_step * FieldConfig::kDefaultResolution_m;
  /// Truncation tolerance of the temporary Frustum Field (its answers only feed thresholds).
  double frustum_truncation_tol = 1e-4;
  CullMethod cull = CullMethod::Octree;

  MapperConfig at_resolution(double res) const;
  void validate() const;

  /// Visits the mapper's own fields; the nested FieldConfig is visited separately through
  /// field.for_each_field().
  template <class F>
  void for_each_field(F&& f) {
    f("eta_fuse_m", eta_fuse_m);
    f("eta_dyn_m", eta_dyn_m);
    f("visibility_margin_m", visibility_margin_m);
    f("insert_tangent_radius_m", insert_tangent_radius_m);
    f("depth_noise_m_per_m2", depth_noise_m_per_m2);
    f("depth_edge_ratio", depth_edge_ratio);
    f("depth_mixed_sigmas", depth_mixed_sigmas);
    f("fill_stride_gaps", fill_stride_gaps);
    f("removal_pose_tolerance_m", removal_pose_tolerance_m);
    f("removal_pose_tolerance_rad", removal_pose_tolerance_rad);
    f("removal_immediate_gap_m", removal_immediate_gap_m);
    f("no_return_clear_range_m", no_return_clear_range_m);
    f("no_return_still_range_m", no_return_still_range_m);
    f("no_return_clear_frames", no_return_clear_frames);
    f("no_return_moving_frames", no_return_moving_frames);
    f("self_filter_margin_m", self_filter_margin_m);
    f("pixel_stride", pixel_stride);
    f("fuse_max_observations", fuse_max_observations);
    f("fuse_min_step_m", fuse_min_step_m);
    f("frustum_truncation_tol", frustum_truncation_tol);
    f("cull", cull);
  }
};

const char* to_string(CullMethod c);
CullMethod cull_from_string(const std::string& s);

/// One collision sphere of a robot in view, at the joint state of the frame (world frame).
struct RobotSphere {
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};

/// What one update did, with the time of each stage in milliseconds. The Frustum Field fit and the cull
/// run side by side on two or more threads, each timed on its own, so the stage times may add up to
/// more than ms_total.
struct UpdateStats {
  std::size_t points_in = 0;  ///< downsampled points of the frame(s)
  std::size_t fused = 0, removed = 0, inserted = 0;
  std::size_t train_points = 0;  ///< training points of the map after the update
  std::size_t refit_leaves = 0;  ///< leaves refitted (changed, or within reach of a change)
  double ms_points = 0, ms_frustum_field = 0, ms_cull = 0, ms_query = 0, ms_rules = 0, ms_refit = 0, ms_total = 0;

  /// Visits every field once, in declaration order, as f(name, member): the counts (std::size_t), then
  /// the stage times (double, named ms_<stage>). The CLI, the Python dict and the tools take the stats
  /// from here, so a field added above reaches them all.
  template <class F>
  void for_each_field(F&& f) const {
    f("points_in", points_in);
    f("fused", fused);
    f("removed", removed);
    f("inserted", inserted);
    f("train_points", train_points);
    f("refit_leaves", refit_leaves);
    f("ms_points", ms_points);
    f("ms_frustum_field", ms_frustum_field);
    f("ms_cull", ms_cull);
    f("ms_query", ms_query);
    f("ms_rules", ms_rules);
    f("ms_refit", ms_refit);
    f("ms_total", ms_total);
  }
  /// The same with mutable members (one list: the const one, on this non-const object).
  template <class F>
  void for_each_field(F&& f) {
    std::as_const(*this).for_each_field(
        [&](const char* name, const auto& v) { f(name, const_cast<std::remove_cvref_t<decltype(v)>&>(v)); });
  }
};

/// Incremental IDMP mapper over one or several depth cameras.
///
/// Thread safety: update() (and load-style mutation) must be called from one thread at a time.
/// snapshot() may be called from any thread at any time, also during update(): it returns the last
/// complete map, published atomically at the end of each update. A snapshot never changes after
/// publication, so a planner holding it sees one consistent map however many updates follow.
namespace detail {
class EmbreeLeafCuller;
class FrameHealth;
struct PoseLog;
class SurfaceIndex;
struct UpdateScratch;
}

class Mapper {
 public:
  explicit Mapper(const MapperConfig& cfg = {});
  ~Mapper();
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  /// Integrates one multi-camera update (frame i of every camera). Throws InvalidInput naming the
  /// culprit (camera index and problem, or robot sphere) before changing anything if an input is unusable.
  /// robot_W: the robot's collision spheres at the frames' joint state (self-filter). Readings on the
  /// robot are not mapped, yet still count as surface readings for removal: the space in front of the
  /// robot is seen free, the space behind it is occluded, as for any object.
  UpdateStats update(std::span<const DepthFrame> frames, std::span<const RobotSphere> robot_W = {});

  /// Seeds or restores the map from training points (e.g. a loaded map file), then refits.
  void reset_points(const PointsRef& points_W);
  /// The same with surface normals (columns: unit towards the free side, or zero where unknown).
  void reset_points(const PointsRef& points_W, const PointsRef& normals_W);

  std::shared_ptr<const FieldSnapshot> snapshot() const { return field_.snapshot(); }
  const DistanceField& field() const { return field_; }
  const MapperConfig& config() const { return cfg_; }
  /// All training points (one column each), in id order.
  Eigen::Matrix3Xd training_points() const;
  /// Their normals in the same order (zero columns where unknown).
  Eigen::Matrix3Xd training_normals() const;
  /// The space the cameras have observed so far (see ObservedSnapshot); readable from any thread.
  std::shared_ptr<const ObservedSnapshot> observed() const { return observed_.snapshot(); }
  /// Restores the observed record (e.g. from a map file); a record-less snapshot restarts it empty.
  void reset_observed(std::shared_ptr<const ObservedSnapshot> s) { observed_.reset(std::move(s)); }

 private:
  MapperConfig cfg_;
  DistanceField field_;
  std::vector<std::uint8_t> observations_;  // per PointId: fusions so far (capped)
  std::vector<std::uint8_t> clear_votes_;   // per PointId: consecutive updates with removal evidence
  std::vector<std::uint8_t> since_surface_;  // per PointId: updates since it was last on or near a surface
  std::vector<std::uint8_t> since_sample_;   // per PointId: updates since a sample last matched it
  std::vector<detail::FrameHealth> health_;  // per camera index
  std::unique_ptr<detail::EmbreeLeafCuller> embree_;
  std::unique_ptr<detail::SurfaceIndex> index_;  // the point of each observed surface voxel
  std::unique_ptr<detail::UpdateScratch> scratch_;  // per-update buffers, kept for their capacity
  std::unique_ptr<detail::PoseLog> poses_;  // the cameras' recent poses (the no-return rule)
  unsigned updates_ = 0;  // updates so far: the phase of the back-projection's pixel lattice

  void grow_per_point(PointId id);
  ObservedSpace observed_{ObservedConfig::at_resolution(cfg_.field.resolution_m, cfg_.no_return_clear_range_m)};
};

}  // namespace idmp
