// Validation of shapes and scenarios (the Simulator and the JSON parser both rely on it).
#include <idmp/io/png.hpp>
#include <idmp/sim/scenario.hpp>
#include <idmp/types.hpp>

#include <cmath>

namespace idmp::sim {

namespace {
void require_positive(double v, const std::string& what, const char* field) {
  if (!(std::isfinite(v) && v > 0)) throw InvalidInput(what + ": " + field + " must be positive and finite");
}

struct TypeName {
  const char* operator()(const TriangleMesh&) const { return "mesh"; }
  const char* operator()(const BoxShape&) const { return "box"; }
  const char* operator()(const SphereShape&) const { return "sphere"; }
  const char* operator()(const CapsuleShape&) const { return "capsule"; }
  const char* operator()(const PlaneShape&) const { return "plane"; }
};
}  // namespace

const char* shape_type_name(const Shape& s) { return std::visit(TypeName{}, s); }

void validate_shape(const Shape& s, const std::string& what) {
  if (const auto* m = std::get_if<TriangleMesh>(&s)) {
    if (m->faces.cols() == 0) throw InvalidInput(what + ": mesh has no faces");
    if (!m->vertices.allFinite()) throw InvalidInput(what + ": mesh has non-finite vertices");
    if (m->faces.minCoeff() < 0 || m->faces.maxCoeff() >= m->vertices.cols())
      throw InvalidInput(what + ": mesh face index out of range");
  } else if (const auto* b = std::get_if<BoxShape>(&s)) {
    for (int i = 0; i < 3; ++i) require_positive(b->half_extents_m[i], what, "half_extents_m");
  } else if (const auto* sp = std::get_if<SphereShape>(&s)) {
    require_positive(sp->radius_m, what, "radius_m");
  } else if (const auto* c = std::get_if<CapsuleShape>(&s)) {
    require_positive(c->radius_m, what, "radius_m");
    if (!(std::isfinite(c->half_length_m) && c->half_length_m >= 0))
      throw InvalidInput(what + ": half_length_m must be non-negative and finite");
  } else if (const auto* p = std::get_if<PlaneShape>(&s)) {
    require_positive(p->half_x_m, what, "half_x_m");
    require_positive(p->half_y_m, what, "half_y_m");
  }
}

void Scenario::validate() const {
  const std::string sc = "scenario '" + name + "'";
  if (frames < 1) throw InvalidInput(sc + ": frames must be >= 1");
  require_positive(dt_s, sc, "dt_s");
  if (cameras.empty()) throw InvalidInput(sc + ": needs at least one camera");
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string w = sc + " object " + std::to_string(i) + " '" + objects[i].name + "'";
    validate_shape(objects[i].shape, w);
    objects[i].motion.validate(w);
  }
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const SimCamera& c = cameras[i];
    const std::string w = sc + " camera " + std::to_string(i) + " '" + c.name + "'";
    const PinholeIntrinsics& k = c.intrinsics;
    require_image_size(k.width, k.height, w);  // the readers' limit: idmp run accepts what is written
    require_positive(k.fx, w, "fx");
    require_positive(k.fy, w, "fy");
    if (!std::isfinite(k.cx) || !std::isfinite(k.cy)) throw InvalidInput(w + ": cx/cy must be finite");
    if (!(std::isfinite(k.depth_min_m) && k.depth_min_m >= 0 && k.depth_max_m > k.depth_min_m &&
          std::isfinite(k.depth_max_m)))
      throw InvalidInput(w + ": need 0 <= depth_min_m < depth_max_m (finite)");
    if (!(std::isfinite(c.noise_sigma_m) && c.noise_sigma_m >= 0 && std::isfinite(c.noise_sigma_per_m2) &&
          c.noise_sigma_per_m2 >= 0))
      throw InvalidInput(w + ": noise sigmas must be non-negative and finite");
    if (!(c.dropout_prob >= 0 && c.dropout_prob <= 1)) throw InvalidInput(w + ": dropout_prob must be in [0, 1]");
    c.motion.validate(w);
  }
}

}  // namespace idmp::sim
