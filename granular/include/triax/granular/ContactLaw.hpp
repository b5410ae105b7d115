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
//
// Rolling resistance (docs/model.md, "Rolling resistance"; Ai et al. 2011's elastic-plastic
// spring-dashpot, with PFC's rolling stiffness), off at mu_r = 0, where the loops are the ones
// without it:
//   w_r = w - (w.n) n                              w: spin of i relative to the other side
//   theta <- theta - (theta.n) n + w_r dt          rolling angle, kept in the tangent plane
//   |theta| <= mu_r R* F_n / k_r,  k_r = beta k_t R*^2     R* = R_i R_j / (R_i + R_j); a wall: R_i
//   M = -k_r theta             where theta was clipped (the spring at its cap mu_r R* F_n),
//   M = -k_r theta - C_r w_r   else,  C_r = 2 eta_r sqrt(k_r I_r)
// on i, -M on the other side; I_r = 3.5 / (1/I_i + 1/I_j), from the moments about the contact
// point (I + m R^2 = 3.5 I for a solid sphere).
#include <cmath>

#include "triax/granular/Vec3.hpp"

namespace triax {

struct ContactParams {
  double kn = 1e6;       // normal stiffness [N/m^1.5]
  double gamma_n = 1.0;  // normal damping [N s/m^1.5]
  double kt = 1e4;       // tangential stiffness [N/m]
  double gamma_t = 1.0;  // tangential damping [N s/m]
  double mu = 0.5;       // Coulomb friction coefficient [-]
  // Rolling resistance; none at rolling_friction = 0.
  double rolling_friction = 0.0;   // mu_r [-]: the rolling torque is at most mu_r R* F_n
  double rolling_stiffness = 1.0;  // beta [-]: k_r = beta k_t R*^2 [N m/rad]
  double rolling_damping = 0.0;    // eta_r [-]: the rolling dashpot's share of critical damping

  bool rolls() const { return rolling_friction > 0.0; }
};

// R* of a contact [m]: R_i R_j / (R_i + R_j) for two spheres (give a wall's as infinity: R_i).
inline double rollingRadius(double r_i, double r_j) { return std::isinf(r_j) ? r_i : r_i * r_j / (r_i + r_j); }

// Elastic energy stored in one contact [J]: Hertz 2/5 k_n d^2.5, the tangential spring, and the
// rolling spring 1/2 k_r theta^2 (R*: rollingRadius [m], theta: the rolling angle [rad]).
inline double contactElasticEnergy(const ContactParams& p, double overlap, const Vec3& s, double rolling_radius = 0.0,
                                   const Vec3& theta = {}) {
  const double k_r = p.rolling_stiffness * p.kt * rolling_radius * rolling_radius;
  return 0.4 * p.kn * overlap * overlap * std::sqrt(overlap) + 0.5 * p.kt * norm2(s) + 0.5 * k_r * norm2(theta);
}

}  // namespace triax
