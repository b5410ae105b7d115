// The distributed rebuild of Simulation (Decomposition.hpp): the job's new parts, what each rank
// sends the others (bodies with what they take along, and the pairs' histories; their transport:
// exchangeRows, RankWindow.hpp), and each rank's new window with its part of the lists.
#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

#include "triax/granular/Simulation.hpp"

namespace triax {
namespace {

using detail::kCylinderBit;

std::vector<std::uint64_t> slabStarts(std::span<const std::uint64_t> slab_bodies) {
  std::vector<std::uint64_t> first(slab_bodies.size() + 1, 0);
  for (std::size_t z = 0; z < slab_bodies.size(); ++z) first[z + 1] = first[z] + slab_bodies[z];
  return first;
}

}  // namespace

// The job's grid and its new parts, the same on every rank, with the cells of this rank's bodies.
struct Simulation::JobPlan {
  CellGrid grid;
  std::vector<std::int64_t> cell;  // per body of this rank's window
  std::vector<std::uint64_t> slab_bodies;
  std::vector<RankPart> parts;
  std::int64_t slabOf(std::size_t i) const { return cell[i] / (grid.nx * grid.ny); }
};

Simulation::JobPlan Simulation::planJob() {
  // The job's grid, from its box and largest radius over every rank's owned bodies.
  std::array<double, 7> box{-INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, 0.0};  // -lo, hi, r_max
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i) {
    const Vec3& p = bodies_.position[i];
    box = {std::max(box[0], -p.x), std::max(box[1], -p.y), std::max(box[2], -p.z), std::max(box[3], p.x),
           std::max(box[4], p.y), std::max(box[5], p.z), std::max(box[6], bodies_.radius[i])};
  }
  link_->maxOver(box);
  std::array<double, 1> total{static_cast<double>(window_.owned_end - window_.owned_begin)};
  link_->sumCounts(total);
  JobPlan plan;
  plan.grid = CellGrid::spanning({-box[0], -box[1], -box[2]}, {box[3], box[4], box[5]}, box[6],
                                 static_cast<std::size_t>(total[0]), model_.skin);
  // The job's bodies per slab, and the new parts.
  plan.cell.resize(bodies_.size());
  for (std::size_t i = 0; i < bodies_.size(); ++i) plan.cell[i] = plan.grid.cellOf(bodies_.position[i]);
  std::vector<double> per_slab(static_cast<std::size_t>(plan.grid.nz), 0.0);
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i) per_slab[static_cast<std::size_t>(plan.slabOf(i))] += 1.0;
  link_->sumCounts(per_slab);
  plan.slab_bodies.assign(per_slab.begin(), per_slab.end());
  plan.parts = planRanks(plan.slab_bodies, link_->size(), kBlock, workShares());
  return plan;
}

std::vector<double> Simulation::workShares() {
  // Each rank's bodies and own work since the last plan, to every rank (the same plan on each).
  const std::vector<double> mine{static_cast<double>(window_.owned_end - window_.owned_begin), busy_seconds_};
  const std::vector<double> all = link_->gatherAll(mine, std::vector<int>(static_cast<std::size_t>(link_->size()), 2));
  busy_seconds_ = 0.0;
  std::vector<double> shares;
  double bodies = 0.0, busy = 0.0;
  for (std::size_t r = 0; r + 1 < all.size(); r += 2) bodies += all[r], busy += all[r + 1];
  if (!(busy > kMinBusySeconds * static_cast<double>(link_->size()))) return shares;  // too little timed: by bodies
  // A rank's speed is its bodies over its work: at that speed, the bodies that take the mean work,
  // halfway from its present share (the timings are noisy, the cut is whole blocks), and within
  // half and twice the equal share.
  const double equal = bodies / static_cast<double>(link_->size()), mean_busy = busy / static_cast<double>(link_->size());
  for (std::size_t r = 0; r + 1 < all.size(); r += 2) {
    const double owned = all[r], work = std::max(all[r + 1], 1e-9);
    const double balanced = owned * mean_busy / work;
    shares.push_back(std::clamp(0.5 * (owned + balanced), 0.5 * equal, 2.0 * equal));
  }
  return shares;
}

std::vector<std::vector<PairHistory>> Simulation::historiesForOthers(const JobPlan& plan) const {
  // Each owned row's pairs to every other rank that runs the pair's new row (that of its body
  // first in the new order); this rank's new list finds its own in its old list.
  const int ranks = link_->size(), me = link_->rank();
  std::vector<std::vector<PairHistory>> to(static_cast<std::size_t>(ranks));
  if (ranks == 1 || list_.offsets.size() != bodies_.size() + 1) return to;  // no other rank, or no list yet
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i)  // half rows: each partner j is above i
    for (auto e = list_.offsets[i]; e < list_.offsets[i + 1]; ++e) {
      const Vec3 s = list_.history(e);  // of i relative to j
      if (s == Vec3{}) continue;
      const std::size_t j = list_.partners[e];
      const std::int64_t a = bodies_.id[i], b = bodies_.id[j];
      const PairHistory h = a < b ? PairHistory{a, b, s} : PairHistory{b, a, -s};
      const std::int64_t z = plan.slabOf(plan.cell[i] <= plan.cell[j] ? i : j);
      for (int q = 0; q < ranks; ++q) {
        const RankPart& p = plan.parts[q];
        if (q != me && p.first_slab + p.row_slab_begin <= z && z < p.first_slab + p.row_slab_end) to[q].push_back(h);
      }
    }
  return to;
}

Simulation::RedistributedList Simulation::redistribute(const std::vector<std::uint8_t>& row_deferred) {
  syncBodies();
  const int ranks = link_->size(), me = link_->rank();
  const std::size_t n = bodies_.size();
  JobPlan plan = planJob();

  // Each owned body to every rank whose window holds its slab, with what it takes along.
  std::vector<std::vector<std::uint32_t>> rows_to(static_cast<std::size_t>(ranks));
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i)
    for (int q = 0; q < ranks; ++q)
      if (plan.parts[q].first_slab <= plan.slabOf(i) && plan.slabOf(i) <= plan.parts[q].lastSlab())
        rows_to[q].push_back(static_cast<std::uint32_t>(i));
  const std::vector<std::vector<PairHistory>> pairs_to = historiesForOthers(plan);
  // The store moves out (bodies_ gets the new window's below); the others are made for this.
  detail::TravellingRows departing{std::move(bodies_), wall_contacts_.toPerBody(planes_.size(), kCylinderBit),
                                   std::vector<double>(n), std::vector<std::uint64_t>(n),
                                   row_deferred.empty() ? std::vector<std::uint8_t>(n, 0) : row_deferred};
  for (std::size_t i = 0; i < n; ++i) departing.mobility[i] = kinematics_[i].mobility, departing.old_index[i] = window_.first_index + i;
  // This rank's window: every body of its slabs, its own and the others' (sorted below as one
  // rank sorts the job, less the lowest ones below its first block).
  detail::ArrivedRows arrived = detail::exchangeRows(*link_, departing, rows_to, pairs_to, planes_.size());
  detail::TravellingRows& window = arrived.rows;
  PairHistoryTable histories;  // the pairs of other ranks' old rows
  for (const PairHistory& h : arrived.pairs) histories.insert(h);
  const RankPart part = plan.parts[me];
  const std::uint64_t received_first = slabStarts(plan.slab_bodies)[static_cast<std::size_t>(part.first_slab)];
  if (window.bodies.size() != part.window_end - received_first)
    throw std::logic_error("Simulation::redistribute: rank " + std::to_string(me) + " received " +
                           std::to_string(window.bodies.size()) + " bodies for a window of " +
                           std::to_string(part.window_end - received_first));
  // Sorted as one rank sorts the job, less the rows below the window.
  permuteRows(window, NeighborList::cellOrder(window.bodies, plan.grid));
  keepRows(window, part.window_begin - received_first, window.bodies.size());

  // Each body's index in the old list, where this rank held it: its own old rows' pairs keep
  // their histories by index.
  const bool listed = list_.offsets.size() == n + 1;
  const std::size_t m = window.bodies.size();
  std::vector<std::uint32_t> old_index(m, HistorySource::kNotListed);
  for (std::size_t k = 0; k < m; ++k)
    if (const std::uint64_t g = window.old_index[k]; listed && g >= window_.first_index && g < window_.first_index + n)
      old_index[k] = static_cast<std::uint32_t>(g - window_.first_index);
  const HistorySource history_source{old_index, listed ? window_.owned_begin : 0, listed ? window_.owned_end : 0, &histories};

  bodies_ = std::move(window.bodies);
  window_.parts = std::move(plan.parts);
  window_.first_index = part.window_begin;
  window_.owned_begin = part.owned_begin - part.window_begin;
  window_.owned_end = part.owned_end - part.window_begin;
  list_.buildWindow(bodies_, plan.grid,
                    {part.first_slab, part.slab_count, part.row_slab_begin, part.row_slab_end, window_.owned_begin, window_.owned_end},
                    history_source, model_.skin, model_.contact_skin, threads_);
  wall_contacts_.reset(m, kBlock);
  wall_contacts_.fromPerBody(window.walls, kCylinderBit);
  kinematics_.resize(m + 1);
  spin_.resize(m + 1);
  orientation_.resize(m);
  kinematics_[m] = {1e30, 1e30, 1e30, 0.0, 0.0, 0.0, 0.0, 0.0};  // the padding record (allocate)
  packRecords(&window.mobility);
  displacement_bound_ = 0.0;
  if (membrane_.present()) {
    membrane_.reindex(bodies_, window_.owned_begin, window_.owned_end);
    membrane_.gather(0, m, kinematics_);  // this step's, which the old owner gathered: the new one shares them
  }
  return {std::move(window.old_index), std::move(window.row_deferred)};
}

}  // namespace triax
