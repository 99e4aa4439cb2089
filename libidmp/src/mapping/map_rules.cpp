#include "map_rules.hpp"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "field/field_access.hpp"
#include "fusion.hpp"
#include "removal.hpp"
#include "view_alignment.hpp"

namespace idmp::detail {
namespace {

// Snap: the point's space was seen empty, but only just (less than removal_immediate_gap_m in front of
// the current surface): real depth with pose drift and calibration error displaces static surfaces that
// much between views, so the point moves onto the current surface instead of being deleted.
enum class Action : std::uint8_t { Keep, Fuse, Snap, Remove };

// Seen-through evidence from a neighbourhood with holes in it (at most this share of valid readings) is
// weak: on real depth (Kinect-class) the holes sit at depth edges, dark and specular surfaces and
// grazing incidence, exactly where a static point is seen "through" under pose drift. Such evidence
// does not delete a point a few cm in front of the current surface at once; the point is snapped
// instead (perf/RESULTS.md section 21: 18% of the immediate false removals on 7-Scenes frames 0-249,
// none of the dynamic demo's removals).
constexpr double kFullNeighbourhoodShare = 0.9;

// The view's residual pose error (view_alignment.hpp) is trusted when it moves some point of the view by
// at least kMinShift times removal_pose_tolerance_m (below, it is estimation noise: a moving object or
// depth noise in an exactly posed view; using it there only flipped borderline evidence) and by at most
// kMaxShift times it (a tracker glitch of a few cm, not a lost track).
constexpr double kMinShift = 0.3, kMaxShift = 6.0;

// A camera is still between two updates when it moved by at most this share of the removal pose
// tolerances (1 mm, 0.05 deg at the defaults): the pose error then is the same in both views.
constexpr double kStillShare = 0.1;

// A camera is fixed for a point when it has been still (above) for at least this many updates and since
// the point was last on or near a surface: it sees the point under the same pose error as when it was
// mapped, so its removal neighbourhood needs no pose tolerance (the point's own pixels, not the ~8 px
// a pose error could move them by: beside a withdrawing arm that window held the arm itself, whose
// pixels read as support, an occluder or a mixed neighbourhood). The longer window keeps a hand-held
// camera pausing for an update or two out: on 7-Scenes 0-249 a still-only condition changed removals
// and coverage, this one does not (perf/RESULTS.md section 58: arm_workcell's last-frame near-path RMSE
// 1.178 -> 1.005 cm).
constexpr int kFixedUpdates = 8;

// Two rules for a fixed camera (above) and an object moving in front of it by about the noise band per
// update (arm_workcell's arm, ~2 cm): its trailing layer stood between the object's old and new surface
// for up to three updates (perf/RESULTS.md section 63).
// - A point within the camera's noise of a current surface (eta_fuse_m < d <= max(eta_dyn_m, 3 sigma))
//   whose own pixels see its space empty (seen through, or no return) and that no camera sees there is
//   snapped onto that surface: it moves by less than the noise band and is never deleted, so a static
//   point misjudged this way stays where the surface is. (Static points have their own pixels' reading
//   within the noise of them: supported.)
// - A fixed camera's no-return evidence at a point whose nearest current surface is within
//   removal_immediate_gap_m and lies along the point's own normal (|n . grad| >= kAlongNormalCos) shows a
//   surface that moved away from where the point is, not a surface that stopped returning: a dark or
//   specular patch dropping out leaves its neighbours beside it in its own plane (the nearest current
//   surface lies across the normal), and a whole object dropping out leaves no surface near. Such
//   evidence does not take the extra "straight from surface" update (below); it still needs
//   no_return_clear_frames updates in a row.
constexpr double kAlongNormalCos = 0.5;

// A fixed camera's depth noise reaches the voxels beside a surface along its normal now and then (at
// 2 cm and 1.5-2.5 m, a 2.5-3 sigma reading every few dozen updates per voxel), and each such voxel got
// a point that nothing removed: the camera's readings lie within its noise of the point (supported) or
// just in front of it (occluded). Over a static scene the map grew with the frame count and filled with
// points off the surface (RESULTS sections 16, 34, 83). A point off a current surface by more than
// eta_fuse_m and at most the camera's noise band plus a voxel, with a reading of that surface around
// its own pixel, that no sample has matched (in its voxel, or as the stand-in along a far sample's ray)
// for more than kTailUpdates updates is such a tail and is deleted: the surface beside it keeps its
// own, sampled points, so the field moves by less than the band plus a voxel. Where 3 sigma of noise
// stays within a voxel a real surface voxel in view is sampled every update or two (the pixel lattice's
// phase). Farther, noise scatters one surface over several voxels along the ray, each sampled only now
// and then: kFarTailUpdates there (with 8, a floor at 3 m lost 3% of its points to churn in 30
// updates). The price: a fixed camera also forgets a surface hidden that close behind a parallel one (a
// wall 3 cm behind a board placed in front of it, at 2 cm), which the board's points then stand for.
constexpr int kTailUpdates = 8, kFarTailUpdates = 32;


// A moving camera that sees a point's space through, with a current surface within this many pose
// reaches (removal_pose_tolerance_m + z * removal_pose_tolerance_rad) of the point, may be seeing a static
// surface displaced by its pose and depth error. When the point is settled (fused in at least
// kSettledFusions updates) or the view's residual pose error is measured (a trusted view correction),
// that evidence does not count: the point is neither snapped nor removed. Snapping it gave its voxel up
// for good (on 7-Scenes 0-249 at 2 cm, 6.0% of the union voxels; perf/RESULTS.md sections 52, 55).
// A fresh point of an exactly posed view is still snapped: in simulation those are noise tails.
// When the view's residual pose error is measured (a trusted view correction: the tracker is off by a
// few mm to a few cm), the reach is kTrustedPoseReaches: on 7-Scenes 0-249 at 2 cm, 55% of the union
// voxels still snapped away were settled points seen through beyond two reaches, and a measured pose
// error says the view, not the surface, moved (coverage 94.3% -> 95.5%; perf/RESULTS.md section 69).
// Not without it: an object nudged by 2-3 reaches in front of an exactly posed moving camera then kept
// its old surface (a simulated box pushed 3 cm: ghosts > 5 cm 8 -> 28).
constexpr double kDisplacedPoseReaches = 2.0, kTrustedPoseReaches = 3.0;
constexpr int kSettledFusions = 2;

std::vector<ViewCorrection> view_corrections(const MapperConfig& cfg, std::span<const DepthFrame> frames,
                                             const ViewPoints& view) {
  // Map points within the immediate gap of a current surface take part; residuals are weighed on the
  // scale of the fusion band.
  std::vector<ViewCorrection> corr = estimate_view_corrections(
      frames, view, {cfg.removal_immediate_gap_m, cfg.eta_fuse_m, kMaxShift * cfg.removal_pose_tolerance_m, 200});
  for (ViewCorrection& c : corr)
    if (c.valid && c.max_shift_m < kMinShift * cfg.removal_pose_tolerance_m) c = ViewCorrection{};
  return corr;
}

// Evidence of camera c at the point, allowing for the view's rigid residual pose error: seen-through or
// no-return evidence counts only if it holds at the point and where the residual motion puts it too
// (perf/RESULTS.md section 35: on 7-Scenes frame 122, misregistered by 36 mm / 1.4 deg, this keeps 1,200
// points the plain rule deleted). near_surface: the corrected point lies within the noise of a surface.
CameraEvidence evidence_allowing_for_pose(const DepthFrame& f, const Eigen::Vector3d& p, const RemovalParams& rp,
                                          bool no_return_ok, const ViewCorrection& corr, double d, const Eigen::Vector3d& g,
                                          double near_m, bool& near_surface) {
  CameraEvidence e = removal_evidence(f, p, rp, no_return_ok);
  near_surface = false;
  if (!corr.valid || (e.kind != Evidence::SeenThrough && e.kind != Evidence::NoReturn)) return e;
  const Eigen::Vector3d s = corr.shift(p);
  if (!(std::abs(d + g.dot(s)) > near_m)) {  // the Frustum Field distance where the correction puts it (linear)
    near_surface = true;
    return {};
  }
  const CameraEvidence e2 = removal_evidence(f, p + s, rp, no_return_ok);
  if (e2.kind != e.kind) return e2.kind == Evidence::Supported ? e2 : CameraEvidence{};
  e.gap_m = std::min(e.gap_m, e2.gap_m);
  e.valid_share = std::min(e.valid_share, e2.valid_share);
  e.far = e.far || e2.far;
  return e;
}

// What happens to each map point in view. Updates the no-return votes and the since-surface counters of
// the points it judges.
std::vector<Action> decide_actions(const MapperConfig& cfg, std::span<const DepthFrame> frames,
                                   std::span<const RobotSphere> robot_W, const std::vector<char>& no_return_ok,
                                   const ViewPoints& view, PointCounters pc, const PoseLog& poses, const PointStore& store) {
  const std::vector<ViewCorrection> corr = view_corrections(cfg, frames, view);
  const detail::RemovalParams rp{cfg.visibility_margin_m, cfg.depth_noise_m_per_m2, cfg.removal_pose_tolerance_m,
                                 cfg.removal_pose_tolerance_rad, cfg.no_return_clear_range_m,
                                 cfg.no_return_still_range_m};
  detail::RemovalParams rp_fixed = rp;  // a fixed camera's view: the same pose error as when mapped
  rp_fixed.pose_tol_m = rp_fixed.pose_tol_rad = 0.0;
  // fixed_since[c][a]: camera c has not moved (kStillShare) between a updates back and now; looked up
  // once per camera here rather than per point.
  std::vector<std::vector<char>> fixed_since(frames.size(), std::vector<char>(kSinceSurfaceUnknown + 1, 0));
  for (std::size_t c = 0; c < frames.size(); ++c)
    for (int a = kFixedUpdates; a <= kSinceSurfaceUnknown; ++a)
      fixed_since[c][static_cast<std::size_t>(a)] =
          !poses.moved(c, a, kStillShare * cfg.removal_pose_tolerance_m, kStillShare * cfg.removal_pose_tolerance_rad);
  const std::vector<PointId>& ids = view.ids;
  const std::vector<double>& d = view.d_m;
  std::vector<Action> act(ids.size(), Action::Keep);
  tbb::parallel_for(std::size_t(0), ids.size(), [&](std::size_t i) {
    const Eigen::Vector3d p = view.points_W.col(static_cast<Eigen::Index>(i));
    std::uint8_t& votes = pc.clear_votes[ids[i]];
    std::uint8_t& since = pc.since_surface[ids[i]];
    const std::uint8_t since_before = since;  // updates since it was last on or near a current surface
    for (const RobotSphere& s : robot_W) {
      const double r = s.radius_m + cfg.self_filter_margin_m;  // the zone whose readings are not mapped
      if ((p - s.center_W).squaredNorm() < r * r) {
        act[i] = Action::Remove;  // the robot occupies this space: the point is the robot itself
        return;
      }
    }
    if (d[i] <= cfg.eta_fuse_m) {  // on a current surface
      act[i] = Action::Fuse;
      votes = 0;
      since = 0;
      return;
    }
    // Removal needs positive evidence: the Frustum Field has no surface near the point, and a camera
    // saw its space empty (readings behind it, or no return at all) with no camera seeing it there.
    const bool through_before = ClearVotes::through_before(votes);
    bool moved_off = false, near_empty = false, near_seen = false;  // the two fixed-camera rules above
    bool tail = false;  // a fixed camera's noise tail of the surface in front of or behind it (above)
    bool through = false, held = false, immediate = false, no_return = false;
    int extra = cfg.no_return_moving_frames;  // the fewest more no-return updates a camera with evidence needs
    for (std::size_t c = 0; c < frames.size(); ++c) {
      const DepthFrame& f = frames[c];
      const double z = (p - f.T_W_C.translation()).norm();
      const double sigma3 = 3.0 * cfg.depth_noise_m_per_m2 * z * z;
      const bool fixed = fixed_since[c][std::max<int>(since_before, kFixedUpdates)] != 0;
      const double band = std::max(cfg.eta_dyn_m, sigma3);
      const int unsampled = sigma3 <= cfg.field.resolution_m ? kTailUpdates : kFarTailUpdates;
      if (fixed && !tail && pc.since_sample[ids[i]] > unsampled &&
          d[i] > cfg.eta_fuse_m && d[i] <= band + cfg.field.resolution_m) {
        detail::RemovalParams rp_tail = rp_fixed;  // a reading of the surface beside it supports it
        rp_tail.visibility_margin_m = band + cfg.field.resolution_m;
        tail = removal_evidence(f, p, rp_tail, false).kind == Evidence::Supported;
      }
      if (!(d[i] > band)) {  // within this camera's noise of a surface
        since = 0;
        if (fixed && d[i] > cfg.eta_fuse_m) {
          const Evidence k = removal_evidence(f, p, rp_fixed, no_return_ok[c] != 0).kind;
          near_seen = near_seen || k == Evidence::Supported;
          near_empty = near_empty || k == Evidence::SeenThrough || k == Evidence::NoReturn;
        }
        continue;
      }
      bool near_surface = false;
      const Eigen::Vector3d g(view.grad[3 * i], view.grad[3 * i + 1], view.grad[3 * i + 2]);
      const detail::CameraEvidence e = evidence_allowing_for_pose(f, p, fixed ? rp_fixed : rp, no_return_ok[c] != 0, corr[c],
                                                                  d[i], g, std::max(cfg.eta_dyn_m, sigma3), near_surface);
      if (near_surface) {  // within this camera's noise of a surface once its residual pose error is allowed for
        since = 0;
        continue;
      }
      if (e.kind == detail::Evidence::Supported) {
        through = held = immediate = no_return = false;
        near_seen = true;
        since = 0;
        break;
      }
      const double tol_m = cfg.removal_pose_tolerance_m, tol_rad = cfg.removal_pose_tolerance_rad;
      auto still_c = [&] { return !poses.moved(c, since_before, kStillShare * tol_m, kStillShare * tol_rad); };
      const double reaches = corr[c].valid ? kTrustedPoseReaches : kDisplacedPoseReaches;
      if (e.kind == detail::Evidence::SeenThrough && d[i] <= reaches * (tol_m + z * tol_rad) &&
          (pc.observations[ids[i]] >= kSettledFusions || corr[c].valid) && !still_c())
        continue;  // possibly the point's own surface, displaced by the pose error (above)
      if (e.kind == detail::Evidence::SeenThrough) {
        // A camera that moved since the point was last on or near a surface sees it under another pose
        // error than then: one view seen through is no proof (a single update of it made 70% of the
        // 7-Scenes false removals, RESULTS section 51). It counts after seen-through evidence in the update
        // before (no-return evidence before does not count); until then the point is only snapped (near a
        // surface) or kept.
        if (!through_before && !still_c()) {
          held = true;
          continue;
        }
        through = true;
        // Deleted at once: every reading around the point lies far behind it, and the neighbourhood is
        // complete, or the current surface itself is far (below).
        immediate = immediate || (e.gap_m >= cfg.removal_immediate_gap_m && e.valid_share > kFullNeighbourhoodShare);
        continue;
      }
      if (e.kind != detail::Evidence::NoReturn) continue;
      // A point a pose error away from a current surface may be its displaced edge: no-return
      // evidence only counts clear of that (seen-through evidence has its own neighbourhood test).
      // Unless the camera has not moved since the point was last on or near a surface: the pose error is
      // the same in both views then (a fixed camera watching an arm withdraw: RESULTS section 49).
      const bool still = still_c();
      // Beyond no_return_clear_range_m only a camera that has not moved since the point's last surface
      // counts: a moving camera's far no-return pixels are mostly static surfaces dropping out with the
      // viewpoint (7-Scenes false removal 0.8% -> 2.5% at 2 cm with a 3.5 m range for every camera),
      // a fixed camera's are what used to return there (an arm withdrawn into open space).
      if (e.far && !still) continue;
      const double pose_reach = still ? 0.0 : tol_m + z * tol_rad;
      if (!(d[i] > cfg.eta_dyn_m + pose_reach)) continue;
      no_return = true;
      if (fixed && d[i] <= cfg.removal_immediate_gap_m) {
        const Eigen::Vector3d n = store.normal(ids[i]).cast<double>();  // zero when unknown: no waiver
        moved_off = moved_off || (n.squaredNorm() > 0.25 && std::abs(n.dot(g)) >= kAlongNormalCos * n.norm() * g.norm());
      }
      // A moving camera sees a static dark, specular or edge patch drop out from some viewpoints only, open
      // space from all: one more update per pose reach it moved since the point's last surface (at most
      // no_return_moving_frames), so a slowly moving camera pays little (RESULTS sections 49, 51).
      const double moved = still ? 0.0 : poses.motion_in_pose_reach(c, since_before, z, tol_m, tol_rad);
      extra = std::min(extra, static_cast<int>(std::min<double>(cfg.no_return_moving_frames, std::floor(moved))));
    }
    const bool seen_through = through || held;
    votes = ClearVotes::next(votes, seen_through, no_return);
    const int streak = ClearVotes::streak(votes);
    // A surface that returned until the update before its no-return streak began (dark, specular or
    // edge pixels dropping out) needs one more update of evidence than a point whose surface had
    // already left it: on 7-Scenes 44% of the no-return false removals went straight from surface to
    // two no-return updates; in arm_workcell almost no cleared arm point did (section 21).
    const bool straight_from_surface = since_before <= streak && !moved_off;  // no update between the surface and the streak
    const int needed = std::min(cfg.no_return_clear_frames + (straight_from_surface ? 1 : 0) + extra,
                                static_cast<int>(ClearVotes::kStreakMax));
    // No-return evidence now after the space was seen through in the update before: two updates in a row
    // saw it empty (an object moving off into open space, seen through and then against nothing).
    const bool confirmed = through_before && no_return;
    if (immediate || (no_return && !seen_through && (streak >= needed || confirmed))) act[i] = Action::Remove;
    else if (seen_through)
      act[i] = d[i] <= cfg.removal_immediate_gap_m ? Action::Snap : (through ? Action::Remove : Action::Keep);
    else if (near_empty && !near_seen)
      act[i] = Action::Snap;  // a fixed camera sees it trail a surface within the noise band (above)
    else if (tail && !no_return)
      act[i] = Action::Remove;  // a fixed camera's noise tail (above)
  });
  return act;
}

// Removes the points judged Remove and moves snapped ones onto the current surface. Returns the
// snapped (moved) count in .fused and the removed count in .removed.
RuleCounts fuse_and_remove(const MapperConfig& cfg, const ViewPoints& view, const std::vector<Action>& act,
                           MapState& map) {
  const std::vector<PointId>& ids = view.ids;
  const std::vector<double>& d = view.d_m;
  const std::vector<double>& g = view.grad;
  std::vector<PointId> removed, moved;
  std::vector<Eigen::Vector3d> moved_to;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (act[i] == Action::Remove) {
      removed.push_back(ids[i]);
    } else if (act[i] == Action::Snap) {
      // Onto the current surface along the Frustum Field's gradient; the sample fusion below refines it.
      map.pc.observations[ids[i]] = 1;
      const Eigen::Vector3d p = view.points_W.col(static_cast<Eigen::Index>(i));
      if (const auto to = snap_target(p, d[i], Eigen::Vector3d(g[3 * i], g[3 * i + 1], g[3 * i + 2]), cfg.fuse_min_step_m)) {
        moved.push_back(ids[i]);
        moved_to.push_back(*to);
      }
    }
  }
  for (PointId id : removed) map.index.release(id);
  map.field.remove(removed);
  Eigen::Matrix3Xd M(3, static_cast<Eigen::Index>(moved.size()));
  for (std::size_t i = 0; i < moved.size(); ++i) M.col(static_cast<Eigen::Index>(i)) = moved_to[i];
  map.field.move(moved, M);
  // A point fused out of its voxel takes the voxel it is in now if that has room, else keeps its own;
  // a snapped one always gives its old voxel up.
  const PointStore& store = FieldAccess::store(map.field);
  auto normal_of = [&store](PointId id) -> const Eigen::Vector3f& { return store.normal(id); };
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (act[i] != Action::Snap) continue;
    const PointId id = ids[i];
    map.index.release(id);  // it left its surface: the voxel is free again
    map.index.move(id, store.position(id), store.normal(id).cast<double>(), normal_of);
  }
  RuleCounts counts;
  counts.fused = moved.size();
  counts.removed = removed.size();
  return counts;
}

// Fusion: the samples of a point's own voxel pull it towards them, a running mean over the updates that
// saw the point (capped at fuse_max_observations, so a slowly drifting surface is still followed). The
// mean of a voxel's per-frame centroids is the voxel union's centroid, and it stays inside the voxel, so
// every observed surface voxel keeps its point (docs/method.md, fusion). Fusing towards the Frustum
// Field's zero level instead pulled points off noise-free surfaces: the GP distance of sparse samples is
// not zero between them. Returns the moved count.
std::size_t fuse_samples(const MapperConfig& cfg, const FramePoints& samples,
                         const std::vector<SampleMatch>& matches, MapState& map) {
  const PointStore& store = FieldAccess::store(map.field);
  auto normal_of = [&store](PointId id) -> const Eigen::Vector3f& { return store.normal(id); };
  // Each pull (a sample towards its point) as one key, point id high and sample index low: sorted, a
  // point's pulls come together in sample order, as a stable sort of (point, displacement) pairs by
  // point gave, with 8 bytes per pull to move instead of 32 (RESULTS section 53).
  std::vector<std::uint64_t> pulls;
  pulls.reserve(matches.size());
  for (std::size_t j = 0; j < matches.size(); ++j) {
    const SampleMatch& m = matches[j];
    if (m.id != SurfaceIndex::kNone) map.pc.since_sample[m.id] = 0;  // it stands for a sample: no noise tail
    // A far-range sample represented by a point of another voxel (the noise match along the ray) does
    // not pull it: pulls across voxels moved 1.6% of the observed surface voxels' points out of them on
    // 7-Scenes (perf/RESULTS.md section 30). That voxel's own samples average the noise.
    if (m.id != SurfaceIndex::kNone && m.same_voxel) pulls.push_back(std::uint64_t{m.id} << 32 | j);
  }
  std::sort(pulls.begin(), pulls.end());
  // Deterministic: per point, the mean of its pulls in sample order.
  std::vector<PointId> moved;
  std::vector<Eigen::Vector3d> moved_to;
  for (std::size_t a = 0; a < pulls.size();) {
    const auto id = static_cast<PointId>(pulls[a] >> 32);
    const Eigen::Vector3d p = store.position(id);
    std::size_t b = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (; b < pulls.size() && static_cast<PointId>(pulls[b] >> 32) == id; ++b) {
      const Eigen::Vector3d delta = samples.points_W.col(static_cast<Eigen::Index>(pulls[b] & 0xffffffffu)) - p;
      sum += delta;
    }
    std::uint8_t& n = map.pc.observations[id];
    const Eigen::Vector3d step = sum / (static_cast<double>(b - a) * (1.0 + n));
    n = static_cast<std::uint8_t>(std::min<int>(n + 1, cfg.fuse_max_observations));
    if (step.norm() >= cfg.fuse_min_step_m) moved.push_back(id), moved_to.push_back(p + step);
    a = b;
  }
  Eigen::Matrix3Xd M(3, static_cast<Eigen::Index>(moved.size()));
  for (std::size_t i = 0; i < moved.size(); ++i) M.col(static_cast<Eigen::Index>(i)) = moved_to[i];
  map.field.move(moved, M);
  for (PointId id : moved) map.index.move(id, store.position(id), store.normal(id).cast<double>(), normal_of);
  return moved.size();
}

// Which samples are novel, and the map point each other sample stands for (matches).
std::vector<char> match_samples(const MapperConfig& cfg, std::span<const DepthFrame> frames, const FramePoints& samples,
                                MapState& map, std::vector<SampleMatch>& matches) {
  std::vector<Eigen::Vector3d> cams;
  std::vector<char> fixed;  // still for kFixedUpdates updates: its noise tails wait (fusion.hpp TailDeferrals)
  for (std::size_t c = 0; c < frames.size(); ++c) {
    cams.push_back(frames[c].T_W_C.translation());
    fixed.push_back(!map.poses.moved(c, kFixedUpdates, kStillShare * cfg.removal_pose_tolerance_m,
                                     kStillShare * cfg.removal_pose_tolerance_rad));
  }
  return detail::novel_samples(samples, FieldAccess::store(map.field), map.index, cams,
                               {cfg.field.resolution_m, cfg.eta_fuse_m, cfg.insert_tangent_radius_m,
                                cfg.depth_noise_m_per_m2, fixed, cfg.eta_dyn_m},
                               &matches, &map.tails);
}

// Insertion: one point per observed surface voxel (and orientation); at far range (3 sigma of noise
// beyond a voxel) unless a point of another voxel on the sample's ray stands for the same surface
// (fresh: match_samples). Returns how many points it inserted.
std::size_t insert_novel(const FramePoints& samples, const std::vector<char>& fresh, MapState& map) {
  const PointStore& store = FieldAccess::store(map.field);
  const Eigen::Matrix3Xd& P = samples.points_W;
  std::vector<Eigen::Index> ins;
  for (Eigen::Index j = 0; j < P.cols(); ++j)
    if (fresh[static_cast<std::size_t>(j)]) ins.push_back(j);
  Eigen::Matrix3Xd I(3, static_cast<Eigen::Index>(ins.size())), N(3, static_cast<Eigen::Index>(ins.size()));
  // The new points' normals: the neighbourhood fits, made here for them only when made on demand.
  tbb::parallel_for(std::size_t(0), ins.size(), [&](std::size_t i) {
    I.col(static_cast<Eigen::Index>(i)) = P.col(ins[i]), N.col(static_cast<Eigen::Index>(i)) = samples.normal(ins[i]);
  });
  const std::vector<PointId> new_ids = map.field.insert(I, N);
  auto normal_of = [&store](PointId id) -> const Eigen::Vector3f& { return store.normal(id); };
  for (std::size_t i = 0; i < new_ids.size(); ++i) {
    const PointId id = new_ids[i];
    grow_per_point(map.pc, id);
    map.pc.observations[id] = 0;
    map.pc.clear_votes[id] = 0;
    map.pc.since_surface[id] = 0;
    map.pc.since_sample[id] = 0;
    map.index.claim(id, I.col(static_cast<Eigen::Index>(i)), N.col(static_cast<Eigen::Index>(i)), normal_of);
  }
  return new_ids.size();
}

}  // namespace

void grow_per_point(PointCounters pc, PointId id) {
  // 1/8 spare, not 2x: resize writes (touches) every spare byte of the four arrays.
  if (pc.observations.size() <= id) pc.observations.resize(static_cast<std::size_t>(id) + id / 8 + 16, 0);
  if (pc.clear_votes.size() < pc.observations.size()) pc.clear_votes.resize(pc.observations.size(), 0);
  if (pc.since_surface.size() < pc.observations.size())
    pc.since_surface.resize(pc.observations.size(), kSinceSurfaceUnknown);
  if (pc.since_sample.size() < pc.observations.size()) pc.since_sample.resize(pc.observations.size(), 0);
}

RuleCounts apply_map_rules(const MapperConfig& cfg, std::span<const DepthFrame> frames,
                           std::span<const RobotSphere> robot_W, const std::vector<char>& no_return_ok,
                           const FramePoints& samples, const ViewPoints& view, MapState& map,
                           const std::function<void()>& beside) {
  for (PointId id : view.ids) grow_per_point(map.pc, id);
  // Every point ages by one update; decide_actions resets the ones on or near a current surface.
  for (std::uint8_t& s : map.pc.since_surface) s = static_cast<std::uint8_t>(s + (s < kSinceSurfaceUnknown));
  for (std::uint8_t& s : map.pc.since_sample) s = static_cast<std::uint8_t>(s + (s < 255));
  map.poses.record(frames);
  const std::vector<Action> act = decide_actions(cfg, frames, robot_W, no_return_ok, view, map.pc, map.poses, FieldAccess::store(map.field));
  RuleCounts counts = fuse_and_remove(cfg, view, act, map);
  std::vector<SampleMatch> matches;
  const std::vector<char> fresh = match_samples(cfg, frames, samples, map, matches);
  // The sample fusion and the insertion are serial (store and index bookkeeping, ~2.5 ms at 2 cm): the
  // caller's independent work runs beside them, so that the parallel loops above (the actions and the
  // sample matches) had both threads (RESULTS section 53).
  std::size_t fused = 0;
  auto tail = [&] {
    fused = fuse_samples(cfg, samples, matches, map);
    counts.inserted = insert_novel(samples, fresh, map);
  };
  if (beside) tbb::parallel_invoke(beside, tail);
  else tail();
  counts.fused += fused;
  return counts;
}

std::optional<Eigen::Vector3d> snap_target(const Eigen::Vector3d& p_W, double d_m, const Eigen::Vector3d& grad,
                                           double min_step_m) {
  // A distance's gradient has unit length. Where the Frustum Field's positive and negative weights nearly
  // cancel it does not (7-Scenes under pose error: |g| 9.9 and 32 at d = 6-7 cm flung two points 0.6 and
  // 2.3 m into free space, perf/RESULTS.md section 75); the direction is no better there. In range the
  // step is the plain d grad: normalising it changed the simulated scenes' snaps for no measured gain.
  constexpr double kGradMin = 0.5, kGradMax = 2.0;
  const double gn = grad.norm();
  if (!(gn >= kGradMin && gn <= kGradMax) || !(std::abs(d_m) * gn >= min_step_m)) return std::nullopt;
  return Eigen::Vector3d(p_W - d_m * grad);
}

}  // namespace idmp::detail
