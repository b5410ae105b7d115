#pragma once
// The reference's physics, one contact and one body at a time: docs/model.md written out a second
// time, plainly, apart from the engine's vector kernels (granular/src/kernels). It shares none of
// their code, only the body and model records. ReferenceSimulation is made of these functions,
// and the kernels' tests check every kernel against them: the one independent oracle.
#include <cstddef>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/Model.hpp"
#include "triax/granular/Walls.hpp"

namespace triax::reference {

// A sphere's state as a contact sees it.
struct Side {
  Vec3 position, velocity, spin;  // [m], [m/s], [rad/s]
  double radius = 0.0;            // [m]
};

// One contact as the law sees it: the unit normal towards body i, the overlap, the velocity of i
// relative to the other side at the contact point, each side's lever arm (the contact point in
// the middle of the overlap; 0 for a wall), the spin of i relative to the other side, and the
// contact's rolling radius R*.
struct PlainContact {
  Vec3 n;
  double overlap = 0.0;  // [m]
  Vec3 velocity;         // [m/s]
  double arm_i = 0.0, arm_j = 0.0;  // [m]
  Vec3 spin;                        // [rad/s]
  double rolling_radius = 0.0;      // [m]
};

struct PlainForce {
  Vec3 on_i;          // [N]; body j gets the opposite
  Vec3 tangential;    // its tangential part [N]
  double normal = 0;  // F_n >= 0 [N]
};

// Whether the spheres (the sphere and the plane, the cylinder) overlap, and the contact if so.
bool sphereContact(const Side& i, const Side& j, PlainContact& c);
bool planeContact(const Side& i, const PlaneWall& w, PlainContact& c);
bool cylinderContact(const Side& i, const CylinderWall& w, PlainContact& c);

// Hertz with its dashpot, then Cundall-Strack: s kept in the tangent plane and advanced by v_t
// dt_history, clipped to mu F_n / k_t, F_t = -k_t s - g_t' v_t capped at mu F_n, with
// g_t' = g_t / (1 + dt g_t M) and M the contact's mobility [1/kg].
PlainForce contactLaw(const ContactParams& p, double dt, const PlainContact& c, double mobility, double dt_history,
                      Vec3& s);

// Rolling resistance (Ai et al. 2011): theta kept in the tangent plane and advanced by the
// tangential part of the relative spin times dt_history, clipped to mu_r R* F_n / k_r with
// k_r = beta k_t R*^2; returns the torque on i: -k_r theta where it was clipped, else
// -k_r theta - C_r w_r with C_r = 2 eta_r sqrt(3.5 k_r / inv_inertia), inv_inertia = 1/I_i + 1/I_j
// [1/(kg m^2)] (no dashpot where it is 0).
Vec3 rollingTorque(const ContactParams& p, const PlainContact& c, double normal_force, double inv_inertia,
                   double dt_history, Vec3& theta);

// How fast a tangential force at the surface of a body changes its contact point's velocity,
// 1/m + r^2/I, for the scheme of the dashpot (contacts: the body's count at the last pass).
double mobilityOf(TangentialDamping scheme, double inv_mass, double inv_inertia, double radius, double contacts);

// One step of body i under its wrench: leap-frog v(t + dt/2) = v(t - dt/2) + dt (F/m + g),
// x(t + dt) = x(t) + dt v(t + dt/2), the spin alike with T/I, then an Euler step of
// dq/dt = (0, w) q / 2, normalised. Fixed bodies move on with their velocity and spin;
// non-rotating ones keep their spin.
void stepBody(BodyStore& b, std::size_t i, double dt, const Vec3& gravity);

}  // namespace triax::reference
