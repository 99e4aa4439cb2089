#include "leaf_cull.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

namespace idmp::detail {
namespace {
constexpr int kSuper = 8;

std::int32_t fdiv(std::int32_t a, std::int32_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

void leaf_box(const PointStore& s, const CellKey& k, Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  const double L = s.leaf_size_m();
  *lo = Eigen::Vector3d(k.x * L, k.y * L, k.z * L);
  *hi = *lo + Eigen::Vector3d::Constant(L);
}

bool any_intersects(const std::vector<Frustum>& fr, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  for (const auto& f : fr)
    if (f.intersects_box(lo, hi)) return true;
  return false;
}
}  // namespace

std::vector<CellKey> cull_leaves_octree(const PointStore& store, const std::vector<Frustum>& frustums) {
  // Leaves grouped by super-cell through one sort of (super-cell, leaf) pairs: a hash map of vectors
  // cost an allocation per super-cell and per growth every frame.
  std::vector<std::pair<CellKey, CellKey>> by_super;
  by_super.reserve(store.leaves().size());
  for (const auto& kv : store.leaves())
    by_super.push_back({{fdiv(kv.first.x, kSuper), fdiv(kv.first.y, kSuper), fdiv(kv.first.z, kSuper)}, kv.first});
  std::sort(by_super.begin(), by_super.end());
  std::vector<CellKey> out;
  const double S = store.leaf_size_m() * kSuper;
  for (std::size_t i = 0; i < by_super.size();) {
    const CellKey g = by_super[i].first;
    std::size_t end = i;
    while (end < by_super.size() && by_super[end].first == g) ++end;
    const Eigen::Vector3d lo(g.x * S, g.y * S, g.z * S);
    if (any_intersects(frustums, lo, lo + Eigen::Vector3d::Constant(S))) {
      for (; i < end; ++i) {
        Eigen::Vector3d a, b;
        leaf_box(store, by_super[i].second, &a, &b);
        if (any_intersects(frustums, a, b)) out.push_back(by_super[i].second);
      }
    }
    i = end;
  }
  std::sort(out.begin(), out.end());
  return out;
}

namespace {
struct EmbreeCullCtx {
  const std::vector<CellKey>* keys;
  const PointStore* store;
  const Frustum* frustum;
  std::vector<char>* hit;
};

// Embree works in float, which 50 km out holds a coordinate to 4 mm: the bounds and the query sphere
// are rounded outwards, so the pre-filter drops no leaf that the double test (intersects_box) keeps.
float down(double v) {
  const auto f = static_cast<float>(v);
  return static_cast<double>(f) > v ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float up(double v) {
  const auto f = static_cast<float>(v);
  return static_cast<double>(f) < v ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

void boxes_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* ctx = static_cast<const EmbreeCullCtx*>(args->geometryUserPtr);
  Eigen::Vector3d lo, hi;
  leaf_box(*ctx->store, (*ctx->keys)[args->primID], &lo, &hi);
  RTCBounds* b = args->bounds_o;
  b->lower_x = down(lo.x()), b->lower_y = down(lo.y()), b->lower_z = down(lo.z());
  b->upper_x = up(hi.x()), b->upper_y = up(hi.y()), b->upper_z = up(hi.z());
}

bool boxes_point_query(RTCPointQueryFunctionArguments* args) {
  auto* ctx = static_cast<EmbreeCullCtx*>(args->userPtr);
  Eigen::Vector3d lo, hi;
  leaf_box(*ctx->store, (*ctx->keys)[args->primID], &lo, &hi);
  if (ctx->frustum->intersects_box(lo, hi)) (*ctx->hit)[args->primID] = 1;
  return false;  // the query radius never shrinks: collect all
}
}  // namespace

EmbreeLeafCuller::EmbreeLeafCuller() : device_(rtcNewDevice("threads=1")) {
  if (!device_) throw std::runtime_error("Embree device creation failed");
}
EmbreeLeafCuller::~EmbreeLeafCuller() { rtcReleaseDevice(static_cast<RTCDevice>(device_)); }

std::vector<CellKey> EmbreeLeafCuller::cull(const PointStore& store, const std::vector<Frustum>& frustums) {
  std::vector<CellKey> keys;
  keys.reserve(store.leaves().size());
  for (const auto& kv : store.leaves()) keys.push_back(kv.first);
  if (keys.empty()) return {};
  RTCDevice dev = static_cast<RTCDevice>(device_);
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
  std::vector<char> hit(keys.size(), 0);
  EmbreeCullCtx ctx{&keys, &store, nullptr, &hit};
  rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(keys.size()));
  rtcSetGeometryUserData(geom, &ctx);
  rtcSetGeometryBoundsFunction(geom, boxes_bounds, nullptr);
  rtcSetGeometryPointQueryFunction(geom, boxes_point_query);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  for (const auto& f : frustums) {
    ctx.frustum = &f;
    RTCPointQuery q;
    const Eigen::Vector3d c = f.bound_center();
    q.x = static_cast<float>(c.x()), q.y = static_cast<float>(c.y()), q.z = static_cast<float>(c.z());
    const double moved = (c - Eigen::Vector3d(q.x, q.y, q.z)).norm();  // the centre's rounding
    q.radius = up(f.bound_radius() + moved);
    q.time = 0.f;
    RTCPointQueryContext qctx;
    rtcInitPointQueryContext(&qctx);
    rtcPointQuery(scene, &q, &qctx, nullptr, &ctx);
  }
  rtcReleaseScene(scene);
  std::vector<CellKey> out;
  for (std::size_t i = 0; i < keys.size(); ++i)
    if (hit[i]) out.push_back(keys[i]);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace idmp::detail
