#include <algorithm>

#include "triax/granular/Integrator.hpp"
#include "triax/granular/detail/Integration.hpp"

namespace triax::detail {

IntegrationSweep integratePortable(BodyStore& b, std::size_t begin, std::size_t end, const SweepContext& c) {
  IntegrationSweep out;
  for (std::size_t i = begin; i < end; ++i) {
    KinematicRecord& k = c.kin[i];
    SpinRecord& s = c.spin[i];
    const double mobility = dampingMobility(c.scheme, b.inv_mass[i], b.inv_inertia[i], k.radius, b.wrench[i].contacts);
    Vec3 x{k.x, k.y, k.z}, v{k.vx, k.vy, k.vz}, w{s.wx, s.wy, s.wz};
    if (c.move) {
      advanceMotion(b, i, c.dt, c.gravity, x, v, w);
      if (b.rotates[i]) c.orientation->set(i, advanceOrientation(c.orientation->get(i), w, c.dt));
      const double v2 = norm2(v);
      out.speed2 = std::max(out.speed2, v2);
      if (!(v2 <= c.unchecked_speed2)) {  // a non-finite speed is checked
        // A non-finite velocity makes the position non-finite in the same step: one test for both.
        const double d2 = norm2(x - c.listed_at[i]);
        if (!(d2 < kBlownUpDisplacement2) && out.first_bad == SIZE_MAX) out.first_bad = i;
        out.moved2 = std::max(out.moved2, d2);
      }
    }
    b.wrench[i] = {};
    c.near[i] = screenWalls(c.walls, x, k.radius);
    k = {x.x, x.y, x.z, k.radius, v.x, v.y, v.z, mobility};
    s = {w.x, w.y, w.z, s.inv_inertia};
  }
  return out;
}

}  // namespace triax::detail
