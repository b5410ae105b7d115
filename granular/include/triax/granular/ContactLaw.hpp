#pragma once
// The paper's contact law (Fazekas et al. 2006, eqs. 1-2): a Hertz normal force with
// velocity damping and a Cundall-Strack tangential spring-dashpot with history and a
// Coulomb limit. One function, used by every contact loop (grain-grain, grain-wall, the
// reference loop), so all of them are the same physics.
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

// What a contact needs to know about its two sides this step.
struct ContactInput {
  Vec3 normal;            // unit, from body j (or the wall) towards body i
  double overlap;         // d > 0 [m]
  Vec3 velocity;          // velocity of i relative to j at the contact point [m/s]
  double mobility;        // M [1/kg] of the implicit dashpot (0: explicit)
};

struct ContactForce {
  Vec3 force_on_i;        // [N]; body j gets the opposite
  Vec3 tangential;        // tangential part of force_on_i [N] (it alone makes torques)
  double normal = 0.0;    // F_n >= 0 [N]
};

// Evaluates the law and advances the tangential displacement s (of i relative to j) by
// v_t * dt_history. dt is the time step the dashpot is made implicit over.
inline ContactForce evaluateContact(const ContactParams& p, double dt, double dt_history,
                                    const ContactInput& in, Vec3& s) {
  const Vec3& n = in.normal;
  const double vn = dot(in.velocity, n);
  const Vec3 vt = in.velocity - vn * n;
  const double root_d = std::sqrt(in.overlap);
  const double fn = std::fmax(0.0, root_d * (p.kn * in.overlap - p.gamma_n * vn));

  s -= dot(s, n) * n;
  s += dt_history * vt;
  const double friction = p.mu * fn;
  const double s_max = friction / p.kt;
  const double s2 = norm2(s);
  if (s2 > s_max * s_max) s *= s_max / std::sqrt(s2);

  const double gamma_t = p.gamma_t / (1.0 + dt * p.gamma_t * in.mobility);
  Vec3 ft = -p.kt * s - gamma_t * vt;
  const double ft2 = norm2(ft);
  if (ft2 > friction * friction) ft *= friction / std::sqrt(ft2);
  return {fn * n + ft, ft, fn};
}

// Elastic energy stored in one contact [J]: Hertz 2/5 k_n d^2.5 plus the tangential spring.
inline double contactElasticEnergy(const ContactParams& p, double overlap, const Vec3& s) {
  return 0.4 * p.kn * overlap * overlap * std::sqrt(overlap) + 0.5 * p.kt * norm2(s);
}

}  // namespace triax
