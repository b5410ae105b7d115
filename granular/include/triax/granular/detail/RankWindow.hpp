#pragma once
// A rank's window of a job of several ranks (Decomposition.hpp): every rank's part since the last
// rebuild, where this rank's bodies start in the job's storage order, and which of them it owns.
// And the job's state between the ranks: a saved state cut to a rank's window, the windows'
// states gathered to rank 0. Internal to the granular library.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "triax/granular/BodyStore.hpp"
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

}  // namespace triax::detail
