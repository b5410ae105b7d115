#pragma once
// Unit quaternion for a body's orientation (body frame -> ground frame).
#include <cmath>

#include "triax/granular/Vec3.hpp"

namespace triax {

struct Quaternion {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
  friend constexpr bool operator==(const Quaternion&, const Quaternion&) = default;
};

// Explicit Euler step of dq/dt = 1/2 (0, omega_G) q, renormalised (the paper's rotation scheme).
// omega_G is the angular velocity in the ground frame [rad/s]. The renormalisation is one
// Newton step for 1/sqrt(|q|^2) from 1: the Euler step leaves |q|^2 = 1 + (|omega| dt / 2)^2, so
// its error is about (|omega| dt)^4 / 40 (2e-18 at 100 rad/s and dt = 1e-6 s), and
// repeated steps pull any larger drift back to 1 quadratically. No square root, no division.
inline Quaternion advanceOrientation(const Quaternion& q, const Vec3& omega_G, double dt) {
  const double h = 0.5 * dt;
  Quaternion r{q.w - h * (omega_G.x * q.x + omega_G.y * q.y + omega_G.z * q.z),
               q.x + h * (omega_G.x * q.w + omega_G.y * q.z - omega_G.z * q.y),
               q.y + h * (omega_G.y * q.w + omega_G.z * q.x - omega_G.x * q.z),
               q.z + h * (omega_G.z * q.w + omega_G.x * q.y - omega_G.y * q.x)};
  const double inv = 1.5 - 0.5 * (r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z);
  r.w *= inv; r.x *= inv; r.y *= inv; r.z *= inv;
  return r;
}

// The vector v (body frame) expressed in the ground frame.
inline Vec3 rotate(const Quaternion& q, const Vec3& v) {
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}

// The inverse rotation (ground frame -> body frame) of a unit quaternion.
inline Quaternion conjugate(const Quaternion& q) { return {q.w, -q.x, -q.y, -q.z}; }

}  // namespace triax
