#pragma once
// The sweep of the body pass over a range of bodies: per body, the damping mobility from the
// contact count of the pass that is ending, one step of docs/model.md's "Time integration"
// (leap-frog translation and spin, an Euler step of the orientation), the displacement since
// the contact list was last made, a cleared wrench and the walls it may touch. The body's
// position, radius, velocity and spin are read from and written to the packed records of the
// contact loop (during a run they are the only current copy; Simulation brings the BodyStore's
// up to date on demand), its orientation to one array per component (OrientationArrays,
// likewise). The loop is KernelSet::integrate (src/kernels/Integration-inl.hpp). Internal to the
// granular library.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Model.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax::detail {

// A squared displacement since the list was made [m^2] at or above this, or NaN, marks a body
// whose state has blown up: one comparison catches a non-finite position and velocity alike.
inline constexpr double kBlownUpDisplacement2 = 1e300;

struct IntegrationSweep {
  double moved2 = 0.0;               // largest squared displacement from listed_at [m^2], of
                                     // the bodies checked (SweepContext::unchecked_speed2)
  double speed2 = 0.0;               // largest squared speed after the step [m^2/s^2]
  std::size_t first_bad = SIZE_MAX;  // first body whose position became non-finite (or absurd)
};

// The walls, for a cheap test of which ones a body may touch after its step.
struct WallScreen {
  const PlaneWall* planes = nullptr;
  std::size_t plane_count = 0;
  const CylinderWall* cylinder = nullptr;  // null: none
};

// The bodies' orientations during a run, one array per quaternion component: the vector sweep
// loads and stores them eight bodies at a time without transposes.
struct OrientationArrays {
  std::vector<double> w, x, y, z;
  void resize(std::size_t n) { w.resize(n), x.resize(n), y.resize(n), z.resize(n); }
  Quaternion get(std::size_t i) const { return {w[i], x[i], y[i], z[i]}; }
  void set(std::size_t i, const Quaternion& q) { w[i] = q.w, x[i] = q.x, y[i] = q.y, z[i] = q.z; }
};

// Bit w of near[i]: body i overlaps plane w after the step; the bit after the planes': it
// overlaps the cylinder.
constexpr std::uint16_t kCylinderBit = 1u << kMaxPlanes;
static_assert(kMaxPlanes < 16, "the wall flags are 16 bits");

struct SweepContext {
  bool move = true;           // false: no integration step (the first force pass)
  double dt = 0.0;            // [s]
  Vec3 gravity;               // [m/s^2]
  const Vec3* listed_at = nullptr;  // positions when the contact list was last made, per body
  WallScreen walls;
  TangentialDamping scheme = TangentialDamping::ImplicitNetwork;
  std::uint16_t* near = nullptr;   // out, per body: screenWalls
  KinematicRecord* kin = nullptr;  // in and out, per body
  SpinRecord* spin = nullptr;      // in and out, per body
  OrientationArrays* orientation = nullptr;  // in and out, per body
  // Bodies whose squared speed after the step is at most this have not moved far enough from
  // listed_at to matter (the caller's bound): their displacement is left out of moved2 and
  // listed_at is not read for them (the vector sweep decides per eight bodies). Negative: every
  // body is checked.
  double unchecked_speed2 = -1.0;  // [m^2/s^2]
};

// The records of the contact loop for body i (its position, radius, velocity, mobility; spin
// and inverse inertia).
inline void packRecords(const BodyStore& b, std::size_t i, double mobility, KinematicRecord& kin, SpinRecord& spin) {
  const Vec3 &x = b.position[i], &v = b.velocity[i], &w = b.angular_velocity[i];
  kin = {x.x, x.y, x.z, b.radius[i], v.x, v.y, v.z, mobility};
  spin = {w.x, w.y, w.z, b.inv_inertia[i]};
}

}  // namespace triax::detail
