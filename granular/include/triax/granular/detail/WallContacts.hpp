#pragma once
// Grain-wall contacts in batches, one wall at a time: the body pass finds the bodies of a block
// that may touch a wall (the sweep's screen), collects the geometry of up to kCapacity contacts
// of one wall with them in body order (portable, or AVX-512 eight bodies at a time, the same
// operations in the same order: bitwise equal), the law runs over the whole batch (portable, or
// AVX-512 eight contacts at a time: the law's chain of square roots, divisions and clips is what
// a contact-by-contact loop waits on), and the forces are then applied in collection order, so
// the sums do not depend on the law's loop. Internal to the granular library.
#include <cstddef>
#include <cstdint>

#include "triax/granular/ContactGeometry.hpp"
#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/Vec3.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax::detail {

struct WallContactBatch {
  static constexpr std::size_t kCapacity = 64;
  std::size_t size = 0;
  // In: the contact geometry (ContactInput), lane by lane.
  alignas(64) double nx[kCapacity], ny[kCapacity], nz[kCapacity], overlap[kCapacity];
  alignas(64) double vx[kCapacity], vy[kCapacity], vz[kCapacity], mobility[kCapacity];
  // In and out: the tangential displacement [m].
  alignas(64) double sx[kCapacity], sy[kCapacity], sz[kCapacity];
  // Out: the normal force and the tangential force [N].
  alignas(64) double fn[kCapacity], ftx[kCapacity], fty[kCapacity], ftz[kCapacity];
  // Where the force goes: the body (storage index) and its lever arm to the contact point [m].
  alignas(64) double lever[kCapacity];
  alignas(64) std::uint32_t body[kCapacity];

  // Room for the eight contacts a vector collection may add.
  bool hasRoomForEight() const { return size + 8 <= kCapacity; }
  // Appends a contact; returns its lane.
  std::size_t add(const ContactInput& in, const Vec3& s) {
    const std::size_t k = size++;
    nx[k] = in.normal.x, ny[k] = in.normal.y, nz[k] = in.normal.z, overlap[k] = in.overlap;
    vx[k] = in.velocity.x, vy[k] = in.velocity.y, vz[k] = in.velocity.z, mobility[k] = in.mobility;
    sx[k] = s.x, sy[k] = s.y, sz[k] = s.z;
    return k;
  }
  // Appends a body's contact with a wall (tangential displacement left to the caller).
  void add(std::uint32_t i, const Touch& t, double body_mobility) {
    const std::size_t k = add({t.input.normal, t.input.overlap, t.input.velocity, body_mobility}, {});
    body[k] = i, lever[k] = t.lever_i;
  }
};

inline SphereKinematics kinematicsOf(const KinematicRecord& k, const SpinRecord& s) {
  return {{k.x, k.y, k.z}, {k.vx, k.vy, k.vz}, {s.wx, s.wy, s.wz}, k.radius};
}

// The bodies of a block that may touch a wall, in body order, with their screen bits
// (Integration.hpp's near: bit w plane w, kCylinderBit the cylinder), and their packed records.
struct WallCandidates {
  const KinematicRecord* kin;
  const SpinRecord* spin;
  const std::uint32_t* body;
  const std::uint32_t* near;
  std::size_t count;
};

// The collection, written twice like the contact loop (WallCollectPortable.cpp,
// WallCollectAvx512.cpp).
struct WallCollector {
  // Writes each body i of [begin, end) with near[i] != 0 and touches_walls[i] to body[], its
  // near bits to bits[]; returns how many. Both need room for end - begin + 8.
  std::size_t (*findCandidates)(const std::uint16_t* near, const std::uint8_t* touches_walls, std::size_t begin,
                                std::size_t end, std::uint32_t* body, std::uint32_t* bits);
  // Appends to the batch the contacts of the plane (screen bit `bit`) or the cylinder with the
  // candidates from `first` on, in order, while the batch has room for eight more; returns the
  // first candidate not looked at.
  std::size_t (*collectPlane)(const WallCandidates& c, std::size_t first, const PlaneWall& wall, std::uint32_t bit,
                              WallContactBatch& batch);
  std::size_t (*collectCylinder)(const WallCandidates& c, std::size_t first, const CylinderWall& wall,
                                 WallContactBatch& batch);
  // After the law: each contact's force, torque and count into its body's wrench, and its force
  // and torque about `reference` out of the wall's load, in batch order.
  void (*applyForces)(const WallContactBatch& batch, const KinematicRecord* kin, Wrench* wrench, const Vec3& reference,
                      WallLoad& load);
};
const WallCollector& portableWallCollector();
const WallCollector& avx512WallCollector();  // the portable one where built without AVX-512

// evaluateContact for every contact of the batch.
void wallLawPortable(const ContactParams& law, double dt, double dt_history, WallContactBatch& batch);
void wallLawAvx512(const ContactParams& law, double dt, double dt_history, WallContactBatch& batch);

}  // namespace triax::detail
