// The rank domain (RankDomain.hpp): the rebuild, across ranks the job's new parts and what each
// rank sends the others (bodies with what they take along, and the pairs' histories; their
// transport: exchangeRows, RankWindow.hpp); the step's exchanges; the job's sums.
#include "triax/granular/detail/RankDomain.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "triax/granular/BodyRows.hpp"
#include "triax/granular/Decomposition.hpp"

namespace triax::detail {
namespace {

std::vector<std::uint64_t> slabStarts(std::span<const std::uint64_t> slab_bodies) {
  std::vector<std::uint64_t> first(slab_bodies.size() + 1, 0);
  for (std::size_t z = 0; z < slab_bodies.size(); ++z) first[z + 1] = first[z] + slab_bodies[z];
  return first;
}

}  // namespace

void RankDomain::cut(SimulationState& state, std::size_t block) {
  if (alone()) return ownAll(state.bodies.size());
  window_ = cutToWindow(state, link_->rank(), link_->size(), block);
}

SimulationState RankDomain::gatherState(SimulationState local) const {
  if (alone()) return local;
  return gatherJobState(local, window_, *link_);
}

BodyStore RankDomain::gatherBodies(BodyStore local) const {
  if (alone()) return local;
  return gatherJobBodies(local, window_, *link_);
}

void RankDomain::maxOver(std::span<double> values) const {
  if (link_) link_->maxOver(values);
}

void RankDomain::sumCounts(std::span<double> values) const {
  if (link_) link_->sumCounts(values);
}

std::vector<double> RankDomain::gatherAll(std::vector<double> mine) const {
  if (alone()) return mine;
  return link_->gatherAll(mine);
}

TravellingRows RankDomain::rebuild(TravellingRows rows, NeighborList& list, const RebuildParams& params) {
  if (!alone()) return redistribute(std::move(rows), list, params);
  // One rank: its rows sorted into cell order, the list built on them.
  const CellGrid grid = CellGrid::over(rows.bodies, params.skin);
  const std::vector<std::uint32_t> order = NeighborList::cellOrder(rows.bodies, grid);
  permuteRows(rows, order);
  list.buildSorted(rows.bodies, grid, order, params.skin, params.contact_skin, params.threads);
  ownAll(rows.bodies.size());
  return rows;
}

// The job's grid and its new parts, the same on every rank, with the cells of this rank's bodies.
struct RankDomain::JobPlan {
  CellGrid grid;
  std::vector<std::int64_t> cell;  // per body of this rank's window
  std::vector<std::uint64_t> slab_bodies;
  std::vector<RankPart> parts;
  std::int64_t slabOf(std::size_t i) const { return cell[i] / (grid.nx * grid.ny); }
};

RankDomain::JobPlan RankDomain::planJob(const BodyStore& bodies, const RebuildParams& params) {
  // The job's grid, from its box and largest radius over every rank's owned bodies.
  std::array<double, 7> box{-INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, 0.0};  // -lo, hi, r_max
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i) {
    const Vec3& p = bodies.position[i];
    box = {std::max(box[0], -p.x), std::max(box[1], -p.y), std::max(box[2], -p.z), std::max(box[3], p.x),
           std::max(box[4], p.y), std::max(box[5], p.z), std::max(box[6], bodies.radius[i])};
  }
  link_->maxOver(box);
  std::array<double, 1> total{static_cast<double>(window_.owned_end - window_.owned_begin)};
  link_->sumCounts(total);
  JobPlan plan;
  plan.grid = CellGrid::spanning({-box[0], -box[1], -box[2]}, {box[3], box[4], box[5]}, box[6],
                                 static_cast<std::size_t>(total[0]), params.skin);
  // The job's bodies per slab, and the new parts.
  plan.cell.resize(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) plan.cell[i] = plan.grid.cellOf(bodies.position[i]);
  std::vector<double> per_slab(static_cast<std::size_t>(plan.grid.nz), 0.0);
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i) per_slab[static_cast<std::size_t>(plan.slabOf(i))] += 1.0;
  link_->sumCounts(per_slab);
  plan.slab_bodies.assign(per_slab.begin(), per_slab.end());
  plan.parts = planRanks(plan.slab_bodies, link_->size(), params.block, workShares());
  return plan;
}

std::vector<double> RankDomain::workShares() {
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

std::vector<std::vector<PairHistory>> RankDomain::historiesForOthers(const JobPlan& plan, const NeighborList& list,
                                                                     const BodyStore& bodies) const {
  // Each owned row's pairs to every other rank that runs the pair's new row (that of its body
  // first in the new order); this rank's new list finds its own in its old list.
  const int ranks = link_->size(), me = link_->rank();
  std::vector<std::vector<PairHistory>> to(static_cast<std::size_t>(ranks));
  if (ranks == 1 || list.offsets.size() != bodies.size() + 1) return to;  // no other rank, or no list yet
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i)  // half rows: each partner j is above i
    for (auto e = list.offsets[i]; e < list.offsets[i + 1]; ++e) {
      const ContactHistory s = list.histories(e);  // of i relative to j
      if (s == ContactHistory{}) continue;
      const std::size_t j = list.partners[e];
      const std::int64_t a = bodies.id[i], b = bodies.id[j];
      const ContactHistory seen = a < b ? s : -s;
      const PairHistory h{std::min(a, b), std::max(a, b), seen.displacement, seen.rolling};
      const std::int64_t z = plan.slabOf(plan.cell[i] <= plan.cell[j] ? i : j);
      for (int q = 0; q < ranks; ++q) {
        const RankPart& p = plan.parts[q];
        if (q != me && p.first_slab + p.row_slab_begin <= z && z < p.first_slab + p.row_slab_end) to[q].push_back(h);
      }
    }
  return to;
}

TravellingRows RankDomain::redistribute(TravellingRows departing, NeighborList& list, const RebuildParams& params) {
  const int ranks = link_->size(), me = link_->rank();
  const std::size_t n = departing.bodies.size();
  JobPlan plan = planJob(departing.bodies, params);

  // Each owned body to every rank whose window holds its slab, with what it takes along.
  std::vector<std::vector<std::uint32_t>> rows_to(static_cast<std::size_t>(ranks));
  for (std::size_t i = window_.owned_begin; i < window_.owned_end; ++i)
    for (int q = 0; q < ranks; ++q)
      if (plan.parts[q].first_slab <= plan.slabOf(i) && plan.slabOf(i) <= plan.parts[q].lastSlab())
        rows_to[q].push_back(static_cast<std::uint32_t>(i));
  const std::vector<std::vector<PairHistory>> pairs_to = historiesForOthers(plan, list, departing.bodies);
  // This rank's window: every body of its slabs, its own and the others' (sorted below as one
  // rank sorts the job, less the lowest ones below its first block).
  ArrivedRows arrived = exchangeRows(*link_, departing, rows_to, pairs_to, params.planes);
  TravellingRows& window = arrived.rows;
  PairHistoryTable histories;  // the pairs of other ranks' old rows
  for (const PairHistory& h : arrived.pairs) histories.insert(h);
  const RankPart part = plan.parts[me];
  const std::uint64_t received_first = slabStarts(plan.slab_bodies)[static_cast<std::size_t>(part.first_slab)];
  if (window.bodies.size() != part.window_end - received_first)
    throw std::logic_error("RankDomain::rebuild: rank " + std::to_string(me) + " received " +
                           std::to_string(window.bodies.size()) + " bodies for a window of " +
                           std::to_string(part.window_end - received_first));
  // Sorted as one rank sorts the job, less the rows below the window.
  permuteRows(window, NeighborList::cellOrder(window.bodies, plan.grid));
  keepRows(window, part.window_begin - received_first, window.bodies.size());

  // Each body's index in the old list, where this rank held it: its own old rows' pairs keep
  // their histories by index.
  const bool listed = list.offsets.size() == n + 1;
  const std::size_t m = window.bodies.size();
  std::vector<std::uint32_t> old_index(m, HistorySource::kNotListed);
  for (std::size_t k = 0; k < m; ++k)
    if (const std::uint64_t g = window.old_index[k]; listed && g >= window_.first_index && g < window_.first_index + n)
      old_index[k] = static_cast<std::uint32_t>(g - window_.first_index);
  const HistorySource history_source{old_index, listed ? window_.owned_begin : 0, listed ? window_.owned_end : 0, &histories};

  window_.parts = std::move(plan.parts);
  window_.first_index = part.window_begin;
  window_.owned_begin = part.owned_begin - part.window_begin;
  window_.owned_end = part.owned_end - part.window_begin;
  list.buildWindow(window.bodies, plan.grid,
                   {part.first_slab, part.slab_count, part.row_slab_begin, part.row_slab_end, window_.owned_begin, window_.owned_end},
                   history_source, params.skin, params.contact_skin, params.threads);
  return std::move(window);
}

std::vector<std::uint8_t> RankDomain::blocksHeldElsewhere(std::size_t block) const {
  if (alone()) return {};
  const std::uint64_t first_block = window_.first_index / block, b0 = window_.owned_begin / block;
  std::vector<std::uint8_t> held((window_.owned_end + block - 1) / block - b0, 0);
  for (int q = 0; q < link_->size(); ++q) {
    const IndexRun run = ghostsOf(window_.parts[link_->rank()], window_.parts[q]);
    if (q == link_->rank() || run.empty()) continue;
    for (std::uint64_t b = run.begin / block; b <= (run.end - 1) / block; ++b) held[b - first_block - b0] = 1;
  }
  return held;
}

void RankDomain::shareGhosts(std::size_t block, std::span<KinematicRecord> kinematics, std::span<SpinRecord> spin,
                             std::span<double> block_moved2, const std::function<void()>& meanwhile) const {
  if (alone()) return meanwhile();
  // Each ghost run is contiguous in both ranks' records, and both ranks know it from the parts:
  // its records and its blocks' displacements go straight from the owner's arrays into the ghost's.
  const int ranks = link_->size(), me = link_->rank();
  const std::uint64_t first_block = window_.first_index / block;
  const auto bytesOf = [&](const IndexRun& run, int piece) {
    const std::size_t b0 = run.begin / block - first_block, b1 = (run.end - 1) / block + 1 - first_block;
    const std::size_t i0 = run.begin - window_.first_index, n = run.end - run.begin;
    switch (piece) {
      case 0: return std::as_writable_bytes(kinematics.subspan(i0, n));
      case 1: return std::as_writable_bytes(spin.subspan(i0, n));
      default: return std::as_writable_bytes(block_moved2.subspan(b0, b1 - b0));
    }
  };
  std::vector<RankLink::Outgoing> sends;
  std::vector<RankLink::Incoming> receives;
  for (int q = 0; q < ranks; ++q) {
    if (q == me) continue;
    const IndexRun out = ghostsOf(window_.parts[me], window_.parts[q]), in = ghostsOf(window_.parts[q], window_.parts[me]);
    for (int piece = 0; piece < 3; ++piece) {
      if (!out.empty()) sends.push_back({q, piece, bytesOf(out, piece)});
      if (!in.empty()) receives.push_back({q, piece, bytesOf(in, piece)});
    }
  }
  link_->transfer(sends, receives, meanwhile);
}

std::span<const WallLoad> RankDomain::jobBlockLoads(std::size_t block, std::span<const WallLoad> block_loads,
                                                    std::size_t per_block, double& moved2, double& speed2,
                                                    double& non_finite_id) {
  if (alone()) return block_loads;
  // One gather: each rank's three findings, then its owned blocks' loads (7 values a wall). Every
  // rank knows every rank's count from the parts; the largest findings are exact in any order.
  constexpr std::size_t kFindings = 3, kPerLoad = 7;
  const auto countOf = [&](const RankPart& p) {
    const std::uint64_t blocks = (p.owned_end + block - 1) / block - p.owned_begin / block;
    return static_cast<int>(kFindings + blocks * per_block * kPerLoad);
  };
  std::vector<int> counts;
  for (const RankPart& p : window_.parts) counts.push_back(countOf(p));
  std::vector<double> mine{moved2, speed2, non_finite_id};
  const std::size_t first = window_.owned_begin / block, last = (window_.owned_end + block - 1) / block;
  for (std::size_t k = first * per_block; k < last * per_block; ++k) {
    const WallLoad& l = block_loads[k];
    mine.insert(mine.end(), {l.force.x, l.force.y, l.force.z, l.torque.x, l.torque.y, l.torque.z,
                             static_cast<double>(l.contacts)});
  }
  const std::vector<double> all = link_->gatherAll(mine, counts);
  job_loads_.clear();
  std::size_t at = 0;
  for (const int count : counts) {
    moved2 = std::max(moved2, all[at]), speed2 = std::max(speed2, all[at + 1]), non_finite_id = std::max(non_finite_id, all[at + 2]);
    for (std::size_t k = at + kFindings; k < at + static_cast<std::size_t>(count); k += kPerLoad) {
      const double* v = &all[k];
      job_loads_.push_back({{v[0], v[1], v[2]}, {v[3], v[4], v[5]}, static_cast<int>(v[6])});
    }
    at += static_cast<std::size_t>(count);
  }
  return job_loads_;
}

}  // namespace triax::detail
