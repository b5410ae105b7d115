#include "triax/granular/Model.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

void requirePositive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) throw InputError(std::string(name) + " must be positive, got " + std::to_string(v));
}
void requireNonNegative(double v, const char* name) {
  if (!(v >= 0.0) || !std::isfinite(v))
    throw InputError(std::string(name) + " must be zero or positive, got " + std::to_string(v));
}
void requireUnit(const Vec3& v, const std::string& name) {
  if (!isFinite(v) || std::abs(norm(v) - 1.0) > 1e-9) throw InputError(name + " must be a unit vector");
}

}  // namespace

void Model::validate() const {
  requirePositive(contact.kn, "contact.kn");
  requireNonNegative(contact.gamma_n, "contact.gamma_n");
  requirePositive(contact.kt, "contact.kt");
  requireNonNegative(contact.gamma_t, "contact.gamma_t");
  requireNonNegative(contact.mu, "contact.mu");
  requireNonNegative(contact.rolling_friction, "contact.rolling_friction");
  requirePositive(contact.rolling_stiffness, "contact.rolling_stiffness");
  requireNonNegative(contact.rolling_damping, "contact.rolling_damping");
  if (plane_friction) requireNonNegative(*plane_friction, "test.platen_friction");
  requirePositive(dt, "time.dt");
  requireNonNegative(skin, "neighbor.skin");
  requireNonNegative(contact_skin, "neighbor.contact_skin");
  if (contact_skin > skin)
  {
    char what[160];
    std::snprintf(what, sizeof what, "neighbor.contact_skin (%g m) must not exceed neighbor.skin (%g m)", contact_skin, skin);
    throw InputError(what);
  }
  if (!isFinite(gravity)) throw InputError("gravity.g must be finite");
  if (planes.size() > kMaxPlanes)
    throw InputError("at most " + std::to_string(kMaxPlanes) + " planes, got " + std::to_string(planes.size()));
  for (const auto& p : planes) {
    requireUnit(p.normal, "plane '" + p.name + "' normal");
    if (!isFinite(p.point) || !isFinite(p.velocity)) throw InputError("plane '" + p.name + "' must be finite");
  }
  if (cylinder) {
    requirePositive(cylinder->radius, "cylinder.radius");
    requireUnit(cylinder->axis, "cylinder.axis");
    if (!isFinite(cylinder->center)) throw InputError("cylinder.center must be finite");
  }
}

}  // namespace triax
