// Embree geometries of the simulator's shapes. Spheres and capsules are user geometries so they are
// exact rather than tessellated (boxes and planes are exact as triangles); their callbacks intersect
// in the object frame (Embree has already applied the instance transform to the ray).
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

// Flat shapes are exact as triangles, and Embree's triangle kernels are much faster than callbacks.
TriangleMesh flat_mesh(const Shape& s) {
  TriangleMesh m;
  if (const auto* p = std::get_if<PlaneShape>(&s)) {
    const float x = static_cast<float>(p->half_x_m), y = static_cast<float>(p->half_y_m);
    m.vertices.resize(3, 4);
    m.vertices << -x, x, x, -x, -y, -y, y, y, 0, 0, 0, 0;
    m.faces.resize(3, 2);
    m.faces << 0, 0, 1, 2, 2, 3;
    return m;
  }
  const Eigen::Vector3f h = std::get<BoxShape>(s).half_extents_m.cast<float>();
  m.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i)  // corner i: bit 0 -> x, bit 1 -> y, bit 2 -> z
    m.vertices.col(i) = Eigen::Vector3f(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(), i & 4 ? h.z() : -h.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  m.faces.resize(3, 12);
  for (int q = 0; q < 6; ++q) {
    m.faces.col(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    m.faces.col(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  return m;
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
  } else if (std::holds_alternative<BoxShape>(shape) || std::holds_alternative<PlaneShape>(shape)) {
    g = mesh_geometry(device, flat_mesh(shape));  // Embree copies the buffers: a temporary is fine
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
