#pragma once
// Small systems the physics tests share.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Membrane.hpp"
#include "triax/formats/PackingFile.hpp"
#include "triax/granular/ReferenceContacts.hpp"
#include "triax/granular/Simulation.hpp"
#include "triax/granular/detail/KernelSet.hpp"

namespace triax::test {

constexpr double kDensity = 7500.0;   // the paper's grains [kg/m^3]
constexpr double kRadius = 0.45e-3;   // mean grain radius [m]

inline SphereSpec sphere(std::int64_t id, Vec3 position, double radius, Vec3 velocity = {}, Vec3 spin = {}) {
  SphereSpec s;
  s.id = id;
  s.position = position;
  s.radius = radius;
  s.density = kDensity;
  s.velocity = velocity;
  s.angular_velocity = spin;
  return s;
}

inline const Packing& benchmarkPacking() {
  static const Packing p = readPacking(std::string(TRIAX_TEST_DATA) + "/packing-27000.txt");
  return p;
}

// The lowest grains of the benchmark packing, wholly below top_z, in their cylinder with a
// fixed bottom plane and a top plane at top_z moving down at top_speed.
inline PackedSystem lowerPacking(double top_z, double top_speed, const Model& base = Model{}) {
  return makePackedSystem(benchmarkPacking(), base, kDensity, top_speed, top_z);
}

// The instruction sets this build and CPU run the loops with (KernelTarget.hpp).
inline std::vector<KernelTarget> availableKernels() { return supportedKernelTargets(); }
inline const char* kernelName(KernelTarget k) { return kernelTargetName(k); }

// One contact's input to the law: unit normal towards i, overlap [m], velocity of i relative to
// the other side at the contact point [m/s], mobility of the dashpot [1/kg].
struct LawInput {
  Vec3 normal;
  double overlap;
  Vec3 velocity;
  double mobility;
};

// The law of the loops for `target` on one contact (a batch of one).
inline reference::PlainForce kernelLaw(KernelTarget target, const ContactParams& p, double dt, double dt_history,
                                       const LawInput& in, Vec3& s) {
  detail::ContactBatch b;
  b.size = 1;
  b.nx[0] = in.normal.x, b.ny[0] = in.normal.y, b.nz[0] = in.normal.z, b.overlap[0] = in.overlap;
  b.vx[0] = in.velocity.x, b.vy[0] = in.velocity.y, b.vz[0] = in.velocity.z, b.mobility[0] = in.mobility;
  b.sx[0] = s.x, b.sy[0] = s.y, b.sz[0] = s.z;
  detail::kernelSet(target).contact_law(p, dt, dt_history, b);
  s = {b.sx[0], b.sy[0], b.sz[0]};
  const Vec3 ft{b.ftx[0], b.fty[0], b.ftz[0]};
  return {b.fn[0] * in.normal + ft, ft, b.fn[0]};
}

// The reference's law on the same contact.
inline reference::PlainForce referenceLaw(const ContactParams& p, double dt, double dt_history, const LawInput& in,
                                          Vec3& s) {
  reference::PlainContact c;
  c.n = in.normal, c.overlap = in.overlap, c.velocity = in.velocity;
  return reference::contactLaw(p, dt, c, in.mobility, dt_history, s);
}

// A body's state from the loops' packed records, as the reference's contacts take it.
inline reference::Side sideOf(const detail::KinematicRecord& k, const detail::SpinRecord& s) {
  return {{k.x, k.y, k.z}, {k.vx, k.vy, k.vz}, {s.wx, s.wy, s.wz}, k.radius};
}

// The walls a body may touch, as the integration sweep flags them: bit w for plane w (the
// centre less than a radius above it), detail::kCylinderBit for the cylinder (less than a
// radius from it, or thicker than it).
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

// A membrane (R = 4 mm, `height` high, from z = 0) whose end rings are fixed nodes carried by
// plane 0 (bottom) and plane 1 (top), as bodies with their carrier per node.
struct CarriedMembrane {
  CylindricalMembrane lattice;
  BodyStore bodies;
  std::vector<int> carried_by;
};
inline CarriedMembrane carriedMembrane(const MembraneParams& params, double height) {
  CarriedMembrane out{makeCylindricalMembrane(params, 4e-3, 0.0, height, 0.0, 0.0, 0, 0), {}, {}};
  const CylindricalMembrane& c = out.lattice;
  out.carried_by.assign(c.nodes.size(), -1);
  for (std::size_t k = 0; k < c.nodes.size(); ++k) {
    SphereSpec s = c.nodes[k];
    const int ring = static_cast<int>(k) / c.nodes_per_ring;
    if (ring == 0 || ring == c.rings - 1) {
      s.fixed = true;
      out.carried_by[k] = ring == 0 ? 0 : 1;
    }
    out.bodies.add(s);
  }
  return out;
}

// A fixed sphere resting on the plane z = 0 with the given overlap.
inline BodyStore sphereOnFloor(double overlap) {
  BodyStore b;
  SphereSpec s = sphere(1, {0, 0, kRadius - overlap}, kRadius);
  s.fixed = true;
  b.add(s);
  return b;
}

inline double sphereMass(double radius) { return kDensity * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius; }

}  // namespace triax::test
