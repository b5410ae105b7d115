#pragma once
// The grain-grain contact loop, written twice: a portable scalar loop and an AVX-512 loop
// (8 pairs per vector). Both read per-body records packed once per step, walk a range of
// neighbour-list entries in order, and add each pair's force straight into both bodies'
// wrench records; the caller guarantees that no other thread touches those bodies meanwhile.
// Internal to the granular library.
#include <cstddef>
#include <cstdint>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/ContactLaw.hpp"

namespace triax::detail {

// Everything the contact law needs of a body's translation, one cache line.
struct alignas(64) KinematicRecord {
  double x, y, z, radius, vx, vy, vz, mobility;
};
// The spin, and in the spare slot the inverse moment of inertia, which the sweep reads here
// rather than from a stream of its own (the sweep waits on memory).
struct alignas(32) SpinRecord {
  double wx, wy, wz;
  double inv_inertia;  // [1/(kg m^2)], BodyStore::inv_inertia
};

struct PairRange {
  const std::uint32_t* owner;    // i of each entry
  const std::uint32_t* partner;  // j of each entry (j > i)
  double* sx;                    // tangential displacement of i relative to j, per entry [m]
  double* sy;
  double* sz;
  std::size_t begin, end;        // entries [begin, end)
};

struct PairContext {
  ContactParams law;
  double dt;          // [s]
  double dt_history;  // tangential increment time [s]
  const KinematicRecord* kin;
  const SpinRecord* spin;
  Wrench* wrench;  // the bodies' own records (BodyStore::wrench)
  std::uint32_t dummy;  // index of a padding kinematic record (far away, never touching) for unused lanes
};

void pairForcesPortable(const PairContext& c, const PairRange& r);
void pairForcesAvx512(const PairContext& c, const PairRange& r);
bool avx512Available();  // compiled in, supported by this CPU, and TRIAX_NO_AVX512 not set

}  // namespace triax::detail
