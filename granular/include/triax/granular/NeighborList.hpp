#pragma once
// Verlet neighbour list with a skin, built on a cell grid, with contact histories, in two levels.
//
// Levels. A build on the cell grid lists the *candidates*: every pair closer than
// r_i + r_j + skin. From them the *contact list* keeps the pairs closer than
// r_i + r_j + contact_skin (contact_skin <= skin); the force loop walks only that one, so it
// spends nothing on the many listed pairs that are not touching. The contact list is remade
// from the candidates (a refresh: one pass over them, no sorting) whenever a body has moved more
// than contact_skin/2 since it was last made (listedPositions()), and the candidates are rebuilt
// on the grid only when a refresh could miss a pair: when some body has moved more than
// (skin - contact_skin)/2 since the build. A pair closer than r_i + r_j + contact_skin at a
// refresh was closer than r_i + r_j + contact_skin + 2 (skin - contact_skin)/2 = r_i + r_j + skin
// at the build, so it is a candidate; a pair not in the contact list cannot touch before some
// body has moved contact_skin/2.
//
// Layout. The contact list is a half list in compressed-row (CSR) form over storage indices:
// the partners of body i are partners[offsets[i] .. offsets[i+1]), all j > i, ascending, and
// owners[e] = i repeats the row of each entry so a loop can run over entries alone.
// history_x/y/z[e] is the tangential displacement of i relative to j for entry e [m], one
// array per component so a vector loop loads eight entries at once; rolling_x/y/z[e] the
// rolling angle of i relative to j [rad] (ContactLaw.hpp; zeros without rolling resistance). The candidates have the
// same row form (without owners or histories).
//
// Ordering. A build re-sorts the bodies into cell order, z slowest, then by id inside a cell,
// and returns the order so the owner can re-sort its own per-body arrays (a refresh keeps the
// order). The cell edge is at least the largest interaction range 2 r_max + skin, so the z
// layers of cells ("slabs") have the property the threaded force loop relies on: a pair (i < j)
// has j in the slab of i or in the next one. Slabs depend on the geometry only, never on the
// thread count.
//
// Histories are keyed by the ids of the pair, so they survive refreshes, rebuilds and re-sorting.
// Pairs of one exclusion group are never listed.
#include <cstdint>
#include <cstddef>
#include <span>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "triax/granular/BodyRows.hpp"
#include "triax/granular/BodyStore.hpp"
#include "triax/granular/StateFields.hpp"

namespace triax {

// A contact's histories, of one body relative to the other: the tangential displacement [m] and
// the rolling angle [rad]. Seen from the other body, both change sign; a zero angle stays +0
// (0 - a), as the list holds it where no law rolls (the tangential law rewrites every zero).
struct ContactHistory {
  Vec3 displacement, rolling;
  ContactHistory operator-() const { return {-displacement, Vec3{} - rolling}; }
  bool operator==(const ContactHistory&) const = default;
};

// One live contact's histories, in the id frame: of body id_a relative to id_b, id_a < id_b.
struct PairHistory {
  std::int64_t id_a = 0, id_b = 0;
  Vec3 displacement;
  Vec3 rolling;
};

// Histories keyed by the ids of their pair, for a list made on bodies that came from elsewhere
// (another rank's list).
class PairHistoryTable {
 public:
  void insert(const PairHistory& h);  // in the id frame; a pair given twice keeps the last
  // The histories of body id_a relative to id_b (either order of the ids), zero where none are held.
  ContactHistory find(std::int64_t id_a, std::int64_t id_b) const;
  std::size_t size() const { return map_.size(); }

 private:
  struct KeyHash {
    std::size_t operator()(const std::pair<std::int64_t, std::int64_t>& k) const;
  };
  std::unordered_map<std::pair<std::int64_t, std::int64_t>, ContactHistory, KeyHash> map_;
};

// Where a rank's build (NeighborList::buildWindow) finds its pairs' histories: a pair that the
// list it replaces held in the rows [rows_begin, rows_end) (that rank's own rows then) by its
// bodies' indices in that list (old_index, per body of the build; kNotListed for a body the list
// did not hold; may be empty where the row range is), every other pair in `received` by ids (none
// where null). A one-rank build passes its sort's order and every old row.
struct HistorySource {
  static constexpr std::uint32_t kNotListed = UINT32_MAX;
  std::span<const std::uint32_t> old_index;
  std::size_t rows_begin = 0, rows_end = 0;
  const PairHistoryTable* received = nullptr;
};

// The cell grid of a build: cubic cells of edge at least 2 r_max + skin over the bodies' box,
// numbered x fastest, z slowest; a z layer of cells is a slab. Made from the box alone, so the
// ranks of a job that agree on the box agree on every body's cell.
struct CellGrid {
  Vec3 origin;
  double edge = 1.0;  // [m]
  std::int64_t nx = 1, ny = 1, nz = 1;

  // The grid over bodies within [lo, hi] of largest radius r_max [m], `count` of them.
  static CellGrid spanning(const Vec3& lo, const Vec3& hi, double r_max, std::size_t count, double skin);
  // The grid a one-rank build makes over `bodies` (their box and largest radius).
  static CellGrid over(const BodyStore& bodies, double skin);
  std::int64_t cellOf(const Vec3& p) const;  // positions outside go to the nearest cell
};

// The part of the job's list one rank builds: bodies of the grid's slabs [first_slab,
// first_slab + slab_count) (the lowest of them may hold only its top bodies), the rows of the
// bodies of the list's slabs [row_slab_begin, row_slab_end) alone (counted from first_slab), and
// of those the pairs with a body in [owned_begin, owned_end) (local indices) alone.
struct ListWindow {
  std::int64_t first_slab = 0, slab_count = 1;
  std::int64_t row_slab_begin = 0, row_slab_end = 1;
  std::size_t owned_begin = 0, owned_end = SIZE_MAX;
};

// The list's per-body columns (BodyRows.hpp), in storage order.
struct ListBodyRows {
  std::vector<Vec3> build_position;   // at the candidates' build [m]
  std::vector<Vec3> listed_position;  // when the contact list was last made [m]
  bool operator==(const ListBodyRows&) const = default;
};

template <>
struct StateFields<ListBodyRows> {
  static constexpr auto fields() {
    return std::tuple{StateField{"build_position", &ListBodyRows::build_position},
                      StateField{"listed_position", &ListBodyRows::listed_position}};
  }
};

// A list as it stands, for checkpoints (NeighborList::state / restore).
struct NeighborListState {
  std::vector<std::uint32_t> offsets, partners, owners, slab_begin;
  std::vector<double> history_x, history_y, history_z;
  std::vector<double> rolling_x, rolling_y, rolling_z;
  std::vector<std::uint32_t> candidate_offsets, candidate_partners;
  ListBodyRows body_rows;
  bool operator==(const NeighborListState&) const = default;
};

class NeighborList {
 public:
  std::vector<std::uint32_t> offsets;   // size N + 1
  std::vector<std::uint32_t> partners;  // storage index of j, ascending per row
  std::vector<std::uint32_t> owners;    // storage index of i, per entry
  std::vector<double> history_x, history_y, history_z;  // per entry [m]
  std::vector<double> rolling_x, rolling_y, rolling_z;  // per entry [rad]

  Vec3 history(std::size_t e) const { return {history_x[e], history_y[e], history_z[e]}; }
  void setHistory(std::size_t e, const Vec3& s) { history_x[e] = s.x; history_y[e] = s.y; history_z[e] = s.z; }
  Vec3 rolling(std::size_t e) const { return {rolling_x[e], rolling_y[e], rolling_z[e]}; }
  void setRolling(std::size_t e, const Vec3& a) { rolling_x[e] = a.x; rolling_y[e] = a.y; rolling_z[e] = a.z; }
  ContactHistory histories(std::size_t e) const { return {history(e), rolling(e)}; }
  void setHistories(std::size_t e, const ContactHistory& h) { setHistory(e, h.displacement), setRolling(e, h.rolling); }
  std::size_t entryCount() const { return partners.size(); }
  // Entries of the bodies of slab k.
  std::size_t slabEntryBegin(std::size_t k) const { return offsets[slab_begin_[k]]; }
  std::size_t slabEntryEnd(std::size_t k) const { return offsets[slab_begin_[k + 1]]; }

  // Re-sorts the bodies into cell order, lists the candidates and makes the contact list;
  // returns the order applied (new index k held old index order[k]). Histories of pairs still
  // listed are kept. Requires 0 <= contact_skin <= skin [m].
  std::vector<std::uint32_t> build(BodyStore& bodies, double skin, double contact_skin, int threads = 1);
  // The same build where the caller has put the bodies into cell order on `grid` (over them:
  // CellGrid::over) by `order`, from the order of the list it replaces.
  void buildSorted(const BodyStore& bodies, const CellGrid& grid, std::span<const std::uint32_t> order, double skin,
                   double contact_skin, int threads = 1);

  // The order a build sorts bodies into on `grid`: cell, then id.
  static std::vector<std::uint32_t> cellOrder(const BodyStore& bodies, const CellGrid& grid);
  // A build of one rank's part (ListWindow) on the job's grid: `bodies` are in cell order
  // already, and the histories come from `histories`. Requires 0 <= contact_skin <= skin [m].
  void buildWindow(const BodyStore& bodies, const CellGrid& grid, const ListWindow& window,
                   const HistorySource& histories, double skin, double contact_skin, int threads = 1);

  // Remakes the contact list from the candidates at the bodies' current positions (same
  // storage order as the build), keeping histories; returns false, changing nothing, where the
  // candidates may miss a pair (a body moved more than (skin - contact_skin)/2 since the
  // build): then the caller builds.
  bool refresh(const BodyStore& bodies, int threads = 1);
  // The same where the caller knows the largest squared displacement since the build over every
  // body of the job [m^2] (a rank sees its own).
  bool refresh(const BodyStore& bodies, double moved2_since_build, int threads = 1);
  // Largest squared displacement since the build of bodies [begin, end) [m^2].
  double buildDisplacement2(const BodyStore& bodies, std::size_t begin, std::size_t end, int threads = 1) const;

  std::size_t slabCount() const { return slab_begin_.size() - 1; }
  std::uint32_t slabBegin(std::size_t k) const { return slab_begin_[k]; }
  std::uint32_t slabEnd(std::size_t k) const { return slab_begin_[k + 1]; }
  std::size_t builds() const { return builds_; }
  std::size_t refreshes() const { return refreshes_; }
  std::size_t candidateCount() const { return candidate_partners_.size(); }

  // Positions when the contact list was last made (build or refresh), in storage order [m]:
  // the list stays complete while no body is contact_skin/2 away from its own.
  const std::vector<Vec3>& listedPositions() const { return listed_position_; }
  double contactSkin() const { return contact_skin_; }

  // The non-zero histories, in the id frame (of the rows of bodies [row_begin, row_end) alone,
  // where given).
  std::vector<PairHistory> pairHistories(std::span<const std::int64_t> ids) const;
  std::vector<PairHistory> pairHistories(std::span<const std::int64_t> ids, std::size_t row_begin,
                                         std::size_t row_end) const;

  // The whole list as one value (what a checkpoint saves), as Simulation::state() is the whole
  // simulation's.
  NeighborListState state() const;
  // The list exactly as state() gave it, for `bodies` bodies and the skins it was made with [m]; throws
  // InputError if it is not consistent.
  void restore(NeighborListState state, std::size_t bodies, double skin, double contact_skin);
  // Throws InputError unless `state` is a list of `bodies` bodies as state() gives it.
  static void checkSaved(const NeighborListState& state, std::size_t bodies, double skin, double contact_skin);
  // One rank's part (ListWindow, local indices) of the job's list `job` (checkSaved), for the
  // job's bodies [begin, end): the list a rank's build on the job's grid makes (buildWindow).
  static NeighborListState windowOf(const NeighborListState& job, std::uint64_t begin, std::uint64_t end,
                                    const ListWindow& window);

 private:
  // Keeps the candidates closer than r_i + r_j + contact_skin_ as the contact list; histories
  // come as `histories` says, or, where it is null, from the list it replaces, on the same
  // bodies in the same order.
  void makeContactList(const BodyStore& bodies, int threads, const HistorySource* histories = nullptr);
  // The slabs and the candidates of bodies in cell order on `grid` (the others' rows empty).
  void listCandidates(const BodyStore& bodies, const CellGrid& grid, const ListWindow& window, int threads);
  void setSkins(double skin, double contact_skin);

  struct Rows {  // a contact list's arrays, kept to reuse their memory
    std::vector<std::uint32_t> offsets, partners;
    std::vector<double> x, y, z, rx, ry, rz;
  };
  Rows previous_;
  std::vector<std::uint32_t> kept_partners_;  // scratch of makeContactList

  std::vector<std::uint32_t> slab_begin_{0, 0};
  std::vector<std::uint32_t> candidate_offsets_, candidate_partners_;
  std::vector<Vec3> build_position_, listed_position_;
  double skin_ = 0.0, contact_skin_ = 0.0;
  std::size_t builds_ = 0, refreshes_ = 0;
};

}  // namespace triax
