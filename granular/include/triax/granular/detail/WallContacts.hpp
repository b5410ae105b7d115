#pragma once
// Contacts in batches: the contact loops collect up to kCapacity contacts' geometry (grain-grain
// pairs of a range of the neighbour list, or one wall's contacts with a block's bodies, in body
// order), the law runs over the whole batch (the law's chain of square roots, divisions and clips
// is what a contact-by-contact loop waits on), and the forces are then applied in collection
// order, so the sums do not depend on how many lanes the law ran at once. The loops are the
// kernels of KernelSet.hpp. Internal to the granular library.
#include <cstddef>
#include <cstdint>

#include "triax/granular/Vec3.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax::detail {

struct ContactBatch {
  // A multiple of every target's lane count, with room for a vector more than a loop fills.
  static constexpr std::size_t kCapacity = 64;
  static constexpr std::size_t kMaxLanes = 32;  // SVE's widest vector of doubles
  std::size_t size = 0;
  // In: the geometry, lane by lane: unit normal towards body i, overlap [m], velocity of i
  // relative to the other side at the contact point [m/s], mobility of the dashpot [1/kg].
  alignas(64) double nx[kCapacity] = {}, ny[kCapacity] = {}, nz[kCapacity] = {}, overlap[kCapacity] = {};
  alignas(64) double vx[kCapacity] = {}, vy[kCapacity] = {}, vz[kCapacity] = {}, mobility[kCapacity] = {};
  // In and out: the tangential displacement of i relative to the other side [m].
  alignas(64) double sx[kCapacity] = {}, sy[kCapacity] = {}, sz[kCapacity] = {};
  // Out: the normal force and the tangential force on i [N].
  alignas(64) double fn[kCapacity] = {}, ftx[kCapacity] = {}, fty[kCapacity] = {}, ftz[kCapacity] = {};
  // Where the force goes: body i and its lever arm to the contact point [m]; for a pair also
  // body j, its lever arm, and the pair's neighbour-list entry.
  alignas(64) double lever_i[kCapacity] = {}, lever_j[kCapacity] = {};
  alignas(64) std::uint32_t body[kCapacity] = {}, partner[kCapacity] = {}, entry[kCapacity] = {};

  bool hasRoomFor(std::size_t lanes) const { return size + lanes <= kCapacity; }
};

// The bodies of a block that may touch a wall, in body order, with their screen bits
// (Integration.hpp's near: bit w plane w, kCylinderBit the cylinder), and their packed records.
struct WallCandidates {
  const KinematicRecord* kin;
  const SpinRecord* spin;
  const std::uint32_t* body;
  const std::uint32_t* near;
  std::size_t count;
};

// Writes each body i of [begin, end) with near[i] != 0 and touches_walls[i] to body[], its near
// bits to bits[]; returns how many. Both need room for end - begin + 1.
inline std::size_t findWallCandidates(const std::uint16_t* near, const std::uint8_t* touches_walls, std::size_t begin,
                                      std::size_t end, std::uint32_t* body, std::uint32_t* bits) {
  std::size_t count = 0;
  for (std::size_t i = begin; i < end; ++i) {  // no branch per body: most are not on a wall
    body[count] = static_cast<std::uint32_t>(i), bits[count] = near[i];
    count += static_cast<std::size_t>(near[i] != 0 && touches_walls[i] != 0);
  }
  return count;
}

}  // namespace triax::detail
