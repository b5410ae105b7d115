#pragma once
// Time integration of one body (the paper's scheme): leap-frog Verlet for translation,
// explicit Euler on the unit quaternion for rotation, with the spin updated first so the
// orientation step uses omega(t + dt/2).
//   v(t + dt/2) = v(t - dt/2) + dt (F(t)/m + g)       x(t + dt) = x(t) + dt v(t + dt/2)
//   w(t + dt/2) = w(t - dt/2) + dt T(t)/I              q(t + dt) = Euler(q(t), w(t + dt/2))
// Fixed bodies keep their velocity and spin; non-rotating ones keep their spin.
#include "triax/granular/BodyStore.hpp"

namespace triax {

// (Fixed bodies have inverse mass and inertia 0, non-rotating ones inverse inertia 0, so the
// updates need no branch: gravity enters as the force m g.)
// The translation and spin of one step of body i, whose position x, velocity v and spin w are
// held apart from the store; its orientation is left to the caller.
inline void advanceMotion(const BodyStore& b, std::size_t i, double dt, const Vec3& gravity, Vec3& x, Vec3& v,
                          Vec3& w) {
  const Wrench& f = b.wrench[i];
  // Without gravity the mass is not read (the vector sweep skips its stream; the same bits).
  v += (dt * b.inv_mass[i]) * (gravity == Vec3{} ? f.force : f.force + b.mass[i] * gravity);
  w += (dt * b.inv_inertia[i]) * f.torque;
  x += dt * v;
}

// One step of body i whose position x, velocity v and spin w are held apart from the store.
inline void integrateBody(BodyStore& b, std::size_t i, double dt, const Vec3& gravity, Vec3& x, Vec3& v, Vec3& w) {
  advanceMotion(b, i, dt, gravity, x, v, w);
  if (b.rotates[i]) b.orientation[i] = advanceOrientation(b.orientation[i], w, dt);
}

inline void integrateBody(BodyStore& b, std::size_t i, double dt, const Vec3& gravity) {
  integrateBody(b, i, dt, gravity, b.position[i], b.velocity[i], b.angular_velocity[i]);
}

}  // namespace triax
