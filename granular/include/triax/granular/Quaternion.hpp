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

// The angle [rad, 0 to pi] of the rotation that turns orientation a into b: 2 atan2(|v|, |w|) of
// b conj(a), from its vector part (accurate for small angles, unlike acos of a dot product).
inline double rotationAngle(const Quaternion& a, const Quaternion& b) {
  const Vec3 av{a.x, a.y, a.z}, bv{b.x, b.y, b.z};
  const double w = b.w * a.w + dot(bv, av);
  const Vec3 v = a.w * bv - b.w * av - cross(bv, av);
  return 2.0 * std::atan2(norm(v), std::abs(w));
}

}  // namespace triax
