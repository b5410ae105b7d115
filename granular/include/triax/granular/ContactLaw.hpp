#pragma once
// The paper's contact law (Fazekas et al. 2006, eqs. 1-2): a Hertz normal force with
// velocity damping and a Cundall-Strack tangential spring-dashpot with history and a
// Coulomb limit. The engine's loops run it as src/kernels/ContactLaw-inl.hpp (one implementation
// for every instruction set); ReferenceContacts.hpp has its own, written apart, as the oracle.
//
//   F_n = max(0, k_n d^1.5 - g_n d^0.5 v_n)      d: overlap [m], v_n: normal relative velocity,
//                                                  positive when the bodies separate
//   s  <- s - (s.n) n + v_t dt                    tangential displacement, kept in the tangent plane
//   |s| <= mu F_n / k_t                            (the paper's sliding rule)
//   F_t = -k_t s - g_t' v_t,  |F_t| <= mu F_n      (Coulomb)
//
// g_t' is the tangential dashpot after the linearly implicit treatment of docs/model.md:
// g_t' = g_t / (1 + dt g_t M), M the summed tangential mobility of the two bodies (1/kg).
// M = 0 gives the plain explicit dashpot.
#include <cmath>

#include "triax/granular/Vec3.hpp"

namespace triax {

struct ContactParams {
  double kn = 1e6;       // normal stiffness [N/m^1.5]
  double gamma_n = 1.0;  // normal damping [N s/m^1.5]
  double kt = 1e4;       // tangential stiffness [N/m]
  double gamma_t = 1.0;  // tangential damping [N s/m]
  double mu = 0.5;       // Coulomb friction coefficient [-]
};

// Elastic energy stored in one contact [J]: Hertz 2/5 k_n d^2.5 plus the tangential spring.
inline double contactElasticEnergy(const ContactParams& p, double overlap, const Vec3& s) {
  return 0.4 * p.kn * overlap * overlap * std::sqrt(overlap) + 0.5 * p.kt * norm2(s);
}

}  // namespace triax
