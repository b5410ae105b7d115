#include "triax/granular/detail/PairKernels.hpp"

#include "triax/granular/ContactGeometry.hpp"

namespace triax::detail {

void pairForcesPortable(const PairContext& c, const PairRange& r) {
  for (std::size_t e = r.begin; e < r.end; ++e) {
    const std::uint32_t i = r.owner[e], j = r.partner[e];
    const KinematicRecord& a = c.kin[i];
    const KinematicRecord& b = c.kin[j];
    const SphereKinematics ki{{a.x, a.y, a.z}, {a.vx, a.vy, a.vz}, {c.spin[i].wx, c.spin[i].wy, c.spin[i].wz}, a.radius};
    const SphereKinematics kj{{b.x, b.y, b.z}, {b.vx, b.vy, b.vz}, {c.spin[j].wx, c.spin[j].wy, c.spin[j].wz}, b.radius};
    Touch t;
    if (!touchSpheres(ki, kj, t)) {
      r.sx[e] = r.sy[e] = r.sz[e] = 0.0;
      continue;
    }
    t.input.mobility = a.mobility + b.mobility;
    Vec3 s{r.sx[e], r.sy[e], r.sz[e]};
    const ContactForce f = evaluateContact(c.law, c.dt, c.dt_history, t.input, s);
    r.sx[e] = s.x; r.sy[e] = s.y; r.sz[e] = s.z;
    const Vec3 n_x_ft = cross(t.input.normal, f.tangential);
    Wrench& wi = c.wrench[i];
    Wrench& wj = c.wrench[j];
    wi.force += f.force_on_i;
    wi.torque -= t.lever_i * n_x_ft;
    wi.contacts += 1.0;
    wj.force -= f.force_on_i;
    wj.torque -= t.lever_j * n_x_ft;
    wj.contacts += 1.0;
  }
}

}  // namespace triax::detail
