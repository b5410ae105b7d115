#pragma once
// The rank domain of a simulation: which bodies of the job this rank holds and owns, and all that
// passes between the ranks (Decomposition.hpp): the rebuild that sorts the bodies into the job's
// cell order and hands each rank its window, the ghosts of each step, the job's wall loads and
// sums, and the checkpoint's cut and gather. On a job of one rank (no link) every body is owned,
// every sum is this rank's and the rebuild is a sort: the simulation steps the same code on any
// rank count. Internal to the granular library.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/NeighborList.hpp"
#include "triax/granular/RankLink.hpp"
#include "triax/granular/SimulationState.hpp"
#include "triax/granular/Walls.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/RankWindow.hpp"

namespace triax::detail {

// What a rebuild makes the lists with.
struct RebuildParams {
  double skin = 0.0, contact_skin = 0.0;  // the neighbour list's [m]
  std::size_t block = 1;                  // bodies per block of the body pass
  int threads = 1;
  std::size_t planes = 0;  // sets of plane columns in the wall rows
};

class RankDomain {
 public:
  RankDomain() = default;                               // a job of one rank
  explicit RankDomain(RankLink* link) : link_(link) {}  // null: one rank

  RankLink* link() const { return link_; }
  bool alone() const { return link_ == nullptr; }
  const RankWindow& window() const { return window_; }
  std::size_t ownedBegin() const { return window_.owned_begin; }
  std::size_t ownedEnd() const { return window_.owned_end; }

  // Every one of `bodies` bodies owned, before the first rebuild (a fresh or restored state).
  void ownAll(std::size_t bodies) { window_ = {{}, 0, 0, bodies}; }
  // A saved state of the job cut to this rank's window, as the rebuild that made its list left it
  // (alone: kept whole, every body owned).
  void cut(SimulationState& state, std::size_t block);
  // The job's state or bodies on rank 0 from each rank's `local` (its window's, as one rank gives
  // it); the others get an empty one. Collective; alone: `local` itself.
  SimulationState gatherState(SimulationState local) const;
  BodyStore gatherBodies(BodyStore local) const;

  // The rebuild: `rows` (this rank's window in storage order; old_index their job storage
  // indices) into the job's cell order, each to the ranks whose new windows hold it; returns this
  // rank's new window's rows, for which `list` is built, its histories carried over from the list
  // it replaces and from the other ranks. Collective; alone: a sort and a build.
  TravellingRows rebuild(TravellingRows rows, NeighborList& list, const RebuildParams& params);

  // The seconds spent inside the link so far (0 alone), and a step's own work, the time it took
  // less its time inside the link since `inside_before`: the next rebuild shares the bodies by it.
  double secondsInside() const { return link_ ? link_->secondsInside() : 0.0; }
  void countWork(double step_seconds, double inside_before) {
    busy_seconds_ += step_seconds - (secondsInside() - inside_before);
  }

  // Each value its largest, or its sum, over the ranks; each rank's values in rank order, on every
  // rank. Collective; alone: as they are.
  void maxOver(std::span<double> values) const;
  void sumCounts(std::span<double> values) const;
  std::vector<double> gatherAll(std::vector<double> mine) const;

  // Per owned block of `block` bodies, from the first: whether another rank holds it as ghosts.
  // Empty alone, and only then (every rank of a job owns a block at least).
  std::vector<std::uint8_t> blocksHeldElsewhere(std::size_t block) const;
  // The owned bodies' records (kinematics, spin) and their blocks' displacements to the ranks that
  // hold them as ghosts, and the ghosts' from their owners; `meanwhile` runs while they travel (it
  // must touch neither; alone it just runs).
  void shareGhosts(std::size_t block, std::span<KinematicRecord> kinematics, std::span<SpinRecord> spin,
                   std::span<double> block_moved2, const std::function<void()>& meanwhile) const;
  // The job's per-block wall loads in block order (`per_block` loads a block: the planes', then the
  // cylinder's), every rank's; the step's findings of the other ranks folded into `moved2`,
  // `speed2` and `non_finite_id` (largest of each). Alone: `block_loads` as they are. Collective.
  std::span<const WallLoad> jobBlockLoads(std::size_t block, std::span<const WallLoad> block_loads,
                                          std::size_t per_block, double& moved2, double& speed2,
                                          double& non_finite_id);

 private:
  struct JobPlan;
  JobPlan planJob(const BodyStore& bodies, const RebuildParams& params);  // the job's grid and new parts
  // The ranks' shares of the bodies for the next plan, from their work since the last (empty: too
  // little of it timed, shares by bodies).
  std::vector<double> workShares();
  // Per rank, the histories of this rank's owned rows that its new rows need (none for itself).
  std::vector<std::vector<PairHistory>> historiesForOthers(const JobPlan& plan, const NeighborList& list,
                                                           const BodyStore& bodies) const;
  TravellingRows redistribute(TravellingRows rows, NeighborList& list, const RebuildParams& params);

  static constexpr double kMinBusySeconds = 0.05;  // a rank's timed work before it shares by work

  RankLink* link_ = nullptr;  // the other ranks of the job; null: this is the only one
  // The job's parts, where local body 0 is in the job, which bodies this rank owns.
  RankWindow window_;
  double busy_seconds_ = 0.0;       // this rank's own work since the parts were planned [s]
  std::vector<WallLoad> job_loads_;  // the job's block loads (jobBlockLoads)
};

}  // namespace triax::detail
