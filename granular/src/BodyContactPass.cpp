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
// Where some body has moved more, the slab is left for later: after the pass the list is
// refreshed (or rebuilt), and the contacts of the left slabs' bodies run on the new list.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include "Stopwatch.hpp"
#include "triax/granular/Simulation.hpp"
#include "triax/granular/detail/Integration.hpp"

namespace triax {
namespace {

using detail::Clock;
using detail::secondsSince;

// Spins a while, then yields: the thread waited for may have lost its core.
void pauseBriefly(int spins) {
#if defined(__x86_64__) || defined(__i386__)
  if (spins < 4096) return _mm_pause();
#endif
  std::this_thread::yield();
}

}  // namespace

void Simulation::bodyContactPass(bool integrate, double dt_history) {
  const auto t0 = Clock::now();
  BodyStore& b = bodies_;
  const std::size_t n = b.size();
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  const std::size_t per_block = planes_.size() + 1;  // block_loads_: the planes', then the cylinder's
  block_loads_.assign(blocks * per_block, WallLoad{});
  block_moved2_.assign(blocks, 0.0);
  near_.resize(n);
  const std::size_t slabs = list_.slabCount();
  const std::size_t pairs = (slabs + 1) / 2;  // pair u: slabs 2u and 2u + 1
  slab_left_.assign(slabs, 0);
  const std::size_t threads_wanted = static_cast<std::size_t>(threads_);
  std::vector<double> busy(threads_wanted, 0.0), sweeping(threads_wanted, 0.0);
  // Per step: blocks free (0), being swept (1) or swept (2); pairs claimed; even slabs' contacts done.
  std::vector<std::atomic<std::uint8_t>> block_state(blocks), pair_claimed(pairs), even_done(slabs);
  for (auto& f : block_state) f.store(0, std::memory_order_relaxed);
  for (auto& f : pair_claimed) f.store(0, std::memory_order_relaxed);
  for (auto& f : even_done) f.store(0, std::memory_order_relaxed);

  const detail::SweepContext sweep_context{integrate,
                                           model_.dt,
                                           model_.gravity,
                                           list_.listedPositions().data(),
                                           {planes_.data(), planes_.size(), model_.cylinder ? &*model_.cylinder : nullptr},
                                           model_.tangential_damping,
                                           near_.data(),
                                           kin_.data(),
                                           spin_.data(),
                                           &orientation_,
                                           uncheckedSpeed2(integrate)};
  const detail::PairContext pair_context{model_.contact, model_.dt, dt_history, kin_.data(), spin_.data(),
                                         b.wrench.data(), static_cast<std::uint32_t>(n)};
  const auto pair_kernel = kernels_.pair_forces;
  const double half_skin = 0.5 * list_.contactSkin(), limit2 = half_skin * half_skin;
  const auto bodyStart = [&](std::size_t s) -> std::size_t { return s < slabs ? list_.slabBegin(s) : n; };

  double moved2 = 0.0, speed2 = 0.0;
  std::int64_t bad = -1, out_of_order = -1;
  int left = 0;
#pragma omp parallel num_threads(threads_) reduction(max : moved2, speed2, bad, left, out_of_order)
  {
    const std::size_t threads = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::vector<std::size_t> first_pair = teamPairs(threads);
    const std::size_t team_begin = first_pair[t / 2], team_end = first_pair[t / 2 + 1];
    const bool from_top = t % 2 == 1;
    const auto t_start = Clock::now();
    double waited = 0.0;
    const auto waitFor = [&](const std::atomic<std::uint8_t>& flag, std::uint8_t value) {
      if (flag.load(std::memory_order_acquire) == value) return;
      const auto w0 = Clock::now();
      for (int spins = 0; flag.load(std::memory_order_acquire) != value; ++spins) pauseBriefly(spins);
      waited += secondsSince(w0);
    };
    // Block blk swept, by this thread if no other has claimed it.
    const auto sweep = [&](std::size_t blk) {
      std::uint8_t expected = 0;
      if (!block_state[blk].compare_exchange_strong(expected, 1, std::memory_order_acq_rel))
        return waitFor(block_state[blk], 2);
      const auto s0 = Clock::now();
      const detail::IntegrationSweep done = sweepBlock(blk, sweep_context, dt_history);
      block_moved2_[blk] = done.moved2;
      moved2 = std::max(moved2, done.moved2);
      speed2 = std::max(speed2, done.speed2);
      if (done.first_bad != SIZE_MAX) bad = std::max(bad, static_cast<std::int64_t>(done.first_bad));
      sweeping[t] += secondsSince(s0);
      block_state[blk].store(2, std::memory_order_release);
    };
    // The blocks holding bodies [begin, end) swept, upwards or downwards.
    const auto sweepBodies = [&](std::size_t begin, std::size_t end, bool downwards) {
      if (begin >= end) return;
      const std::size_t lo = begin / kBlock, hi = (end - 1) / kBlock;
      for (std::size_t k = 0; k <= hi - lo; ++k) sweep(downwards ? hi - k : lo + k);
    };
    // Slab k's contacts, if the list holds every touching pair among the bodies they reach.
    // They must run after every block they reach is swept, and an odd slab's after the even
    // slabs on either side: checked every time, so a missing wait fails at once (a race
    // otherwise shows only now and then, as a sum taken in another order).
    const auto contactsOf = [&](std::size_t k) {
      const std::size_t reach_end = bodyStart(std::min(k + 2, slabs));
      double reach_moved2 = 0.0;
      bool in_order = k % 2 == 0 || (even_done[k - 1].load(std::memory_order_acquire) == 1 &&
                                      (k + 1 == slabs || even_done[k + 1].load(std::memory_order_acquire) == 1));
      for (std::size_t blk = bodyStart(k) / kBlock; blk < blocks && blk * kBlock < reach_end; ++blk) {
        in_order = in_order && block_state[blk].load(std::memory_order_acquire) == 2;
        reach_moved2 = std::max(reach_moved2, block_moved2_[blk]);
      }
      if (!in_order) out_of_order = std::max(out_of_order, static_cast<std::int64_t>(k));
      if (reach_moved2 > limit2) {
        slab_left_[k] = 1;
        left = 1;
      } else {
        pair_kernel(pair_context, {list_.owners.data(), list_.partners.data(), list_.history_x.data(),
                                   list_.history_y.data(), list_.history_z.data(), list_.slabEntryBegin(k),
                                   list_.slabEntryEnd(k)});
      }
      if (k % 2 == 0) even_done[k].store(1, std::memory_order_release);
    };
    // Odd slab k's contacts, once the even slabs on either side are done.
    const auto oddContactsOf = [&](std::size_t k) {
      if (k >= slabs) return;
      waitFor(even_done[k - 1], 1);
      if (k + 1 < slabs) waitFor(even_done[k + 1], 1);
      contactsOf(k);
    };
    // Pair u's flag: bit 0, the pair is claimed; bit 1, so is the odd slab 2u + 1, where the two
    // threads of a team meet (whichever is free first runs it).
    const auto claim = [&](std::size_t u) { return (pair_claimed[u].fetch_or(1, std::memory_order_acq_rel) & 1) == 0; };
    const auto claimOdd = [&](std::size_t u) { return (pair_claimed[u].fetch_or(2, std::memory_order_acq_rel) & 2) == 0; };

    if (!from_top) {
      std::size_t u = team_begin;
      for (; u < team_end && claim(u); ++u) {
        sweepBodies(bodyStart(2 * u), bodyStart(2 * u + 2), false);
        contactsOf(2 * u);
        if (u > team_begin) contactsOf(2 * u - 1);  // the odd slab below, after both its even neighbours
      }
      // Met the other thread at pair u: help sweep it (from below), then the odd slab under it.
      if (u < team_end) sweepBodies(bodyStart(2 * u), bodyStart(2 * u + 2), false);
      if (u > team_begin && claimOdd(u - 1)) oddContactsOf(2 * u - 1);
    } else {
      std::size_t u = team_end;
      for (; u > team_begin && claim(u - 1); --u) {
        sweepBodies(bodyStart(2 * u - 2), bodyStart(2 * u), true);
        contactsOf(2 * u - 2);
        oddContactsOf(2 * u - 1);  // the even slab above it is this thread's or the next team's
      }
      // Met the other thread at pair u - 1, its last: help sweep it (from above), and take its
      // odd slab if the other thread has not yet.
      if (u > team_begin) {
        sweepBodies(bodyStart(2 * u - 2), bodyStart(2 * u), true);
        if (claimOdd(u - 1)) oddContactsOf(2 * u - 1);
      }
    }
    // Blocks beyond the slabs, if any.
    sweepBodies(bodyStart(slabs), n, false);
    busy[t] = secondsSince(t_start) - waited;
  }
  if (integrate) bodies_behind_ = true;
  if (out_of_order >= 0)
    throw std::logic_error("slab " + std::to_string(out_of_order) + "'s contacts ran before the bodies they reach were " +
                           "integrated or before the slabs beside it were done, at step " + std::to_string(step_ + 1) +
                           " (a missing wait between threads)");
  if (bad >= 0)
    throw std::runtime_error("body " + std::to_string(b.id[bad]) + " has a non-finite state at step " +
                             std::to_string(step_ + 1) + " (time step too large for the contact stiffness?)");
  plane_contact_loads_.assign(planes_.size(), WallLoad{});
  cylinder_load_ = {};
  for (std::size_t k = 0; k < blocks; ++k) {
    const WallLoad* loads = &block_loads_[k * per_block];
    for (std::size_t w = 0; w < planes_.size(); ++w) plane_contact_loads_[w] += loads[w];
    cylinder_load_ += loads[per_block - 1];
  }
  plane_loads_ = plane_contact_loads_;  // the membrane's carried nodes add theirs
  // The pass's time, split between the body pass and the contacts as the threads spent it.
  const double pass = secondsSince(t0);
  const double total_busy = std::accumulate(busy.begin(), busy.end(), 0.0);
  const double swept_share = total_busy > 0 ? std::accumulate(sweeping.begin(), sweeping.end(), 0.0) / total_busy : 0.5;
  times_.bodies += pass * swept_share;
  times_.pairs += pass * (1.0 - swept_share);

  if (integrate) displacement_bound_ += model_.dt * std::sqrt(speed2);
  if (integrate && moved2 > limit2) {
    const auto t1 = Clock::now();
    remakeContactList(left != 0, dt_history);
    times_.neighbor += secondsSince(t1);
  }
}

// The speed below which a body has certainly stayed within half the contact skin of where it was
// when the contact list was made, this step included: no body has moved more than
// displacement_bound_ since then, and this step moves it by its new speed times dt. The sweep
// need not check those bodies (the decisions are the same: they are below the limit either way).
// A thousandth of the room is kept back for rounding. Negative (check all) while a plane carries
// membrane nodes: those are put in place, not moved by their velocity.
double Simulation::uncheckedSpeed2(bool integrate) const {
  const double room = (1.0 - 1e-3) * 0.5 * list_.contactSkin() - displacement_bound_;
  if (!integrate || !carried_nodes_.empty() || !(room > 0.0)) return -1.0;
  const double speed = room / model_.dt;
  return speed * speed;
}

// One block of the body pass: each body integrated, then its wall contacts while the block is in
// cache; the membrane nodes among its bodies gathered, those a plane carries put in place.
detail::IntegrationSweep Simulation::sweepBlock(std::size_t block, const detail::SweepContext& context,
                                                double dt_history) {
  const std::size_t n = bodies_.size(), per_block = planes_.size() + 1;
  const std::size_t begin = block * kBlock, end = std::min(n, begin + kBlock);
  const auto sweep = kernels_.integrate;
  const detail::IntegrationSweep done = sweep(bodies_, begin, end, context);
  WallLoad* loads = &block_loads_[block * per_block];
  addWallForces(block, dt_history, loads, loads[per_block - 1]);
  gatherNodes(begin, end);
  placeCarriedNodes(begin, end);
  return done;
}

// After a pass where some body moved contact_skin/2: refreshes the list (or rebuilds it), then
// runs the contacts of the slabs the pass left, on the new list, one thread, in entry order
// (after a refresh straight on the list's slab ranges; after a rebuild, which re-sorts the
// bodies, on the pairs gathered by their old rows).
void Simulation::remakeContactList(bool slabs_left, double dt_history) {
  // Per body, in the old order: its row was left (its slab's contacts did not run).
  std::vector<std::uint8_t> row_left;
  if (slabs_left) {
    row_left.assign(bodies_.size(), 0);
    for (std::size_t k = 0; k < slab_left_.size(); ++k)
      if (slab_left_[k]) std::fill(row_left.begin() + list_.slabBegin(k), row_left.begin() + list_.slabEnd(k), 1);
  }
  syncPositions();  // all a refresh reads; a rebuild brings the rest up to date
  std::vector<std::uint32_t> order;  // new body k was old body order[k]; empty: the same order
  if (list_.refresh(bodies_, threads_)) displacement_bound_ = 0.0;
  else order = rebuildNeighbors();
  if (!slabs_left) return;
  const detail::PairContext context{model_.contact, model_.dt, dt_history, kin_.data(), spin_.data(),
                                    bodies_.wrench.data(), static_cast<std::uint32_t>(bodies_.size())};
  const auto kernel = kernels_.pair_forces;
  if (order.empty()) {  // refreshed: the same bodies and slabs, a left slab's pairs are its entries
    for (std::size_t k = 0; k < slab_left_.size(); ++k)
      if (slab_left_[k])
        kernel(context, {list_.owners.data(), list_.partners.data(), list_.history_x.data(), list_.history_y.data(),
                         list_.history_z.data(), list_.slabEntryBegin(k), list_.slabEntryEnd(k)});
    return;
  }
  // Rebuilt: a pair's row was that of its lower old index.
  const auto oldIndex = [&](std::uint32_t i) { return order[i]; };
  std::vector<std::uint32_t> owners, partners;
  std::vector<std::size_t> entries;
  for (std::size_t e = 0; e < list_.entryCount(); ++e) {
    const std::uint32_t i = list_.owners[e], j = list_.partners[e];
    if (row_left[std::min(oldIndex(i), oldIndex(j))]) {
      entries.push_back(e);
      owners.push_back(i);
      partners.push_back(j);
    }
  }
  std::vector<double> sx(entries.size()), sy(entries.size()), sz(entries.size());
  for (std::size_t m = 0; m < entries.size(); ++m) {
    sx[m] = list_.history_x[entries[m]];
    sy[m] = list_.history_y[entries[m]];
    sz[m] = list_.history_z[entries[m]];
  }
  kernel(context, {owners.data(), partners.data(), sx.data(), sy.data(), sz.data(), 0, entries.size()});
  for (std::size_t m = 0; m < entries.size(); ++m) list_.setHistory(entries[m], {sx[m], sy[m], sz[m]});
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
