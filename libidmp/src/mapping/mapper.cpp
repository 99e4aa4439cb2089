#include "idmp/mapper.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "backproject.hpp"
#include "field/field_access.hpp"
#include "frustum.hpp"
#include "fusion.hpp"
#include "leaf_cull.hpp"
#include "removal.hpp"
#include "surface_index.hpp"

namespace idmp {
namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point& t0) {
  const auto t1 = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  t0 = t1;
  return ms;
}
// Snap: the point's space was seen empty, but only just (less than removal_immediate_gap_m in front of
// the current surface): real depth with pose drift and calibration error displaces static surfaces that
// much between views, so the point moves onto the current surface instead of being deleted.
enum class Action : std::uint8_t { Keep, Fuse, Snap, Remove };
}  // namespace

Mapper::Mapper(const MapperConfig& cfg)
    : cfg_((cfg.validate(), cfg)),
      field_(cfg.field),
      index_(std::make_unique<detail::SurfaceIndex>(cfg.field.resolution_m)) {}

void Mapper::grow_per_point(PointId id) {
  if (observations_.size() <= id) observations_.resize(2 * static_cast<std::size_t>(id) + 16, 0);
  if (clear_votes_.size() < observations_.size()) clear_votes_.resize(observations_.size(), 0);
}
Mapper::~Mapper() = default;

Eigen::Matrix3Xd Mapper::training_points() const {
  const auto ids = detail::FieldAccess::store(field_).ids();
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(ids.size()));
  for (std::size_t i = 0; i < ids.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = detail::FieldAccess::store(field_).position(ids[i]);
  return out;
}

Eigen::Matrix3Xd Mapper::training_normals() const {
  const auto ids = detail::FieldAccess::store(field_).ids();
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(ids.size()));
  for (std::size_t i = 0; i < ids.size(); ++i)
    out.col(static_cast<Eigen::Index>(i)) = detail::FieldAccess::store(field_).normal(ids[i]).cast<double>();
  return out;
}

void Mapper::reset_points(const PointsRef& points_W) {
  reset_points(points_W, Eigen::Matrix3Xd::Zero(3, points_W.cols()));
}

void Mapper::reset_points(const PointsRef& points_W, const PointsRef& normals_W) {
  require_finite(points_W, "reset_points points_W");
  if (normals_W.cols() != points_W.cols())
    throw InvalidInput("reset_points: " + std::to_string(points_W.cols()) + " points but " +
                       std::to_string(normals_W.cols()) + " normals");
  require_finite(normals_W, "reset_points normals_W");
  field_.remove(detail::FieldAccess::store(field_).ids());
  index_->clear();
  observations_.assign(observations_.size(), 0);
  const std::vector<PointId> ids = field_.insert(points_W, normals_W);
  auto normal_of = [this](PointId id) -> const Eigen::Vector3f& { return detail::FieldAccess::store(field_).normal(id); };
  for (std::size_t i = 0; i < ids.size(); ++i) {
    grow_per_point(ids[i]);
    observations_[ids[i]] = 0;
    clear_votes_[ids[i]] = 0;
    index_->claim(ids[i], points_W.col(static_cast<Eigen::Index>(i)), normals_W.col(static_cast<Eigen::Index>(i)),
                  normal_of);
  }
  field_.refit();
}

UpdateStats Mapper::update(std::span<const DepthFrame> frames, std::span<const RobotSphere> robot_W) {
  for (std::size_t c = 0; c < frames.size(); ++c)
    validate_frame(frames[c], ("camera " + std::to_string(c)).c_str());
  for (std::size_t s = 0; s < robot_W.size(); ++s)
    if (!robot_W[s].center_W.allFinite() || !(robot_W[s].radius_m >= 0.0) || !std::isfinite(robot_W[s].radius_m))
      throw InvalidInput("robot sphere " + std::to_string(s) + ": centre and radius must be finite, radius >= 0");
  UpdateStats st;
  const auto t_start = Clock::now();
  auto t0 = t_start;
  const double res = cfg_.field.resolution_m;

  // 1. Current points, downsampled to the training resolution.
  const detail::FramePoints fp = detail::backproject_downsample(
      frames, {res, cfg_.pixel_stride, cfg_.depth_edge_ratio, cfg_.depth_noise_m_per_m2, robot_W, cfg_.self_filter_margin_m});
  const Eigen::Matrix3Xd& P = fp.points_W;
  st.points_in = static_cast<std::size_t>(P.cols());
  st.ms_points = ms_since(t0);

  // 2. Frustum Field from the current points only.
  FieldConfig ff_cfg = cfg_.field;
  ff_cfg.truncation_tol = cfg_.frustum_truncation_tol;
  DistanceField frustum_field(ff_cfg);
  frustum_field.insert(P);
  frustum_field.refit();
  st.ms_frustum_field = ms_since(t0);

  // 3. Map points inside any frustum: leaf culling, then per point.
  const double far_pad = cfg_.visibility_margin_m;
  std::vector<detail::Frustum> frustums;
  for (const auto& f : frames) frustums.emplace_back(f, far_pad);
  std::vector<CellKey> leaves;
  if (cfg_.cull == CullMethod::Embree) {
    if (!embree_) embree_ = std::make_unique<detail::EmbreeLeafCuller>();
    leaves = embree_->cull(detail::FieldAccess::store(field_), frustums);
  } else {
    leaves = detail::cull_leaves_octree(detail::FieldAccess::store(field_), frustums);
  }
  const PointStore& store = detail::FieldAccess::store(field_);
  std::vector<PointId> cand;
  for (const auto& k : leaves)
    for (PointId id : store.leaf_points(k)) cand.push_back(id);
  std::vector<char> inside(cand.size(), 0);
  tbb::parallel_for(std::size_t(0), cand.size(), [&](std::size_t i) {
    for (const auto& f : frames)
      if (detail::in_view(f, store.position(cand[i]), far_pad)) inside[i] = 1;
  });
  std::vector<PointId> ids;
  for (std::size_t i = 0; i < cand.size(); ++i)
    if (inside[i]) ids.push_back(cand[i]);
  Eigen::Matrix3Xd X(3, static_cast<Eigen::Index>(ids.size()));
  for (std::size_t i = 0; i < ids.size(); ++i) X.col(static_cast<Eigen::Index>(i)) = store.position(ids[i]);
  st.ms_cull = ms_since(t0);

  // 4. One batch query of the Frustum Field at those map points.
  std::vector<double> d(ids.size()), g(3 * ids.size());
  frustum_field.query(X, {d, g, {}});
  st.ms_query = ms_since(t0);

  // 5. Fusion, visibility-checked removal, insertion.
  for (PointId id : ids) grow_per_point(id);
  if (health_.size() < frames.size()) health_.resize(frames.size());
  std::vector<char> no_return_ok(frames.size(), 0);
  for (std::size_t c = 0; c < frames.size(); ++c)
    no_return_ok[c] = cfg_.no_return_clear_range_m > 0.0 && health_[c].admit(detail::valid_share(frames[c]));
  observed_.integrate(frames, no_return_ok);  // observed space, under the same health guard
  const detail::RemovalParams rp{cfg_.visibility_margin_m, cfg_.depth_noise_m_per_m2, cfg_.removal_pose_tolerance_m,
                                 cfg_.removal_pose_tolerance_rad, cfg_.no_return_clear_range_m};
  std::vector<Action> act(ids.size(), Action::Keep);
  tbb::parallel_for(std::size_t(0), ids.size(), [&](std::size_t i) {
    const Eigen::Vector3d p = X.col(static_cast<Eigen::Index>(i));
    std::uint8_t& votes = clear_votes_[ids[i]];
    for (const RobotSphere& s : robot_W) {
      const double r = s.radius_m + cfg_.self_filter_margin_m;  // the zone whose readings are not mapped
      if ((p - s.center_W).squaredNorm() < r * r) {
        act[i] = Action::Remove;  // the robot occupies this space: the point is the robot itself
        return;
      }
    }
    if (d[i] <= cfg_.eta_fuse_m) {  // on a current surface
      act[i] = Action::Fuse;
      votes = 0;
      return;
    }
    // Removal needs positive evidence: the Frustum Field has no surface near the point, and a camera
    // saw its space empty (readings behind it, or no return at all) with no camera seeing it there.
    bool through = false, immediate = false, no_return = false;
    for (std::size_t c = 0; c < frames.size(); ++c) {
      const DepthFrame& f = frames[c];
      const double z = (p - f.T_W_C.translation()).norm();
      const double sigma3 = 3.0 * cfg_.depth_noise_m_per_m2 * z * z;
      if (!(d[i] > std::max(cfg_.eta_dyn_m, sigma3))) continue;  // within this camera's noise of a surface
      const detail::CameraEvidence e = detail::removal_evidence(f, p, rp, no_return_ok[c] != 0);
      if (e.kind == detail::Evidence::Supported) {
        through = immediate = no_return = false;
        break;
      }
      through = through || e.kind == detail::Evidence::SeenThrough;
      immediate = immediate || (e.kind == detail::Evidence::SeenThrough && e.gap_m >= cfg_.removal_immediate_gap_m);
      // A point a pose error away from a current surface may be its displaced edge: no-return
      // evidence only counts clear of that (seen-through evidence has its own neighbourhood test).
      const double pose_reach = cfg_.removal_pose_tolerance_m + z * cfg_.removal_pose_tolerance_rad;
      no_return = no_return || (e.kind == detail::Evidence::NoReturn && d[i] > cfg_.eta_dyn_m + pose_reach);
    }
    votes = no_return && !through ? static_cast<std::uint8_t>(std::min(votes + 1, 255)) : 0;
    if (immediate || (no_return && !through && votes >= cfg_.no_return_clear_frames)) act[i] = Action::Remove;
    else if (through) act[i] = d[i] <= cfg_.removal_immediate_gap_m ? Action::Snap : Action::Remove;
  });
  std::vector<PointId> removed, moved;
  std::vector<Eigen::Vector3d> moved_to;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (act[i] == Action::Remove) {
      removed.push_back(ids[i]);
    } else if (act[i] == Action::Fuse || act[i] == Action::Snap) {
      std::uint8_t& n = observations_[ids[i]];
      if (act[i] == Action::Snap) n = 0;
      const Eigen::Vector3d grad(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
      const Eigen::Vector3d step = d[i] / (1.0 + n) * grad;
      n = static_cast<std::uint8_t>(std::min<int>(n + 1, cfg_.fuse_max_observations));
      if (step.norm() >= cfg_.fuse_min_step_m) {
        moved.push_back(ids[i]);
        moved_to.push_back(X.col(static_cast<Eigen::Index>(i)) - step);
      }
    }
  }
  st.fused = moved.size();
  st.removed = removed.size();
  for (PointId id : removed) index_->release(id);
  field_.remove(removed);
  Eigen::Matrix3Xd M(3, static_cast<Eigen::Index>(moved.size()));
  for (std::size_t i = 0; i < moved.size(); ++i) M.col(static_cast<Eigen::Index>(i)) = moved_to[i];
  field_.move(moved, M);
  // A point fused out of its voxel takes the voxel it is in now if that has room, else keeps its own;
  // a snapped one always gives its old voxel up.
  auto normal_of = [&store](PointId id) -> const Eigen::Vector3f& { return store.normal(id); };
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (act[i] != Action::Fuse && act[i] != Action::Snap) continue;
    const PointId id = ids[i];
    const Eigen::Vector3d n = store.normal(id).cast<double>();
    if (act[i] == Action::Snap) index_->release(id);  // it left its surface: the voxel is free again
    index_->move(id, store.position(id), n, normal_of);
  }

  // Insertion: one point per observed surface voxel (and orientation), unless a point of a neighbouring
  // voxel already stands for the same surface.
  std::vector<Eigen::Vector3d> cams;
  for (const auto& f : frames) cams.push_back(f.T_W_C.translation());
  const std::vector<char> fresh = detail::novel_samples(
      fp, store, *index_, cams, {res, cfg_.eta_fuse_m, cfg_.insert_tangent_radius_m, cfg_.depth_noise_m_per_m2});
  std::vector<Eigen::Index> ins;
  for (Eigen::Index j = 0; j < P.cols(); ++j)
    if (fresh[static_cast<std::size_t>(j)]) ins.push_back(j);
  Eigen::Matrix3Xd I(3, static_cast<Eigen::Index>(ins.size())), N(3, static_cast<Eigen::Index>(ins.size()));
  for (std::size_t i = 0; i < ins.size(); ++i)
    I.col(static_cast<Eigen::Index>(i)) = P.col(ins[i]), N.col(static_cast<Eigen::Index>(i)) = fp.normals_W.col(ins[i]);
  const std::vector<PointId> new_ids = field_.insert(I, N);
  for (std::size_t i = 0; i < new_ids.size(); ++i) {
    const PointId id = new_ids[i];
    grow_per_point(id);
    observations_[id] = 0;
    clear_votes_[id] = 0;
    index_->claim(id, I.col(static_cast<Eigen::Index>(i)), N.col(static_cast<Eigen::Index>(i)), normal_of);
  }
  st.inserted = new_ids.size();
  st.ms_rules = ms_since(t0);

  // 6. Refit the dirty leaves; this also publishes the new snapshot atomically.
  const RefitStats rs = field_.refit();
  st.train_points = detail::FieldAccess::store(field_).size();
  st.ms_refit = ms_since(t0);
  st.ms_total = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  st.refit_leaves = rs.fitted_leaves;
  return st;
}

}  // namespace idmp
