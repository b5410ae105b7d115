#pragma once
// Verlet neighbour list with a skin, built on a cell grid, with contact histories.
//
// Layout. The list is a half list in compressed-row (CSR) form over storage indices:
// the partners of body i are partners[offsets[i] .. offsets[i+1]), all j > i, ascending.
// history[e] is the tangential displacement of i relative to j for entry e [m].
//
// Ordering. A build re-sorts the bodies (and any per-body arrays handed to it) into cell
// order, z slowest, then by id inside a cell. The cell edge is at least the largest
// interaction range 2 r_max + skin, so the z layers of cells ("slabs") have the property the
// threaded force loop relies on: a pair (i < j) has j in the slab of i or in the next one.
// Slabs depend on the geometry only, never on the thread count.
//
// Rebuild rule. The list holds every pair closer than r_i + r_j + skin at build time. It
// stays complete while no body has moved more than skin/2 since the build; the owner checks
// that with maxDisplacement2() and rebuilds. Histories are keyed by the ids of the pair, so
// they survive rebuilds and re-sorting. Pairs of one exclusion group are never listed.
#include <cstdint>
#include <span>
#include <vector>

#include "triax/granular/BodyStore.hpp"

namespace triax {

// One live tangential history, in the id frame: s of body id_a relative to id_b, id_a < id_b.
struct PairHistory {
  std::int64_t id_a = 0, id_b = 0;
  Vec3 displacement;
};

class NeighborList {
 public:
  std::vector<std::uint32_t> offsets;   // size N + 1
  std::vector<std::uint32_t> partners;  // storage index of j, ascending per row
  std::vector<Vec3> history;            // per entry

  // Re-sorts bodies and per_body (each of size N) into cell order and lists all pairs.
  // Histories of pairs that are still listed are kept.
  void build(BodyStore& bodies, double skin, std::span<std::vector<Vec3>* const> per_body);

  std::size_t slabCount() const { return slab_begin_.size() - 1; }
  std::uint32_t slabBegin(std::size_t k) const { return slab_begin_[k]; }
  std::uint32_t slabEnd(std::size_t k) const { return slab_begin_[k + 1]; }
  std::size_t builds() const { return builds_; }

  // Largest squared displacement of any body since the last build [m^2].
  double maxDisplacement2(std::span<const Vec3> positions) const;

  // The non-zero histories, in the id frame.
  std::vector<PairHistory> exportHistories(std::span<const std::int64_t> ids) const;
  // Replaces histories by the given ones (pairs not listed are ignored: they are too far).
  void importHistories(std::span<const std::int64_t> ids, std::span<const PairHistory> h);

 private:
  std::vector<std::uint32_t> slab_begin_{0, 0};
  std::vector<Vec3> build_position_;
  std::size_t builds_ = 0;
};

}  // namespace triax
