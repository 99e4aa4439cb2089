#include "idmp/mapper.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <chrono>
#include <cmath>
#include <string>

#include "backproject.hpp"
#include "coverage_fill.hpp"
#include "field/field_access.hpp"
#include "frustum.hpp"
#include "leaf_cull.hpp"
#include "map_rules.hpp"
#include "removal.hpp"
#include "surface_index.hpp"

namespace idmp {
namespace detail {
// Per-update buffers the mapper keeps from update to update: their capacity is reused, so the
// allocator sees no fresh blocks of these sizes every frame (each one left a hole in the heap between
// the map's long-lived blocks; RESULTS section 24).
struct UpdateScratch {
  std::vector<PointId> cand;
  std::vector<char> inside;
  ViewPoints view;
  std::vector<std::uint32_t> view_order;  // the query's visiting order of view.points_W (Morton)
  NormalHood hood;  // the samples' neighbourhood fits, made on demand (backproject.hpp FramePoints::normal)
  TailDeferrals tails;  // the fixed cameras' noise tails the last update deferred (fusion.hpp)
};
}  // namespace detail

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point& t0) {
  const auto t1 = Clock::now();
  const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  t0 = t1;
  return ms;
}

// The stages of Mapper::update, in order (each is timed into UpdateStats by update()).

// 0. Every input is checked before anything changes.
void validate_inputs(std::span<const DepthFrame> frames, std::span<const RobotSphere> robot_W) {
  for (std::size_t c = 0; c < frames.size(); ++c)
    validate_frame(frames[c], ("camera " + std::to_string(c)).c_str());
  for (std::size_t s = 0; s < robot_W.size(); ++s)
    if (!robot_W[s].center_W.allFinite() || !(robot_W[s].radius_m >= 0.0) || !std::isfinite(robot_W[s].radius_m))
      throw InvalidInput("robot sphere " + std::to_string(s) + ": centre and radius must be finite, radius >= 0");
}

// 1. Current points, downsampled to the training resolution (readings on the robot dropped).
// At a pixel stride above 1 the kept pixel of each block moves every update (phase), and the voxels the
// lattice missed get a sample from the pixels it skipped (coverage_fill.hpp): every observed surface
// voxel is sampled, as at stride 1.
// lattice_samples receives how many samples (the first ones) the lattice took: only those go into the
// Frustum Field, so its cost and the removal evidence it gives stay those of the lattice; the fill's
// samples (edges, thin parts, sparse noise layers) serve insertion and fusion (perf/RESULTS.md section 62:
// the same 7-Scenes accuracy either way).
detail::FramePoints current_points(const MapperConfig& cfg, std::span<const DepthFrame> frames,
                                   std::span<const RobotSphere> robot_W, unsigned phase, Eigen::Index& lattice_samples,
                                   detail::NormalHood& hood) {
  const detail::BackprojectParams bp{cfg.field.resolution_m, cfg.pixel_stride, cfg.depth_edge_ratio,
                                     cfg.depth_noise_m_per_m2, robot_W, cfg.self_filter_margin_m, phase,
                                     cfg.depth_mixed_sigmas};
  detail::FramePoints samples = detail::backproject_downsample(frames, bp, &hood);
  detail::release_backproject_tables();  // idle until the next update: the rest of it reuses them (RESULTS 85)
  lattice_samples = samples.points_W.cols();
  if (cfg.fill_stride_gaps) detail::add_unsampled_voxels(frames, bp, samples);
  return samples;
}

// 2. The Frustum Field: a field of the current points only. Its snapshot index takes its arrays from
// the map's recycler, so the per-frame index does not leave a hole in the heap every frame.
std::unique_ptr<DistanceField> frustum_field(const MapperConfig& cfg, const PointsRef& points_W,
                                             const DistanceField& map) {
  FieldConfig ff_cfg = cfg.field;
  ff_cfg.truncation_tol = cfg.frustum_truncation_tol;
  ff_cfg.refit_move_tol_m = 0.0;  // it never moves a point: no fitted positions to keep
  auto ff = std::make_unique<DistanceField>(ff_cfg);
  detail::FieldAccess::share_memory(*ff, detail::FieldAccess::memory(map));
  detail::FieldAccess::uncap(*ff);  // the removal rules read its raw log-GP distance
  ff->insert(points_W);
  ff->refit();
  return ff;
}

// 3. Map points inside any frustum: leaf culling, then per point. Fills ids and points_W of view.
void cull_to_view(const MapperConfig& cfg, const PointStore& store, std::span<const DepthFrame> frames,
                  std::unique_ptr<detail::EmbreeLeafCuller>& embree, detail::UpdateScratch& scratch) {
  const double far_pad = cfg.visibility_margin_m;
  std::vector<detail::Frustum> frustums;
  for (const auto& f : frames) frustums.emplace_back(f, far_pad);
  std::vector<CellKey> leaves;
  if (cfg.cull == CullMethod::Embree) {
    if (!embree) embree = std::make_unique<detail::EmbreeLeafCuller>();
    leaves = embree->cull(store, frustums);
  } else {
    leaves = detail::cull_leaves_octree(store, frustums);
  }
  std::vector<PointId>& cand = scratch.cand;
  cand.clear();
  for (const auto& k : leaves)
    for (PointId id : store.leaf_points(k)) cand.push_back(id);
  std::vector<detail::ViewTest> views;  // in_view with each frame's inverse pose computed once
  for (const auto& f : frames) views.emplace_back(f, far_pad);
  std::vector<char>& inside = scratch.inside;
  inside.assign(cand.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cand.size(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    std::size_t i = r.begin();
    for (; i + 1 < r.end(); i += 2) {  // two points per test (ViewTest::contains2: the same answers)
      int in = 0;
      for (const auto& v : views) in |= v.contains2(store.position(cand[i]), store.position(cand[i + 1]));
      inside[i] = static_cast<char>(in & 1), inside[i + 1] = static_cast<char>(in >> 1);
    }
    for (; i < r.end(); ++i)
      for (const auto& v : views)
        if (v.contains(store.position(cand[i]))) {
          inside[i] = 1;
          break;
        }
  });
  detail::ViewPoints& view = scratch.view;
  view.ids.clear();
  for (std::size_t i = 0; i < cand.size(); ++i)
    if (inside[i]) view.ids.push_back(cand[i]);
  view.points_W.resize(3, static_cast<Eigen::Index>(view.ids.size()));
  for (std::size_t i = 0; i < view.ids.size(); ++i)
    view.points_W.col(static_cast<Eigen::Index>(i)) = store.position(view.ids[i]);
  // The query's Morton sort is serial: done here, it runs beside the Frustum Field fit (update()).
  scratch.view_order = FieldSnapshot::coherent_order(view.points_W);
}

// 4. One batch query of the Frustum Field at the map points in view, in the order the cull computed
// (the same answers as any order). Fills d_m and grad.
void query_view(const DistanceField& ff, detail::ViewPoints& view, const std::vector<std::uint32_t>& order) {
  view.d_m.resize(view.ids.size());
  view.grad.resize(3 * view.ids.size());
  ff.snapshot()->query(view.points_W, {view.d_m, view.grad, {}}, order);
}

// 5. The map rules (fusion, visibility-checked removal, insertion; map_rules.cpp), and the observed
// space. Both use the no-return rule only for cameras whose share of valid pixels has not collapsed
// (covered, blinded, unplugged) against their recent frames.
// The Frustum Field (ff) is done by now: it is destroyed beside the rules (its ~1k leaves and maps
// took ~0.5 ms serially), before the refit allocates its own.
detail::RuleCounts apply_rules(const MapperConfig& cfg, std::span<const DepthFrame> frames,
                               std::span<const RobotSphere> robot_W, const detail::FramePoints& samples,
                               const detail::ViewPoints& view, std::vector<detail::FrameHealth>& health,
                               ObservedSpace& observed, detail::MapState map, std::unique_ptr<DistanceField>& ff) {
  if (health.size() < frames.size()) health.resize(frames.size());
  std::vector<char> no_return_ok(frames.size(), 0);
  for (std::size_t c = 0; c < frames.size(); ++c)
    no_return_ok[c] = cfg.no_return_clear_range_m > 0.0 && health[c].admit(detail::valid_share(frames[c]));
  // The observed space shares nothing with the map rules (it reads only the frames and the flags), so
  // it runs beside them; its loops and the rules' share the threads. The Frustum Field's teardown is
  // serial: it runs beside the rules' serial tail (fusion and insertion bookkeeping), where it took a
  // thread from the rules' loops before (RESULTS section 53). Each result is the same on any thread.
  detail::RuleCounts counts;
  tbb::parallel_invoke([&] { observed.integrate(frames, no_return_ok); },
                       [&] { counts = detail::apply_map_rules(cfg, frames, robot_W, no_return_ok, samples, view, map,
                                                              [&] { ff.reset(); }); });
  return counts;
}
}  // namespace

Mapper::Mapper(const MapperConfig& cfg)
    : cfg_((cfg.validate(), cfg)),
      field_(cfg.field),
      index_(std::make_unique<detail::SurfaceIndex>(cfg.field.resolution_m)),
      scratch_(std::make_unique<detail::UpdateScratch>()),
      poses_(std::make_unique<detail::PoseLog>()) {}

void Mapper::grow_per_point(PointId id) { detail::grow_per_point({observations_, clear_votes_, since_surface_, since_sample_}, id); }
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
  scratch_->tails.last.clear();
  observations_.assign(observations_.size(), 0);
  const std::vector<PointId> ids = field_.insert(points_W, normals_W);
  auto normal_of = [this](PointId id) -> const Eigen::Vector3f& { return detail::FieldAccess::store(field_).normal(id); };
  for (std::size_t i = 0; i < ids.size(); ++i) {
    grow_per_point(ids[i]);
    observations_[ids[i]] = 0;
    clear_votes_[ids[i]] = 0;
    since_surface_[ids[i]] = detail::kSinceSurfaceUnknown;
    since_sample_[ids[i]] = 0;
    index_->claim(ids[i], points_W.col(static_cast<Eigen::Index>(i)), normals_W.col(static_cast<Eigen::Index>(i)),
                  normal_of);
  }
  field_.refit();
}

UpdateStats Mapper::update(std::span<const DepthFrame> frames, std::span<const RobotSphere> robot_W) {
  validate_inputs(frames, robot_W);
  UpdateStats st;
  const auto t_start = Clock::now();
  auto t0 = t_start;

  Eigen::Index lattice_samples = 0;
  detail::FramePoints samples = current_points(cfg_, frames, robot_W, updates_++, lattice_samples, scratch_->hood);
  st.points_in = static_cast<std::size_t>(samples.points_W.cols());
  st.ms_points = ms_since(t0);

  // Stages 2 and 3 are independent (the cull reads only the map and the poses), so they run side by
  // side: the Frustum Field's serial parts (its point store inserts, sorts, BVH build) leave a thread
  // idle that the cull, itself mostly serial, fills. Each keeps its own time; both only read the map,
  // and each result does not depend on which thread computes it.
  std::unique_ptr<DistanceField> ff;
  tbb::parallel_invoke(
      [&] {
        auto t = Clock::now();
        ff = frustum_field(cfg_, samples.points_W.leftCols(lattice_samples), field_);
        st.ms_frustum_field = ms_since(t);
      },
      [&] {
        auto t = Clock::now();
        cull_to_view(cfg_, detail::FieldAccess::store(field_), frames, embree_, *scratch_);
        st.ms_cull = ms_since(t);
      });
  detail::ViewPoints& view = scratch_->view;
  ms_since(t0);

  query_view(*ff, view, scratch_->view_order);
  st.ms_query = ms_since(t0);

  const detail::RuleCounts counts = apply_rules(cfg_, frames, robot_W, samples, view, health_, observed_,
                                                {field_, *index_, {observations_, clear_votes_, since_surface_, since_sample_}, *poses_, scratch_->tails}, ff);
  st.fused = counts.fused, st.removed = counts.removed, st.inserted = counts.inserted;
  // The rules were the last readers of the samples and the view's positions: their blocks go before the
  // refit allocates its own (~3 MB at 2 cm off the update's peak, RESULTS section 44). Both are allocated
  // afresh every frame anyway (an Eigen matrix keeps no spare capacity).
  samples = detail::FramePoints{};
  view.points_W.resize(3, 0);
  st.ms_rules = ms_since(t0);

  // 6. Refit the dirty leaves and publish: DistanceField::refit swaps in the new snapshot atomically.
  const RefitStats rs = field_.refit();
  st.train_points = detail::FieldAccess::store(field_).size();
  st.refit_leaves = rs.fitted_leaves;
  st.ms_refit = ms_since(t0);
  st.ms_total = std::chrono::duration<double, std::milli>(Clock::now() - t_start).count();
  return st;
}

}  // namespace idmp
