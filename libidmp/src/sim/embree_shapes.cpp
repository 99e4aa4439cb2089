// Embree geometries of the simulator's shapes. Primitives are user geometries so spheres and
// capsules are exact rather than tessellated; their callbacks intersect in the object frame (the
// instance transform has already been applied to the ray by Embree).
#include "embree_shapes.hpp"

#include <stdexcept>
#include <string>

#include "geometry.hpp"

namespace idmp::sim::detail {

namespace {

// Local-frame bounds; a small pad keeps float rounding of the BVH from clipping the exact surface.
RTCBounds bounds_of(const Shape& s) {
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  if (const auto* b = std::get_if<BoxShape>(&s)) h = b->half_extents_m;
  if (const auto* sp = std::get_if<SphereShape>(&s)) h.setConstant(sp->radius_m);
  if (const auto* c = std::get_if<CapsuleShape>(&s)) h = Eigen::Vector3d(c->radius_m, c->radius_m, c->radius_m + c->half_length_m);
  if (const auto* p = std::get_if<PlaneShape>(&s)) h = Eigen::Vector3d(p->half_x_m, p->half_y_m, 0.0);
  const Eigen::Vector3d pad = h * 1e-5 + Eigen::Vector3d::Constant(1e-6);
  h += pad;
  RTCBounds r{};
  r.lower_x = static_cast<float>(-h.x()), r.lower_y = static_cast<float>(-h.y()), r.lower_z = static_cast<float>(-h.z());
  r.upper_x = static_cast<float>(h.x()), r.upper_y = static_cast<float>(h.y()), r.upper_z = static_cast<float>(h.z());
  return r;
}

void bounds_cb(const RTCBoundsFunctionArguments* args) {
  *args->bounds_o = bounds_of(*static_cast<const Shape*>(args->geometryUserPtr));
}

double intersect_shape(const Shape& s, const Vector3d& o, const Vector3d& d, double tmin, double tmax) {
  if (const auto* b = std::get_if<BoxShape>(&s)) return ray_box(o, d, b->half_extents_m, tmin, tmax);
  if (const auto* sp = std::get_if<SphereShape>(&s)) return ray_sphere(o, d, sp->radius_m, tmin, tmax);
  if (const auto* c = std::get_if<CapsuleShape>(&s)) return ray_capsule(o, d, c->radius_m, c->half_length_m, tmin, tmax);
  if (const auto* p = std::get_if<PlaneShape>(&s)) return ray_rect(o, d, p->half_x_m, p->half_y_m, tmin, tmax);
  return tmax;
}

// Handles packets of any width N (rtcIntersect1 gives N = 1, packet traversal larger N).
void intersect_cb(const RTCIntersectFunctionNArguments* args) {
  const Shape& s = *static_cast<const Shape*>(args->geometryUserPtr);
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
  const unsigned N = args->N;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] != -1) continue;
    const Vector3d o(RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i), RTCRayN_org_z(ray, N, i));
    const Vector3d d(RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i), RTCRayN_dir_z(ray, N, i));
    float& tfar = RTCRayN_tfar(ray, N, i);
    const double t = intersect_shape(s, o, d, RTCRayN_tnear(ray, N, i), tfar);
    if (!(t < tfar)) continue;
    tfar = static_cast<float>(t);
    // The normal is not used by the depth camera; -d is a valid facing normal for any surface.
    RTCHitN_Ng_x(hit, N, i) = static_cast<float>(-d.x());
    RTCHitN_Ng_y(hit, N, i) = static_cast<float>(-d.y());
    RTCHitN_Ng_z(hit, N, i) = static_cast<float>(-d.z());
    RTCHitN_u(hit, N, i) = 0.0f;
    RTCHitN_v(hit, N, i) = 0.0f;
    RTCHitN_primID(hit, N, i) = args->primID;
    RTCHitN_geomID(hit, N, i) = args->geomID;
    for (unsigned l = 0; l < RTC_MAX_INSTANCE_LEVEL_COUNT; ++l)
      RTCHitN_instID(hit, N, i, l) = args->context->instID[l];
  }
}

void occluded_cb(const RTCOccludedFunctionNArguments* args) {
  const Shape& s = *static_cast<const Shape*>(args->geometryUserPtr);
  const unsigned N = args->N;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] != -1) continue;
    const Vector3d o(RTCRayN_org_x(args->ray, N, i), RTCRayN_org_y(args->ray, N, i), RTCRayN_org_z(args->ray, N, i));
    const Vector3d d(RTCRayN_dir_x(args->ray, N, i), RTCRayN_dir_y(args->ray, N, i), RTCRayN_dir_z(args->ray, N, i));
    float& tfar = RTCRayN_tfar(args->ray, N, i);
    if (intersect_shape(s, o, d, RTCRayN_tnear(args->ray, N, i), tfar) < tfar)
      tfar = -std::numeric_limits<float>::infinity();  // Embree's "occluded" marker
  }
}

RTCGeometry mesh_geometry(RTCDevice device, const TriangleMesh& m) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), static_cast<std::size_t>(m.vertices.cols())));
  auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(unsigned), static_cast<std::size_t>(m.faces.cols())));
  if (!v || !f) {
    rtcReleaseGeometry(g);
    throw std::runtime_error("Embree could not allocate mesh buffers");
  }
  for (Eigen::Index i = 0; i < m.vertices.size(); ++i) v[i] = m.vertices.data()[i];
  for (Eigen::Index i = 0; i < m.faces.size(); ++i) f[i] = static_cast<unsigned>(m.faces.data()[i]);
  return g;
}

}  // namespace

void check_embree(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw std::runtime_error(std::string("Embree error ") + std::to_string(e) + " in " + what);
}

RTCScene build_object_scene(RTCDevice device, const Shape& shape) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);  // built once, traced every frame
  RTCGeometry g;
  if (const auto* m = std::get_if<TriangleMesh>(&shape)) {
    g = mesh_geometry(device, *m);
  } else {
    g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, 1);
    rtcSetGeometryUserData(g, const_cast<Shape*>(&shape));
    rtcSetGeometryBoundsFunction(g, bounds_cb, nullptr);
    rtcSetGeometryIntersectFunction(g, intersect_cb);
    rtcSetGeometryOccludedFunction(g, occluded_cb);
  }
  rtcCommitGeometry(g);
  rtcAttachGeometryByID(scene, g, 0);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  try {
    check_embree(device, "building an object scene");
  } catch (...) {
    rtcReleaseScene(scene);
    throw;
  }
  return scene;
}

}  // namespace idmp::sim::detail
