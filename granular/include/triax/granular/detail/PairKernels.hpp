#pragma once
// What the grain-grain contact loop (KernelSet::pair_forces) reads and writes: per-body records
// packed once per step, and a range of neighbour-list entries, walked in order, each pair's
// force added straight into both bodies' wrench records (the caller guarantees that no other
// thread touches those bodies meanwhile). Internal to the granular library.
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
  // Rolling angle of i relative to j, per entry [rad]: read and written where the law rolls
  // (ContactParams::rolls), not touched (may be null) where it does not.
  double* rx = nullptr;
  double* ry = nullptr;
  double* rz = nullptr;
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

}  // namespace triax::detail
