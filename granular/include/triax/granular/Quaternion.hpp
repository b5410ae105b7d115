#pragma once
// Unit quaternion for a body's orientation (body frame -> ground frame).
#include <cmath>

#include "triax/granular/Vec3.hpp"

namespace triax {

struct Quaternion {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
  friend constexpr bool operator==(const Quaternion&, const Quaternion&) = default;
};

// The vector v (body frame) expressed in the ground frame.
inline Vec3 rotate(const Quaternion& q, const Vec3& v) {
  const Vec3 u{q.x, q.y, q.z};
  const Vec3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}

// The inverse rotation (ground frame -> body frame) of a unit quaternion.
inline Quaternion conjugate(const Quaternion& q) { return {q.w, -q.x, -q.y, -q.z}; }

}  // namespace triax
