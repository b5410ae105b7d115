// The body pass and the grain-grain contact loop of a step, fused (Simulation.hpp, steps 2-4).
//
// The work of a step is the sweeps of the blocks of bodies and the contacts of the slabs, taken
// by pairs of slabs (2u, 2u+1). Threads work in teams of two on a run of pairs (one team for two
// threads; a third thread is a team of its own): one thread claims pairs from the bottom up, the
// other from the top down, until they meet, so a thread slowed down (by another tenant of the
// host, say) leaves more of the step to the other. Where they meet, each helps sweep the other's
// last pair, and the odd slab between their last pairs goes to whichever is free first. For
// each pair it claims, a thread sweeps the
// blocks holding the pair's bodies (or waits for the thread that claimed such a block) and runs
// the pair's contacts while the records are in its core's cache. Sums keep one order: a body's
// wrench gets its wall contacts (in the sweep of its block), then the contacts of even slabs,
// then those of odd slabs. So an odd slab's contacts wait for those of the even slabs on either
// side (flags, not barriers). Which thread takes which pair or block changes no sum.
//
// A slab's contacts run on the contact list as it stands when every body they reach has moved
// less than contact_skin/2 since it was made (then the list holds every touching pair there).
// Where some body has moved more, the slab is deferred: after the pass the list is
// refreshed (or rebuilt), and the contacts of the deferred slabs' bodies run on the new list.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <string>

#include "Stopwatch.hpp"
#include "triax/granular/Simulation.hpp"
#include "triax/granular/detail/Integration.hpp"

namespace triax {
namespace {

using detail::Clock;
using detail::secondsSince;

// How long a thread spins on a flag before it sleeps on it [s]: the other thread is usually
// microseconds from setting it, unless it has lost its core to another process (then the core is
// better given back to it).
constexpr double kSpinSeconds = 20e-6;

// Sets a flag and wakes the threads asleep on it.
void raise(std::atomic<std::uint32_t>& flag, std::uint32_t value) {
  flag.store(value, std::memory_order_release);
  flag.notify_all();
}

// What the threads of one pass share: the step's flags, and what the sweeps and the slabs'
// contacts need.
struct PassShared {
  std::size_t bodies, blocks, slabs, block_size;
  NeighborList& list;
  // Per step: blocks free (0), being swept (1) or swept (2); pairs claimed; even slabs' contacts done.
  std::vector<std::atomic<std::uint32_t>> block_state, pair_claimed, even_done;
  std::vector<double>& block_moved2;    // per block [m^2]
  std::vector<std::uint8_t>& slab_deferred;  // per slab
  double limit2;                         // (contact_skin / 2)^2 [m^2]
  const std::function<detail::IntegrationSweep(std::size_t)>& sweep_block;
  void (*pair_forces)(const detail::PairContext&, const detail::PairRange&);
  const detail::PairContext& pair_context;

  std::size_t bodyStart(std::size_t s) const { return s < slabs ? list.slabBegin(s) : bodies; }
};

// What one thread found in its part of the pass; the pass takes the largest of each over the threads.
struct PassFindings {
  double moved2 = 0.0, speed2 = 0.0;  // largest squared displacement and speed [m^2], [m^2/s^2]
  std::int64_t bad = -1;              // a body with a non-finite state, or -1
  std::int64_t out_of_order = -1;     // a slab whose contacts ran too early, or -1
  bool deferred = false;              // some slab waits for the remade list
  double busy = 0.0, sweeping = 0.0;  // seconds working (not waiting), of them sweeping
};

// One thread's walk through its team's pairs of slabs (the file's comment).
class PassThread {
 public:
  PassThread(PassShared& shared, std::size_t team_begin, std::size_t team_end, bool from_top)
      : s_(shared), team_begin_(team_begin), team_end_(team_end), from_top_(from_top) {}

  PassFindings run() {
    const auto t_start = Clock::now();
    if (!from_top_) {
      std::size_t u = team_begin_;
      for (; u < team_end_ && claim(u); ++u) {
        sweepBodies(s_.bodyStart(2 * u), s_.bodyStart(2 * u + 2), false);
        contactsOf(2 * u);
        if (u > team_begin_) contactsOf(2 * u - 1);  // the odd slab below, after both its even neighbours
      }
      // Met the other thread at pair u: help sweep it (from below), then the odd slab under it.
      if (u < team_end_) sweepBodies(s_.bodyStart(2 * u), s_.bodyStart(2 * u + 2), false);
      if (u > team_begin_ && claimOdd(u - 1)) oddContactsOf(2 * u - 1);
    } else {
      std::size_t u = team_end_;
      for (; u > team_begin_ && claim(u - 1); --u) {
        sweepBodies(s_.bodyStart(2 * u - 2), s_.bodyStart(2 * u), true);
        contactsOf(2 * u - 2);
        oddContactsOf(2 * u - 1);  // the even slab above it is this thread's or the next team's
      }
      // Met the other thread at pair u - 1, its last: help sweep it (from above), and take its
      // odd slab if the other thread has not yet.
      if (u > team_begin_) {
        sweepBodies(s_.bodyStart(2 * u - 2), s_.bodyStart(2 * u), true);
        if (claimOdd(u - 1)) oddContactsOf(2 * u - 1);
      }
    }
    // Blocks beyond the slabs, if any.
    sweepBodies(s_.bodyStart(s_.slabs), s_.bodies, false);
    found_.busy = secondsSince(t_start) - waited_;
    return found_;
  }

 private:
  // Spins a while (kSpinSeconds), then sleeps on the flag until it holds `value`.
  void waitFor(const std::atomic<std::uint32_t>& flag, std::uint32_t value) {
    if (flag.load(std::memory_order_acquire) == value) return;
    const auto w0 = Clock::now();
    for (int spins = 1;; ++spins) {
      const std::uint32_t seen = flag.load(std::memory_order_acquire);
      if (seen == value) break;
      if (spins % 64 == 0 && secondsSince(w0) > kSpinSeconds) flag.wait(seen, std::memory_order_acquire);
    }
    waited_ += secondsSince(w0);
  }

  // Block blk swept, by this thread if no other has claimed it.
  void sweep(std::size_t blk) {
    std::uint32_t expected = 0;
    if (!s_.block_state[blk].compare_exchange_strong(expected, 1, std::memory_order_acq_rel))
      return waitFor(s_.block_state[blk], 2);
    const auto s0 = Clock::now();
    const detail::IntegrationSweep done = s_.sweep_block(blk);
    s_.block_moved2[blk] = done.moved2;
    found_.moved2 = std::max(found_.moved2, done.moved2);
    found_.speed2 = std::max(found_.speed2, done.speed2);
    if (done.first_bad != SIZE_MAX) found_.bad = std::max(found_.bad, static_cast<std::int64_t>(done.first_bad));
    found_.sweeping += secondsSince(s0);
    raise(s_.block_state[blk], 2);
  }

  // The blocks holding bodies [begin, end) swept, upwards or downwards.
  void sweepBodies(std::size_t begin, std::size_t end, bool downwards) {
    if (begin >= end) return;
    const std::size_t lo = begin / s_.block_size, hi = (end - 1) / s_.block_size;
    for (std::size_t k = 0; k <= hi - lo; ++k) sweep(downwards ? hi - k : lo + k);
  }

  // Slab k's contacts, if the list holds every touching pair among the bodies they reach.
  // They must run after every block they reach is swept, and an odd slab's after the even
  // slabs on either side: checked every time, so a missing wait fails at once (a race
  // otherwise shows only now and then, as a sum taken in another order).
  void contactsOf(std::size_t k) {
    const std::size_t reach_end = s_.bodyStart(std::min(k + 2, s_.slabs));
    double reach_moved2 = 0.0;
    bool in_order = k % 2 == 0 || (s_.even_done[k - 1].load(std::memory_order_acquire) == 1 &&
                                    (k + 1 == s_.slabs || s_.even_done[k + 1].load(std::memory_order_acquire) == 1));
    for (std::size_t blk = s_.bodyStart(k) / s_.block_size; blk < s_.blocks && blk * s_.block_size < reach_end; ++blk) {
      in_order = in_order && s_.block_state[blk].load(std::memory_order_acquire) == 2;
      reach_moved2 = std::max(reach_moved2, s_.block_moved2[blk]);
    }
    if (!in_order) found_.out_of_order = std::max(found_.out_of_order, static_cast<std::int64_t>(k));
    if (reach_moved2 > s_.limit2) {
      s_.slab_deferred[k] = 1;
      found_.deferred = true;
    } else {
      NeighborList& l = s_.list;
      s_.pair_forces(s_.pair_context, {l.owners.data(), l.partners.data(), l.history_x.data(), l.history_y.data(),
                                       l.history_z.data(), l.slabEntryBegin(k), l.slabEntryEnd(k), l.rolling_x.data(),
                                       l.rolling_y.data(), l.rolling_z.data()});
    }
    if (k % 2 == 0) raise(s_.even_done[k], 1);
  }

  // Odd slab k's contacts, once the even slabs on either side are done.
  void oddContactsOf(std::size_t k) {
    if (k >= s_.slabs) return;
    waitFor(s_.even_done[k - 1], 1);
    if (k + 1 < s_.slabs) waitFor(s_.even_done[k + 1], 1);
    contactsOf(k);
  }

  // Pair u's flag: bit 0, the pair is claimed; bit 1, so is the odd slab 2u + 1, where the two
  // threads of a team meet (whichever is free first runs it).
  bool claim(std::size_t u) { return (s_.pair_claimed[u].fetch_or(1, std::memory_order_acq_rel) & 1) == 0; }
  bool claimOdd(std::size_t u) { return (s_.pair_claimed[u].fetch_or(2, std::memory_order_acq_rel) & 2) == 0; }

  PassShared& s_;
  const std::size_t team_begin_, team_end_;
  const bool from_top_;
  PassFindings found_;
  double waited_ = 0.0;
};

// The threads' findings together: the largest displacement, speed and flags; busy and sweeping summed.
PassFindings combine(const std::vector<PassFindings>& found) {
  PassFindings all;
  for (const PassFindings& f : found) {
    all.moved2 = std::max(all.moved2, f.moved2);
    all.speed2 = std::max(all.speed2, f.speed2);
    all.bad = std::max(all.bad, f.bad);
    all.out_of_order = std::max(all.out_of_order, f.out_of_order);
    all.deferred = all.deferred || f.deferred;
    all.busy += f.busy;
    all.sweeping += f.sweeping;
  }
  return all;
}

// Blocks [first, last) swept by the team, before the ghosts are shared (a job of several ranks:
// the pass then runs the contacts alone).
PassFindings sweepBlocks(PassShared& s, std::size_t first, std::size_t last, int threads) {
  std::vector<PassFindings> found(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
  {
    PassFindings& f = found[static_cast<std::size_t>(omp_get_thread_num())];
    const auto t0 = Clock::now();
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t blk = static_cast<std::int64_t>(first); blk < static_cast<std::int64_t>(last); ++blk) {
      const detail::IntegrationSweep done = s.sweep_block(static_cast<std::size_t>(blk));
      s.block_moved2[blk] = done.moved2;
      f.moved2 = std::max(f.moved2, done.moved2);
      f.speed2 = std::max(f.speed2, done.speed2);
      if (done.first_bad != SIZE_MAX) f.bad = std::max(f.bad, static_cast<std::int64_t>(done.first_bad));
    }
    f.sweeping = f.busy = secondsSince(t0);
  }
  return combine(found);
}

}  // namespace

void Simulation::bodyContactPass(bool integrate, double dt_history) {
  const auto t0 = Clock::now();
  const std::size_t n = bodies_.size();
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  const std::size_t per_block = planes_.size() + 1;  // block_loads_: the planes', then the cylinder's
  block_loads_.assign(blocks * per_block, WallLoad{});
  block_moved2_.assign(blocks, 0.0);
  near_walls_.resize(n);
  const std::size_t slabs = list_.slabCount();
  slab_deferred_.assign(slabs, 0);

  const detail::SweepContext sweep_context{integrate,
                                           model_.dt,
                                           model_.gravity,
                                           list_.listedPositions().data(),
                                           {planes_.data(), planes_.size(), model_.cylinder ? &*model_.cylinder : nullptr},
                                           model_.tangential_damping,
                                           near_walls_.data(),
                                           kinematics_.data(),
                                           spin_.data(),
                                           &orientation_,
                                           uncheckedSpeed2(integrate)};
  const std::function<detail::IntegrationSweep(std::size_t)> sweep_block = [&](std::size_t blk) {
    return sweepBlock(blk, sweep_context, dt_history);
  };
  const detail::PairContext pair_context{model_.contact, model_.dt, dt_history, kinematics_.data(), spin_.data(),
                                         bodies_.wrench.data(), static_cast<std::uint32_t>(n)};
  const double half_skin = 0.5 * list_.contactSkin();
  PassShared shared{n,
                    blocks,
                    slabs,
                    kBlock,
                    list_,
                    std::vector<std::atomic<std::uint32_t>>(blocks),
                    std::vector<std::atomic<std::uint32_t>>((slabs + 1) / 2),  // pair u: slabs 2u and 2u + 1
                    std::vector<std::atomic<std::uint32_t>>(slabs),
                    block_moved2_,
                    slab_deferred_,
                    half_skin * half_skin,
                    sweep_block,
                    kernels_->pair_forces,
                    pair_context};
  for (auto* flags : {&shared.block_state, &shared.pair_claimed, &shared.even_done})
    for (auto& f : *flags) f.store(0, std::memory_order_relaxed);

  std::vector<PassFindings> found(static_cast<std::size_t>(step_threads_) + 1);
  // Where other ranks hold ghosts of this one's bodies: the owned blocks, then the ghosts from
  // their owners, then the pass runs the contacts. The blocks other ranks hold first, so that
  // their records travel while the others are swept (the order of the sweeps changes no sum).
  if (const std::vector<std::uint8_t> held = domain_.blocksHeldElsewhere(kBlock); !held.empty()) {
    const std::size_t b0 = domain_.ownedBegin() / kBlock;
    const auto sweepHeld = [&](std::uint8_t elsewhere) {
      PassFindings swept;
      for (std::size_t k = 0; k < held.size();) {
        std::size_t end = k;
        while (end < held.size() && held[end] == held[k]) ++end;
        if (held[k] == elsewhere) swept = combine({swept, sweepBlocks(shared, b0 + k, b0 + end, step_threads_)});
        k = end;
      }
      return swept;
    };
    const PassFindings first = sweepHeld(1);
    PassFindings rest;
    domain_.shareGhosts(kBlock, kinematics_, spin_, block_moved2_, [&] { rest = sweepHeld(0); });
    bodies_behind_ = true;
    found.back() = combine({first, rest});
    for (auto& f : shared.block_state) f.store(2, std::memory_order_relaxed);
  }
#pragma omp parallel num_threads(step_threads_)
  {
    const std::size_t threads = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::vector<std::size_t> first_pair = teamPairs(threads);
    found[t] = PassThread(shared, first_pair[t / 2], first_pair[t / 2 + 1], t % 2 == 1).run();
  }
  if (integrate) bodies_behind_ = true;
  PassFindings all = combine(found);
  double non_finite_id = all.bad >= 0 ? static_cast<double>(bodies_.id[all.bad]) : -1.0;
  const std::span<const WallLoad> job_loads =
      domain_.jobBlockLoads(kBlock, block_loads_, planes_.size() + 1, all.moved2, all.speed2, non_finite_id);
  if (all.out_of_order >= 0)
    throw std::logic_error("slab " + std::to_string(all.out_of_order) + "'s contacts ran before the bodies they reach " +
                           "were integrated or before the slabs beside it were done, at step " +
                           std::to_string(step_ + 1) + " (a missing wait between threads)");
  if (non_finite_id >= 0)
    throw std::runtime_error("body " + std::to_string(static_cast<std::int64_t>(non_finite_id)) +
                             " has a non-finite state at step " + std::to_string(step_ + 1) +
                             " (time step too large for the contact stiffness?)");
  sumWallLoads(job_loads);
  // The pass's time, split between the body pass and the contacts as the threads spent it.
  const double pass = secondsSince(t0);
  const double swept_share = all.busy > 0 ? all.sweeping / all.busy : 0.5;
  times_.bodies += pass * swept_share;
  times_.pairs += pass * (1.0 - swept_share);

  if (integrate) displacement_bound_ += model_.dt * std::sqrt(all.speed2);
  if (integrate && all.moved2 > shared.limit2) {
    const auto t1 = Clock::now();
    remakeContactList(all.deferred, dt_history);
    times_.neighbor += secondsSince(t1);
  }
}

// The walls' loads: the blocks' sums, in block order.
void Simulation::sumWallLoads(std::span<const WallLoad> block_loads) {
  const std::size_t per_block = planes_.size() + 1, blocks = block_loads.size() / per_block;
  plane_contact_loads_.assign(planes_.size(), WallLoad{});
  cylinder_load_ = {};
  for (std::size_t k = 0; k < blocks; ++k) {
    const WallLoad* loads = &block_loads[k * per_block];
    for (std::size_t w = 0; w < planes_.size(); ++w) plane_contact_loads_[w] += loads[w];
    cylinder_load_ += loads[per_block - 1];
  }
  plane_loads_ = plane_contact_loads_;  // the membrane's carried nodes add theirs
}

// The speed below which a body has certainly stayed within half the contact skin of where it was
// when the contact list was made, this step included: no body has moved more than
// displacement_bound_ since then, and this step moves it by its new speed times dt. The sweep
// need not check those bodies (the decisions are the same: they are below the limit either way).
// A thousandth of the room is kept back for rounding. Negative (check all) while a plane carries
// membrane nodes: those are put in place, not moved by their velocity.
double Simulation::uncheckedSpeed2(bool integrate) const {
  const double room = (1.0 - 1e-3) * 0.5 * list_.contactSkin() - displacement_bound_;
  if (!integrate || membrane_.carriesNodes() || !(room > 0.0)) return -1.0;
  const double speed = room / model_.dt;
  return speed * speed;
}

// One block of the body pass: each body integrated, then its wall contacts while the block is in
// cache; the membrane nodes among its bodies gathered, those a plane carries put in place.
detail::IntegrationSweep Simulation::sweepBlock(std::size_t block, const detail::SweepContext& context,
                                                double dt_history) {
  const std::size_t n = bodies_.size(), per_block = planes_.size() + 1;
  const std::size_t begin = block * kBlock, end = std::min(n, begin + kBlock);
  const auto sweep = kernels_->integrate;
  const detail::IntegrationSweep done = sweep(bodies_, begin, end, context);
  WallLoad* loads = &block_loads_[block * per_block];
  addWallForces(block, dt_history, loads, loads[per_block - 1]);
  membrane_.gather(begin, end, kinematics_);
  membrane_.placeCarried(begin, end, frames(), kinematics_);
  return done;
}

// After a pass where some body moved contact_skin/2: refreshes the list (or rebuilds it), then
// runs the contacts of the slabs the pass deferred, on the new list, one thread, in entry order
// (after a refresh straight on the list's slab ranges; after a rebuild, which re-sorts the
// bodies, on the pairs gathered by their old rows).
void Simulation::remakeContactList(bool slabs_deferred, double dt_history) {
  // Per body, in the old order: its row was deferred (its slab's contacts did not run).
  std::vector<std::uint8_t> row_deferred;
  if (slabs_deferred) {
    row_deferred.assign(bodies_.size(), 0);
    for (std::size_t k = 0; k < slab_deferred_.size(); ++k)
      if (slab_deferred_[k]) std::fill(row_deferred.begin() + list_.slabBegin(k), row_deferred.begin() + list_.slabEnd(k), 1);
  }
  syncPositions();  // all a refresh reads; a rebuild brings the rest up to date
  std::array<double, 1> moved2{list_.buildDisplacement2(bodies_, domain_.ownedBegin(), domain_.ownedEnd(), step_threads_)};
  domain_.maxOver(moved2);
  const detail::PairContext context{model_.contact, model_.dt, dt_history, kinematics_.data(), spin_.data(),
                                    bodies_.wrench.data(), static_cast<std::uint32_t>(bodies_.size())};
  const auto kernel = kernels_->pair_forces;
  if (list_.refresh(bodies_, moved2[0], step_threads_)) {
    displacement_bound_ = 0.0;
    // The same bodies and slabs: a deferred slab's pairs are its entries.
    for (std::size_t k = 0; slabs_deferred && k < slab_deferred_.size(); ++k)
      if (slab_deferred_[k])
        kernel(context, {list_.owners.data(), list_.partners.data(), list_.history_x.data(), list_.history_y.data(),
                         list_.history_z.data(), list_.slabEntryBegin(k), list_.slabEntryEnd(k), list_.rolling_x.data(),
                         list_.rolling_y.data(), list_.rolling_z.data()});
    return;
  }
  const RebuiltRows rebuilt = rebuild(std::move(row_deferred));
  if (std::none_of(rebuilt.row_deferred.begin(), rebuilt.row_deferred.end(), [](std::uint8_t deferred) { return deferred != 0; })) return;
  // Re-sorted: a pair's row was that of the body first in the old order.
  const detail::PairContext rebuilt_context{model_.contact, model_.dt, dt_history, kinematics_.data(), spin_.data(),
                                            bodies_.wrench.data(), static_cast<std::uint32_t>(bodies_.size())};
  std::vector<std::uint32_t> owners, partners;
  std::vector<std::size_t> entries;
  for (std::size_t e = 0; e < list_.entryCount(); ++e) {
    const std::uint32_t i = list_.owners[e], j = list_.partners[e];
    if (rebuilt.row_deferred[rebuilt.old_index[i] < rebuilt.old_index[j] ? i : j]) {
      entries.push_back(e);
      owners.push_back(i);
      partners.push_back(j);
    }
  }
  std::vector<double> sx(entries.size()), sy(entries.size()), sz(entries.size());
  std::vector<double> ax(entries.size()), ay(entries.size()), az(entries.size());
  for (std::size_t m = 0; m < entries.size(); ++m) {
    const ContactHistory h = list_.histories(entries[m]);
    sx[m] = h.displacement.x, sy[m] = h.displacement.y, sz[m] = h.displacement.z;
    ax[m] = h.rolling.x, ay[m] = h.rolling.y, az[m] = h.rolling.z;
  }
  kernel(rebuilt_context, {owners.data(), partners.data(), sx.data(), sy.data(), sz.data(), 0, entries.size(), ax.data(),
                           ay.data(), az.data()});
  for (std::size_t m = 0; m < entries.size(); ++m) list_.setHistories(entries[m], {{sx[m], sy[m], sz[m]}, {ax[m], ay[m], az[m]}});
}

// Of `threads` threads in teams of two, team m takes pairs of slabs [P_m, P_m+1): a run holding
// about its share of the list's entries (slabs differ by tens of percent: the sample's ends are
// thinner), a share in proportion to its threads.
std::vector<std::size_t> Simulation::teamPairs(std::size_t threads) const {
  const std::size_t slabs = list_.slabCount(), pairs = (slabs + 1) / 2, teams = (threads + 1) / 2;
  const std::size_t entries = list_.entryCount();
  std::vector<std::size_t> first(teams + 1, pairs);
  first[0] = 0;
  std::size_t m = 1;
  for (std::size_t u = 0; u < pairs; ++u) {
    // A pair goes to the team whose share holds its middle entry.
    const std::size_t middle = (list_.slabEntryBegin(2 * u) + list_.slabEntryEnd(std::min(2 * u + 1, slabs - 1))) / 2;
    while (m < teams && middle * threads >= entries * std::min(threads, 2 * m)) first[m++] = u;
  }
  return first;
}

}  // namespace triax
