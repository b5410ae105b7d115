#pragma once
// Grain-wall contacts in batches: the body pass collects the geometry of up to kCapacity
// contacts (scalar, cheap), the law runs over the whole batch (portable, or AVX-512 eight
// contacts at a time: the law's chain of square roots, divisions and clips is what a
// contact-by-contact loop waits on), and the forces are then applied in collection order, so
// the sums do not depend on the law's loop. Internal to the granular library.
#include <cstddef>
#include <cstdint>

#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/Vec3.hpp"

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

  bool full() const { return size == kCapacity; }
  // Appends a contact; returns its lane.
  std::size_t add(const ContactInput& in, const Vec3& s) {
    const std::size_t k = size++;
    nx[k] = in.normal.x, ny[k] = in.normal.y, nz[k] = in.normal.z, overlap[k] = in.overlap;
    vx[k] = in.velocity.x, vy[k] = in.velocity.y, vz[k] = in.velocity.z, mobility[k] = in.mobility;
    sx[k] = s.x, sy[k] = s.y, sz[k] = s.z;
    return k;
  }
};

// evaluateContact for every contact of the batch.
void wallLawPortable(const ContactParams& law, double dt, double dt_history, WallContactBatch& batch);
void wallLawAvx512(const ContactParams& law, double dt, double dt_history, WallContactBatch& batch);

}  // namespace triax::detail
