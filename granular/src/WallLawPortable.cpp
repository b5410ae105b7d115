#include "triax/granular/detail/WallContacts.hpp"

namespace triax::detail {

void wallLawPortable(const ContactParams& law, double dt, double dt_history, WallContactBatch& b) {
  for (std::size_t k = 0; k < b.size; ++k) {
    const ContactInput in{{b.nx[k], b.ny[k], b.nz[k]}, b.overlap[k], {b.vx[k], b.vy[k], b.vz[k]}, b.mobility[k]};
    Vec3 s{b.sx[k], b.sy[k], b.sz[k]};
    const ContactForce f = evaluateContact(law, dt, dt_history, in, s);
    b.sx[k] = s.x, b.sy[k] = s.y, b.sz[k] = s.z;
    b.fn[k] = f.normal;
    b.ftx[k] = f.tangential.x, b.fty[k] = f.tangential.y, b.ftz[k] = f.tangential.z;
  }
}

}  // namespace triax::detail
