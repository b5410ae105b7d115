#include "triax/granular/BodyStore.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <unordered_set>

#include "triax/granular/Error.hpp"

namespace triax {
void BodyStore::add(const SphereSpec& s) {
  const std::string who = "body " + std::to_string(s.id);
  if (!(s.radius > 0.0) || !std::isfinite(s.radius))
    throw InputError(who + ": radius must be positive and finite, got " + std::to_string(s.radius));
  if (!(s.density > 0.0) || !std::isfinite(s.density))
    throw InputError(who + ": density must be positive and finite, got " + std::to_string(s.density));
  if (!isFinite(s.position) || !isFinite(s.velocity) || !isFinite(s.angular_velocity))
    throw InputError(who + ": position, velocity and angular velocity must be finite");

  const double m = sphereMass(s.radius, s.density);
  const double inertia = 0.4 * m * s.radius * s.radius;  // solid sphere
  // Every array a row longer (a field added to the store starts value-initialised), then the
  // values the spec gives.
  const std::size_t i = size();
  resizeRows(*this, i + 1);
  id[i] = s.id;
  position[i] = s.position;
  velocity[i] = s.velocity;
  angular_velocity[i] = s.angular_velocity;
  radius[i] = s.radius;
  density[i] = s.density;
  mass[i] = m;
  inv_mass[i] = s.fixed ? 0.0 : 1.0 / m;
  inv_inertia[i] = s.fixed || !s.rotates ? 0.0 : 1.0 / inertia;
  fixed[i] = s.fixed ? 1 : 0;
  rotates[i] = s.rotates ? 1 : 0;
  group[i] = s.group;
  touches_walls[i] = s.touches_walls ? 1 : 0;
}

void BodyStore::checkUniqueIds() const {
  std::unordered_set<std::int64_t> seen;
  seen.reserve(id.size());
  for (const auto i : id)
    if (!seen.insert(i).second) throw InputError("duplicate body id " + std::to_string(i));
}

SphereSpec BodyStore::spec(std::size_t i) const {
  return {id[i], position[i], radius[i], density[i], velocity[i], angular_velocity[i],
          fixed[i] != 0, rotates[i] != 0, group[i], touches_walls[i] != 0};
}

}  // namespace triax
