#include <algorithm>

#include "triax/granular/Integrator.hpp"
#include "triax/granular/detail/Integration.hpp"

namespace triax::detail {

IntegrationSweep integratePortable(BodyStore& b, std::size_t begin, std::size_t end, double dt,
                                   const Vec3& gravity, const Vec3* built_at, const WallScreen& walls,
                                   std::uint16_t* near) {
  IntegrationSweep out;
  for (std::size_t i = begin; i < end; ++i) {
    integrateBody(b, i, dt, gravity);
    // A non-finite velocity makes the position non-finite in the same step: one test for both.
    const double d2 = norm2(b.position[i] - built_at[i]);
    if (!(d2 < 1e300) && out.first_bad == SIZE_MAX) out.first_bad = i;
    out.moved2 = std::max(out.moved2, d2);
    near[i] = screenWalls(walls, b.position[i], b.radius[i]);
  }
  return out;
}

}  // namespace triax::detail
