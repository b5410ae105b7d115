#pragma once
// Verlet neighbour list with a skin, built on a cell grid, with contact histories.
//
// Layout. The list is a half list in compressed-row (CSR) form over storage indices:
// the partners of body i are partners[offsets[i] .. offsets[i+1]), all j > i, ascending, and
// owners[e] = i repeats the row of each entry so a loop can run over entries alone.
// history_x/y/z[e] is the tangential displacement of i relative to j for entry e [m], one
// array per component so a vector loop loads eight entries at once.
//
// Ordering. A build re-sorts the bodies into cell order, z slowest, then by id inside a cell,
// and returns the order so the owner can re-sort its own per-body arrays. The cell edge is at least the largest
// interaction range 2 r_max + skin, so the z layers of cells ("slabs") have the property the
// threaded force loop relies on: a pair (i < j) has j in the slab of i or in the next one.
// Slabs depend on the geometry only, never on the thread count.
//
// Rebuild rule. The list holds every pair closer than r_i + r_j + skin at build time. It
// stays complete while no body has moved more than skin/2 since the build (buildPositions());
// the owner checks that and rebuilds. Histories are keyed by the ids of the pair, so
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

// A list as it stands, for checkpoints (NeighborList::saved / restore).
struct NeighborListState {
  std::vector<std::uint32_t> offsets, partners, owners, slab_begin;
  std::vector<double> history_x, history_y, history_z;
  std::vector<Vec3> build_position;
};

class NeighborList {
 public:
  std::vector<std::uint32_t> offsets;   // size N + 1
  std::vector<std::uint32_t> partners;  // storage index of j, ascending per row
  std::vector<std::uint32_t> owners;    // storage index of i, per entry
  std::vector<double> history_x, history_y, history_z;  // per entry [m]

  Vec3 history(std::size_t e) const { return {history_x[e], history_y[e], history_z[e]}; }
  void setHistory(std::size_t e, const Vec3& s) { history_x[e] = s.x; history_y[e] = s.y; history_z[e] = s.z; }
  std::size_t entryCount() const { return partners.size(); }
  // Entries of the bodies of slab k.
  std::size_t slabEntryBegin(std::size_t k) const { return offsets[slab_begin_[k]]; }
  std::size_t slabEntryEnd(std::size_t k) const { return offsets[slab_begin_[k + 1]]; }

  // Re-sorts the bodies into cell order and lists all pairs; returns the order applied
  // (new index k held old index order[k]). Histories of pairs still listed are kept.
  std::vector<std::uint32_t> build(BodyStore& bodies, double skin, int threads = 1);

  std::size_t slabCount() const { return slab_begin_.size() - 1; }
  std::uint32_t slabBegin(std::size_t k) const { return slab_begin_[k]; }
  std::uint32_t slabEnd(std::size_t k) const { return slab_begin_[k + 1]; }
  std::size_t builds() const { return builds_; }

  // Positions at the last build, in the current storage order [m].
  const std::vector<Vec3>& buildPositions() const { return build_position_; }

  // The non-zero histories, in the id frame.
  std::vector<PairHistory> exportHistories(std::span<const std::int64_t> ids) const;
  // Replaces histories by the given ones (pairs not listed are ignored: they are too far).
  void importHistories(std::span<const std::int64_t> ids, std::span<const PairHistory> h);

  NeighborListState saved() const;
  // The list exactly as saved, for `bodies` bodies; throws InputError if it is not consistent.
  void restore(NeighborListState state, std::size_t bodies);

 private:
  std::vector<std::uint32_t> slab_begin_{0, 0};
  std::vector<Vec3> build_position_;
  std::size_t builds_ = 0;
};

}  // namespace triax
