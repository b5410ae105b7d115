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
  id.push_back(s.id);
  position.push_back(s.position);
  velocity.push_back(s.velocity);
  angular_velocity.push_back(s.angular_velocity);
  orientation.push_back({});
  radius.push_back(s.radius);
  density.push_back(s.density);
  mass.push_back(m);
  inv_mass.push_back(s.fixed ? 0.0 : 1.0 / m);
  inv_inertia.push_back(s.fixed || !s.rotates ? 0.0 : 1.0 / inertia);
  fixed.push_back(s.fixed ? 1 : 0);
  rotates.push_back(s.rotates ? 1 : 0);
  group.push_back(s.group);
  touches_walls.push_back(s.touches_walls ? 1 : 0);
  wrench.push_back({});
}

void BodyStore::permute(std::span<const std::uint32_t> order) {
  applyOrder(id, order);
  applyOrder(position, order);
  applyOrder(velocity, order);
  applyOrder(angular_velocity, order);
  applyOrder(orientation, order);
  applyOrder(radius, order);
  applyOrder(density, order);
  applyOrder(mass, order);
  applyOrder(inv_mass, order);
  applyOrder(inv_inertia, order);
  applyOrder(fixed, order);
  applyOrder(rotates, order);
  applyOrder(group, order);
  applyOrder(touches_walls, order);
  applyOrder(wrench, order);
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
