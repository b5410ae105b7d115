#pragma once
// A rank's window of a job of several ranks (Decomposition.hpp): every rank's part since the last
// rebuild, where this rank's bodies start in the job's storage order, and which of them it owns.
// And the transfers of the rank domain (RankDomain.hpp) that are not the step's: a saved state cut
// to a rank's window, the windows' states gathered to rank 0, and the rows of a rebuild between
// the ranks. Internal to the granular library.
#include <cstddef>
#include <cstdint>
#include <span>
#include <tuple>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/NeighborList.hpp"
#include "triax/granular/StateFields.hpp"
#include "triax/granular/WallRows.hpp"
#include "triax/granular/Decomposition.hpp"
#include "triax/granular/RankLink.hpp"
#include "triax/granular/SimulationState.hpp"

namespace triax::detail {

struct RankWindow {
  std::vector<RankPart> parts;                 // every rank's part since the last rebuild
  std::uint64_t first_index = 0;               // job storage index of local body 0
  std::size_t owned_begin = 0, owned_end = 0;  // local indices of the bodies this rank owns
};

// `state` (the job's, as one rank saved it) cut to the window of rank `rank` of `ranks`, as the
// distributed rebuild that made the saved list left it (parts planned on its slabs' body counts,
// in blocks of `block` bodies); returns that window.
RankWindow cutToWindow(SimulationState& state, int rank, int ranks, std::size_t block);

// The job's state on rank 0, as one rank's Simulation::state() gives it (the others get an empty
// one), from each rank's `local` state (its window's, as state() would give it there): the owned
// rows of every rank in rank order. Collective.
SimulationState gatherJobState(const SimulationState& local, const RankWindow& window, RankLink& link);

// Every body of the job in its storage order on rank 0 (the others get an empty store), from each
// rank's owned rows of `local`. Collective.
BodyStore gatherJobBodies(const BodyStore& local, const RankWindow& window, RankLink& link);

// A rank's bodies at a rebuild, in per-body rows (BodyRows.hpp): what each takes to the rank
// whose window holds it.
struct TravellingRows {
  BodyStore bodies;
  WallRows walls;
  std::vector<double> mobility;            // the damping mobility of this step (KinematicRecord)
  std::vector<std::uint64_t> old_index;    // its job storage index before the rebuild
  std::vector<std::uint8_t> row_deferred;  // its row's contacts wait for the new list
};

// What a rebuild brings a rank: the rows of its new window from every rank, in rank order, and
// the pair histories the others sent it.
struct ArrivedRows {
  TravellingRows rows;
  std::vector<PairHistory> pairs;
};

// Rows rows_to[q] of `departing` to rank q with the histories pairs_to[q] (this rank's own rows
// stay, as a message would bring them), and this rank's from every rank; `planes` sets of wall
// columns. Collective.
ArrivedRows exchangeRows(RankLink& link, const TravellingRows& departing,
                         std::span<const std::vector<std::uint32_t>> rows_to,
                         std::span<const std::vector<PairHistory>> pairs_to, std::size_t planes);

}  // namespace triax::detail

namespace triax {
template <>
struct StateFields<detail::TravellingRows> {
  static constexpr auto fields() {
    using T = detail::TravellingRows;
    return std::tuple{StateField{"bodies", &T::bodies}, StateField{"walls", &T::walls},
                      StateField{"mobility", &T::mobility}, StateField{"old_index", &T::old_index},
                      StateField{"row_deferred", &T::row_deferred}};
  }
};
}  // namespace triax
