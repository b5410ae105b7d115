#pragma once
// The tests' own scalar formulas for one contact and one body: the geometry of a sphere with a
// sphere, a plane and a cylinder, the contact law (docs/model.md, eqs. 1-2 of the paper), the
// walls' screen and the integration step, written plainly, one at a time, apart from the engine's vector kernels
// (granular/src/kernels), which the tests check against them on every instruction set.
#include <cmath>
#include <cstdint>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax::oracle {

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


inline SphereKinematics kinematicsOf(const detail::KinematicRecord& k, const detail::SpinRecord& s) {
  return {{k.x, k.y, k.z}, {k.vx, k.vy, k.vz}, {s.wx, s.wy, s.wz}, k.radius};
}

// One step of body i (docs/model.md, "Time integration"): leap-frog translation and spin, then
// an explicit Euler step of the orientation with the spin of t + dt/2, renormalised by one Newton
// step for 1/sqrt(|q|^2) from 1. Fixed bodies have inverse mass and inertia 0.
inline void stepBody(BodyStore& b, std::size_t i, double dt, const Vec3& gravity) {
  const Wrench& f = b.wrench[i];
  b.velocity[i] += (dt * b.inv_mass[i]) * (f.force + b.mass[i] * gravity);
  b.angular_velocity[i] += (dt * b.inv_inertia[i]) * f.torque;
  b.position[i] += dt * b.velocity[i];
  if (!b.rotates[i]) return;
  const Quaternion q = b.orientation[i];
  const Vec3 w = b.angular_velocity[i];
  const double h = 0.5 * dt;
  Quaternion r{q.w - h * (w.x * q.x + w.y * q.y + w.z * q.z), q.x + h * (w.x * q.w + w.y * q.z - w.z * q.y),
               q.y + h * (w.y * q.w + w.z * q.x - w.x * q.z), q.z + h * (w.z * q.w + w.x * q.y - w.y * q.x)};
  const double renorm = 1.5 - 0.5 * (r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z);
  b.orientation[i] = {renorm * r.w, renorm * r.x, renorm * r.y, renorm * r.z};
}

// Which walls a body may touch: bit w for plane w, detail::kCylinderBit for the cylinder.
inline std::uint16_t screenWalls(const detail::WallScreen& walls, const Vec3& x, double radius) {
  std::uint16_t near = 0;
  for (std::size_t w = 0; w < walls.plane_count; ++w)
    if (dot(x - walls.planes[w].point, walls.planes[w].normal) < radius) near |= static_cast<std::uint16_t>(1u << w);
  if (const CylinderWall* c = walls.cylinder) {
    const Vec3 rel = x - c->center;
    const double inner = c->radius - radius;
    if (inner <= 0.0 || norm2(rel - dot(rel, c->axis) * c->axis) > inner * inner) near |= detail::kCylinderBit;
  }
  return near;
}

}  // namespace triax::oracle
