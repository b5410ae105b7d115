#pragma once
// Contacts in batches: the contact loops collect up to kCapacity contacts' geometry (grain-grain
// pairs of a range of the neighbour list, or one wall's contacts with a block's bodies, in body
// order), the law runs over the whole batch (the law's chain of square roots, divisions and clips
// is what a contact-by-contact loop waits on), and the forces are then applied in collection
// order, so the sums do not depend on how many lanes the law ran at once. The loops are the
// kernels of KernelSet.hpp. Internal to the granular library.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <stdexcept>
#include <string>

#include "triax/granular/Vec3.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax::detail {

// TRIAX_BATCH_GUARD_SLOTS: the layout of a test build (tests/CMakeLists.txt, triax_tests_bounds):
// that many guard values after each of a batch's arrays, set when the batch is made and checked
// after every flush (ContactBatch::checkGuards). 0, the engine's build: no guards, no checks.
#ifndef TRIAX_BATCH_GUARD_SLOTS
#define TRIAX_BATCH_GUARD_SLOTS 0
#endif

// The widest vector of doubles of any target the kernels are built for on this architecture:
// AVX-512's 512 bits on x86, SVE's 2048 bits on ARM. Each kernel checks its own width against it
// (static_assert in src/kernels). No wider than needed: a batch lives on the stack of the
// contact loop, beside the records it streams through the first-level cache.
#if defined(__x86_64__) || defined(__i386__)
inline constexpr std::size_t kMaxLanes = 8;
#else
inline constexpr std::size_t kMaxLanes = 32;
#endif

// One array of a batch: a slot per contact, and kMaxLanes more that only the lanes of a vector
// past the last contact reach. A kernel stores into it a whole vector at a time, starting below
// the batch's capacity (hasRoomFor, and the law's loop over the batch's size), and a vector is at
// most kMaxLanes lanes: so every store lands inside the array, on any target and lane count, and
// whatever an instruction set's store does with lanes past a partial vector's end. The slots are
// not zeroed when a batch is made (one per block and per slab a step, 10 KiB each): the law
// zeroes the lanes it reads past the last contact (contactLaw).
template <class T, std::size_t kContacts>
struct BatchArray {
  static constexpr std::size_t kSlots = kContacts + kMaxLanes;
  alignas(64) T slot[kSlots];
#if TRIAX_BATCH_GUARD_SLOTS > 0
  static constexpr T kGuard = static_cast<T>(0x5eedfa11u);
  T guard[TRIAX_BATCH_GUARD_SLOTS];
  BatchArray() { std::fill(std::begin(guard), std::end(guard), kGuard); }
  bool guardIntact() const {
    return std::all_of(std::begin(guard), std::end(guard), [](T g) { return g == kGuard; });
  }
#endif
  operator T*() { return slot; }
  operator const T*() const { return slot; }
};

struct ContactBatch {
  // A batch's contacts: the loops fill it to at most kCapacity, a vector at a time. Each array
  // is 64 slots, the padding's included (512 bytes of doubles): the batch stays at 10 KiB of
  // the first-level cache, which it shares with the records the loop streams through (a
  // capacity of 64 and 72 slots misses that cache 4.6 % more often, as cachegrind models it).
  static constexpr std::size_t kCapacity = 64 - kMaxLanes;
  template <class T>
  using Array = BatchArray<T, kCapacity>;
  std::size_t size = 0;
  // In: the geometry, lane by lane: unit normal towards body i, overlap [m], velocity of i
  // relative to the other side at the contact point [m/s], mobility of the dashpot [1/kg].
  Array<double> nx, ny, nz, overlap;
  Array<double> vx, vy, vz, mobility;
  // In and out: the tangential displacement of i relative to the other side [m].
  Array<double> sx, sy, sz;
  // Out: the normal force and the tangential force on i [N].
  Array<double> fn, ftx, fty, ftz;
  // Where the force goes: body i and its lever arm to the contact point [m]; for a pair also
  // body j, its lever arm, and the pair's neighbour-list entry.
  Array<double> lever_i, lever_j;
  Array<std::uint32_t> body, partner, entry;

  bool hasRoomFor(std::size_t lanes) const { return size + lanes <= kCapacity; }

#if TRIAX_BATCH_GUARD_SLOTS > 0
  // Throws std::logic_error naming each array whose guard a store overwrote.
  void checkGuards() const {
    std::string broken;
    const auto check = [&](const char* name, bool intact) { broken += intact ? "" : std::string(" ") + name; };
    check("nx", nx.guardIntact()), check("ny", ny.guardIntact()), check("nz", nz.guardIntact());
    check("overlap", overlap.guardIntact()), check("vx", vx.guardIntact()), check("vy", vy.guardIntact());
    check("vz", vz.guardIntact()), check("mobility", mobility.guardIntact()), check("sx", sx.guardIntact());
    check("sy", sy.guardIntact()), check("sz", sz.guardIntact()), check("fn", fn.guardIntact());
    check("ftx", ftx.guardIntact()), check("fty", fty.guardIntact()), check("ftz", ftz.guardIntact());
    check("lever_i", lever_i.guardIntact()), check("lever_j", lever_j.guardIntact());
    check("body", body.guardIntact()), check("partner", partner.guardIntact()), check("entry", entry.guardIntact());
    if (!broken.empty()) throw std::logic_error("ContactBatch: a store wrote past the arrays" + broken);
  }
#else
  void checkGuards() const {}
#endif
};

// A batch's rolling resistance, beside its ContactBatch, lane for lane (kept apart so that a law
// without rolling resistance runs on the batch it ran on before).
struct RollingBatch {
  template <class T>
  using Array = ContactBatch::Array<T>;
  // In: the spin of i relative to the other side [rad/s], the rolling radius R* [m], the sum of
  // the inverse moments of inertia [1/(kg m^2)].
  Array<double> wx, wy, wz, radius, inv_inertia;
  // In and out: the rolling angle of i relative to the other side [rad].
  Array<double> ax, ay, az;
  // Out: the rolling torque on i [N m], and its limit mu_r R* F_n.
  Array<double> mx, my, mz, limit;

#if TRIAX_BATCH_GUARD_SLOTS > 0
  void checkGuards() const {
    std::string broken;
    const auto check = [&](const char* name, bool intact) { broken += intact ? "" : std::string(" ") + name; };
    check("wx", wx.guardIntact()), check("wy", wy.guardIntact()), check("wz", wz.guardIntact());
    check("radius", radius.guardIntact()), check("inv_inertia", inv_inertia.guardIntact());
    check("ax", ax.guardIntact()), check("ay", ay.guardIntact()), check("az", az.guardIntact());
    check("mx", mx.guardIntact()), check("my", my.guardIntact()), check("mz", mz.guardIntact());
    check("limit", limit.guardIntact());
    if (!broken.empty()) throw std::logic_error("RollingBatch: a store wrote past the arrays" + broken);
  }
#else
  void checkGuards() const {}
#endif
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
