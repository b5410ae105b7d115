#include <algorithm>

#include "triax/granular/Integrator.hpp"
#include "triax/granular/detail/Integration.hpp"

namespace triax::detail {

IntegrationSweep integratePortable(BodyStore& b, std::size_t begin, std::size_t end, const SweepContext& c) {
  IntegrationSweep out;
  for (std::size_t i = begin; i < end; ++i) {
    const double mobility = dampingMobility(c.scheme, b.inv_mass[i], b.inv_inertia[i], b.radius[i], b.wrench[i].contacts);
    if (c.move) {
      integrateBody(b, i, c.dt, c.gravity);
      // A non-finite velocity makes the position non-finite in the same step: one test for both.
      const double d2 = norm2(b.position[i] - c.built_at[i]);
      if (!(d2 < 1e300) && out.first_bad == SIZE_MAX) out.first_bad = i;
      out.moved2 = std::max(out.moved2, d2);
    }
    b.wrench[i] = {};
    c.near[i] = screenWalls(c.walls, b.position[i], b.radius[i]);
    c.mobility[i] = mobility;
    packRecords(b, i, mobility, c.kin[i], c.spin[i]);
  }
  return out;
}

}  // namespace triax::detail
