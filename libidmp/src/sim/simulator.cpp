// Simulator: per-object Embree scenes instanced into a top-level scene (only the instance transforms
// change per frame, so a frame costs one cheap top-level rebuild), 4x4-pixel ray packets over TBB,
// and ground truth by per-object closest-point queries in each object's own frame.
#include <idmp/sim/simulator.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <mutex>

#include "embree_shapes.hpp"
#include "geometry.hpp"
#include "mesh_index.hpp"
#include "sim_noise.hpp"

namespace idmp::sim {

using detail::Vector3d;

struct Simulator::Impl {
  Scenario sc;
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<RTCScene> object_scenes;
  std::vector<RTCGeometry> instances;  // owned by `top`, kept to update transforms
  std::vector<std::unique_ptr<detail::MeshIndex>> mesh_index;  // per object, null for primitives
  std::mutex render_mutex;
  int committed_frame = -1;  // frame whose transforms `top` holds
  // Embree works in float: 50 km from the origin a float is 4 mm coarse, and depth came out 1-3 cm off
  // (perf/RESULTS.md section 86). Rays and instances are therefore placed relative to this point (near
  // camera 0 at frame 0, subtracted in double), so the scene renders the same wherever it is in the world.
  Vector3d render_origin_W = Vector3d::Zero();

  ~Impl() {
    if (top) rtcReleaseScene(top);
    for (RTCScene s : object_scenes) rtcReleaseScene(s);
    if (device) rtcReleaseDevice(device);
  }

  void set_frame(int frame) {
    if (frame == committed_frame) return;
    for (std::size_t i = 0; i < instances.size(); ++i) {
      Eigen::Isometry3d T_R_O = sc.objects[i].motion.pose_at(frame * sc.dt_s);
      T_R_O.translation() -= render_origin_W;
      const Eigen::Matrix<float, 3, 4> M = T_R_O.matrix().topRows<3>().cast<float>();
      rtcSetGeometryTransform(instances[i], 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, M.data());
      rtcCommitGeometry(instances[i]);
    }
    rtcCommitScene(top);
    detail::check_embree(device, "updating the scene");
    committed_frame = frame;
  }
};

Simulator::Simulator(Scenario scenario) : impl_(std::make_unique<Impl>()) {
  scenario.validate();
  Impl& m = *impl_;
  m.sc = std::move(scenario);
  m.device = rtcNewDevice(nullptr);
  if (!m.device) throw std::runtime_error("cannot create an Embree device");
  // Rounded to a 64 m grid: a scene whose camera 0 starts within 32 m of the origin renders exactly as
  // before (origin 0; every built-in), and one within 32 m of its grid point rounds below 4e-6 m.
  m.render_origin_W = (m.sc.cameras.front().motion.pose_at(0.0).translation() / 64.0).array().round().matrix() * 64.0;
  m.top = rtcNewScene(m.device);
  rtcSetSceneFlags(m.top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(m.top, RTC_BUILD_QUALITY_LOW);  // few instances, rebuilt every frame
  for (std::size_t i = 0; i < m.sc.objects.size(); ++i) {
    m.object_scenes.push_back(detail::build_object_scene(m.device, m.sc.objects[i].shape));
    const auto* mesh = std::get_if<TriangleMesh>(&m.sc.objects[i].shape);
    m.mesh_index.push_back(mesh ? std::make_unique<detail::MeshIndex>(*mesh) : nullptr);
    RTCGeometry inst = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, m.object_scenes.back());
    rtcAttachGeometryByID(m.top, inst, static_cast<unsigned>(i));
    m.instances.push_back(inst);
    rtcReleaseGeometry(inst);  // the top scene keeps it alive
  }
  m.set_frame(0);
}

Simulator::~Simulator() = default;

const Scenario& Simulator::scenario() const { return impl_->sc; }

Eigen::Isometry3d Simulator::object_pose(int object, int frame) const {
  if (object < 0 || object >= static_cast<int>(impl_->sc.objects.size()))
    throw InvalidInput("object index " + std::to_string(object) + " out of range");
  return impl_->sc.objects[static_cast<std::size_t>(object)].motion.pose_at(time_of(frame));
}

Eigen::Isometry3d Simulator::camera_pose(int camera, int frame) const {
  if (camera < 0 || camera >= camera_count()) throw InvalidInput("camera index " + std::to_string(camera) + " out of range");
  return impl_->sc.cameras[static_cast<std::size_t>(camera)].motion.pose_at(time_of(frame));
}

DepthFrame Simulator::render(int camera, int frame) {
  if (frame < 0) throw InvalidInput("frame " + std::to_string(frame) + " is negative");
  const SimCamera& cam = impl_->sc.cameras.at(static_cast<std::size_t>(std::clamp(camera, 0, camera_count() - 1)));
  DepthFrame out;
  out.T_W_C = camera_pose(camera, frame);  // also range-checks `camera`
  out.intrinsics = cam.intrinsics;
  const PinholeIntrinsics& K = cam.intrinsics;
  out.depth.width = K.width;
  out.depth.height = K.height;
  out.depth.depth_m.assign(static_cast<std::size_t>(K.width) * K.height, 0.0f);

  std::lock_guard lock(impl_->render_mutex);
  impl_->set_frame(frame);
  const Eigen::Matrix3f R = out.T_W_C.linear().cast<float>();
  const Eigen::Vector3f o = (out.T_W_C.translation() - impl_->render_origin_W).cast<float>();
  const detail::PixelNoise noise(cam, camera, frame);
  RTCScene top = impl_->top;
  float* depth = out.depth.depth_m.data();
  constexpr int kTile = 4;  // 4x4 pixels = one 16-ray packet: coherent rays traverse together
  const int tiles_x = (K.width + kTile - 1) / kTile, tiles_y = (K.height + kTile - 1) / kTile;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y, 16), [&](const tbb::blocked_range<int>& r) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int tile = r.begin(); tile != r.end(); ++tile) {
      const int u0 = (tile % tiles_x) * kTile, v0 = (tile / tiles_x) * kTile;
      // rtcIntersect16 reads the packet and the valid mask with aligned 64-byte loads.
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[16];
      for (int k = 0; k < 16; ++k) {
        const int u = u0 + k % kTile, v = v0 + k / kTile;
        valid[k] = (u < K.width && v < K.height) ? -1 : 0;
        // Pixel centres sit at integer coordinates (u = fx x/z + cx); z_C = 1 makes t = depth.
        const Eigen::Vector3f d_C(static_cast<float>((u - K.cx) / K.fx), static_cast<float>((v - K.cy) / K.fy), 1.0f);
        const Eigen::Vector3f d = R * d_C;
        rh.ray.org_x[k] = o.x(), rh.ray.org_y[k] = o.y(), rh.ray.org_z[k] = o.z();
        rh.ray.dir_x[k] = d.x(), rh.ray.dir_y[k] = d.y(), rh.ray.dir_z[k] = d.z();
        rh.ray.tnear[k] = 0.0f;
        rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
        rh.ray.time[k] = 0.0f;
        rh.ray.mask[k] = 0xFFFFFFFFu;  // Embree 3 drops rays whose mask misses the geometry's
        rh.ray.id[k] = static_cast<unsigned>(k);
        rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, top, &ctx, &rh);
      for (int k = 0; k < 16; ++k) {
        if (!valid[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
        const int u = u0 + k % kTile, v = v0 + k / kTile;
        depth[static_cast<std::size_t>(v) * K.width + u] = noise.apply(rh.ray.tfar[k], v * K.width + u);
      }
    }
  });
  return out;
}

std::vector<DepthFrame> Simulator::render_all(int frame) {
  std::vector<DepthFrame> out;
  for (int c = 0; c < camera_count(); ++c) out.push_back(render(c, frame));
  return out;
}

namespace {

struct MeshQuery {
  const TriangleMesh* mesh;
  Vector3d q_O;
  double best;
  Vector3d closest_O;
  Vector3d normal_O;
};

bool mesh_query_cb(RTCPointQueryFunctionArguments* args) {
  auto* mq = static_cast<MeshQuery*>(args->userPtr);
  const auto& F = mq->mesh->faces;
  const auto& V = mq->mesh->vertices;
  const Eigen::Index f = args->primID;
  const Vector3d a = V.col(F(0, f)).cast<double>(), b = V.col(F(1, f)).cast<double>(), c = V.col(F(2, f)).cast<double>();
  const Vector3d p = detail::closest_on_triangle(mq->q_O, a, b, c);
  const double dist = (mq->q_O - p).norm();
  if (!(dist < mq->best)) return false;
  mq->best = dist;
  mq->closest_O = p;
  mq->normal_O = (b - a).cross(c - a).normalized();
  // Shrinking the radius prunes the BVH; padded so float rounding never hides an equal-distance face.
  args->query->radius = static_cast<float>(dist * (1 + 1e-6) + 1e-7);
  return true;
}

detail::Closest closest_primitive(const Shape& s, const Vector3d& q) {
  if (const auto* b = std::get_if<BoxShape>(&s)) return detail::closest_box(q, b->half_extents_m);
  if (const auto* sp = std::get_if<SphereShape>(&s)) return detail::closest_sphere(q, sp->radius_m);
  if (const auto* c = std::get_if<CapsuleShape>(&s)) return detail::closest_capsule(q, c->radius_m, c->half_length_m);
  const auto& p = std::get<PlaneShape>(s);
  return detail::closest_rect(q, p.half_x_m, p.half_y_m);
}

}  // namespace

void Simulator::ground_truth(int frame, const PointsRef& queries_W, std::span<double> distance,
                             std::span<double> gradient) const {
  const auto n = static_cast<std::size_t>(queries_W.cols());
  if (distance.size() != n) throw InvalidInput("ground_truth: distance has " + std::to_string(distance.size()) + " entries, expected " + std::to_string(n));
  if (!gradient.empty() && gradient.size() != 3 * n)
    throw InvalidInput("ground_truth: gradient has " + std::to_string(gradient.size()) + " entries, expected 3N = " + std::to_string(3 * n));
  require_finite(queries_W, "queries_W");
  const Impl& m = *impl_;
  std::vector<Eigen::Isometry3d> T_W_O;
  for (const SimObject& o : m.sc.objects) T_W_O.push_back(o.motion.pose_at(time_of(frame)));

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Vector3d q_W = queries_W.col(static_cast<Eigen::Index>(i));
      double best = detail::kInf;
      Vector3d c_W = Vector3d::Zero(), n_W = Vector3d::Zero();
      for (std::size_t k = 0; k < m.sc.objects.size(); ++k) {
        const Vector3d q_O = T_W_O[k].inverse() * q_W;
        const Shape& s = m.sc.objects[k].shape;
        if (const auto* mesh = std::get_if<TriangleMesh>(&s)) {
          MeshQuery mq{mesh, q_O, best, Vector3d::Zero(), Vector3d::Zero()};
          Vector3d seed;
          int seed_face = -1;
          const double bound = m.mesh_index[k]->upper_bound(q_O, seed, seed_face);
          if (bound < mq.best) {
            mq.best = bound;
            mq.closest_O = seed;
            const auto& V = mesh->vertices;
            const auto& F = mesh->faces;
            mq.normal_O = (V.col(F(1, seed_face)) - V.col(F(0, seed_face))).cast<double>()
                              .cross((V.col(F(2, seed_face)) - V.col(F(0, seed_face))).cast<double>()).normalized();
          }
          RTCPointQuery pq;
          pq.x = static_cast<float>(q_O.x()), pq.y = static_cast<float>(q_O.y()), pq.z = static_cast<float>(q_O.z());
          pq.time = 0.0f;
          // The seed is an upper bound, so one query inside it finds anything nearer. The float radius
          // is padded by a relative 1e-6 so rounding of the float BVH never hides the true closest face.
          pq.radius = std::isfinite(mq.best) ? static_cast<float>(mq.best * (1 + 1e-6) + 1e-7)
                                             : std::numeric_limits<float>::infinity();
          RTCPointQueryContext ctx;
          rtcInitPointQueryContext(&ctx);
          rtcPointQuery(m.object_scenes[k], &pq, &ctx, mesh_query_cb, &mq);
          if (mq.best < best) best = mq.best, c_W = T_W_O[k] * mq.closest_O, n_W = T_W_O[k].linear() * mq.normal_O;
        } else {
          const detail::Closest c = closest_primitive(s, q_O);
          const double dist = (q_O - c.point).norm();
          if (dist < best) best = dist, c_W = T_W_O[k] * c.point, n_W = T_W_O[k].linear() * c.normal;
        }
      }
      distance[i] = best;
      if (gradient.empty()) continue;
      Vector3d g = Vector3d::Zero();
      if (std::isfinite(best)) g = best > 1e-12 ? Vector3d((q_W - c_W) / best) : n_W;
      for (int j = 0; j < 3; ++j) gradient[3 * i + static_cast<std::size_t>(j)] = g[j];
    }
  });
}

}  // namespace idmp::sim
