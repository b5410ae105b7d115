#pragma once
// Contact geometry of a sphere with another sphere or a wall, and the relative velocity
// at the contact point. Lever arms put the contact point in the middle of the overlap, so
// both bodies feel the force at one point and angular momentum is conserved exactly.
#include <cmath>

#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/Walls.hpp"

namespace triax {

struct SphereKinematics {
  Vec3 position, velocity, angular_velocity;
  double radius;
};

struct Touch {
  ContactInput input;     // mobility left 0; the caller fills it
  double lever_i = 0.0;   // distance from centre i to the contact point [m]
  double lever_j = 0.0;   // same for j (0 for walls)
};

// Returns false when the spheres do not overlap.
inline bool touchSpheres(const SphereKinematics& i, const SphereKinematics& j, Touch& t) {
  const Vec3 d = i.position - j.position;
  const double dist2 = norm2(d);
  const double reach = i.radius + j.radius;
  if (dist2 >= reach * reach) return false;
  const double dist = std::sqrt(dist2);
  const Vec3 n = (1.0 / dist) * d;
  const double overlap = reach - dist;
  t.lever_i = i.radius - 0.5 * overlap;
  t.lever_j = j.radius - 0.5 * overlap;
  const Vec3 vi = i.velocity - t.lever_i * cross(i.angular_velocity, n);
  const Vec3 vj = j.velocity + t.lever_j * cross(j.angular_velocity, n);
  t.input = {n, overlap, vi - vj, 0.0};
  return true;
}

// Contact point velocity of sphere i with its lever arm along -n.
inline Vec3 contactPointVelocity(const SphereKinematics& i, const Vec3& n, double lever) {
  return i.velocity - lever * cross(i.angular_velocity, n);
}

inline bool touchPlane(const SphereKinematics& i, const PlaneWall& w, Touch& t) {
  const double dist = dot(i.position - w.point, w.normal);
  const double overlap = i.radius - dist;
  if (overlap <= 0.0) return false;
  t.lever_i = i.radius - 0.5 * overlap;
  t.lever_j = 0.0;
  const Vec3 contact_point = i.position - t.lever_i * w.normal;
  const Vec3 wall_velocity = w.velocity + cross(w.angular_velocity, contact_point - w.point);
  t.input = {w.normal, overlap, contactPointVelocity(i, w.normal, t.lever_i) - wall_velocity, 0.0};
  return true;
}

inline bool touchCylinder(const SphereKinematics& i, const CylinderWall& w, Touch& t) {
  const Vec3 rel = i.position - w.center;
  const Vec3 radial = rel - dot(rel, w.axis) * w.axis;
  const double rho = norm(radial);
  const double overlap = rho + i.radius - w.radius;
  if (overlap <= 0.0 || rho == 0.0) return false;
  const Vec3 n = (-1.0 / rho) * radial;
  t.lever_i = i.radius - 0.5 * overlap;
  t.lever_j = 0.0;
  t.input = {n, overlap, contactPointVelocity(i, n, t.lever_i), 0.0};
  return true;
}

}  // namespace triax
