// The body pass and the grain-grain contact loop of a step, fused (Simulation.hpp, steps 2-4).
//
// Each thread takes a run of slabs (threadSlabs, boundaries on even slabs) and the blocks of
// their bodies. It integrates its blocks in order and runs a slab's contacts as soon as the
// bodies they reach (the slab and the next one) are integrated, while their records are still in
// its core's cache. Sums keep the order of the unfused step: a body's wrench gets its wall
// contacts (in the sweep of its block), then the contacts of even slabs, then those of odd
// slabs. So an odd slab's contacts wait for those of the even slab above it, and a thread's last
// (odd) slab waits for the next thread to have integrated its first slabs and run the first even
// one, which that thread does first (a flag, not a barrier). Which thread takes which slab or
// block changes no sum: the split between threads is balanced on measured times.
//
// A slab's contacts run on the contact list as it stands when every body they reach has moved
// less than contact_skin/2 since it was made (then the list holds every touching pair there).
// Where some body has moved more, the slab is left for later: after the pass the list is
// refreshed (or rebuilt), and the contacts of the left slabs' bodies run on the new list.
#include <omp.h>

#include <algorithm>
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
  slab_left_.assign(slabs, 0);
  const std::size_t threads_wanted = static_cast<std::size_t>(threads_);
  if (extra_blocks_.size() < threads_wanted + 1) extra_blocks_.resize(threads_wanted + 1, 0);
  std::vector<double> busy(threads_wanted, 0.0), sweeping(threads_wanted, 0.0);
  std::vector<std::size_t> extra_cap(threads_wanted, 0);  // per thread: most blocks it can take below its slabs
  std::size_t team = 1;

  const detail::SweepContext sweep_context{integrate,
                                           model_.dt,
                                           model_.gravity,
                                           list_.listedPositions().data(),
                                           {planes_.data(), planes_.size(), model_.cylinder ? &*model_.cylinder : nullptr},
                                           model_.tangential_damping,
                                           near_.data(),
                                           mobility_.data(),
                                           kin_.data(),
                                           spin_.data(),
                                           &orientation_};
  const detail::PairContext pair_context{model_.contact, model_.dt, dt_history, kin_.data(), spin_.data(),
                                         b.wrench.data(), static_cast<std::uint32_t>(n)};
  const auto pair_kernel = kernel_ == PairKernel::Avx512 ? detail::pairForcesAvx512 : detail::pairForcesPortable;
  const double half_skin = 0.5 * list_.contactSkin(), limit2 = half_skin * half_skin;
  const auto bodyStart = [&](std::size_t s) -> std::size_t { return s < slabs ? list_.slabBegin(s) : n; };
  const auto blockOf = [&](std::size_t body) { return body >= n ? blocks : body / kBlock; };

  std::vector<std::atomic<int>> ready(threads_wanted);  // thread t has run its first slab's contacts
  double moved2 = 0.0;
  std::int64_t bad = -1;
  int left = 0;
#pragma omp parallel num_threads(threads_) reduction(max : moved2, bad, left)
  {
    const std::size_t threads = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::vector<std::size_t> first = threadSlabs(threads);
    // Blocks: those whose last body lies in the thread's slabs, and extra_blocks_[t] below them.
    std::vector<std::size_t> first_block(threads + 1, blocks);
    first_block[0] = 0;
    for (std::size_t u = 1; u < threads; ++u) {
      const std::size_t own = blockOf(bodyStart(first[u]));
      first_block[u] = own - std::min(extra_blocks_[u], own - first_block[u - 1]);
      if (u == t) extra_cap[t] = own - first_block[u - 1];
    }
    if (t == 0) team = threads;
    const std::size_t a = first[t], e = first[t + 1], last_block = first_block[t + 1];
    std::size_t swept = first_block[t];
    const auto t_start = Clock::now();
    double waited = 0.0;

    bool next_ready = t + 1 == threads;
    const auto awaitNext = [&] {
      if (next_ready) return;
      const auto w0 = Clock::now();
      for (int spins = 0; !(next_ready = ready[t + 1].load(std::memory_order_acquire) != 0); ++spins) pauseBriefly(spins);
      waited += secondsSince(w0);
    };
    // Integrates own blocks until the bodies below body_end are done (by this thread or the next).
    const auto sweepThrough = [&](std::size_t body_end) {
      const auto s0 = Clock::now();
      bool any = false;
      for (; swept < last_block && swept * kBlock < body_end; ++swept, any = true) {
        const detail::IntegrationSweep done = sweepBlock(swept, sweep_context, dt_history);
        block_moved2_[swept] = done.moved2;
        moved2 = std::max(moved2, done.moved2);
        if (done.first_bad != SIZE_MAX) bad = std::max(bad, static_cast<std::int64_t>(done.first_bad));
      }
      if (any) sweeping[t] += secondsSince(s0);
      if (std::min(n, swept * kBlock) < body_end) awaitNext();
    };
    // Slab k's contacts, if the list holds every touching pair among the bodies they reach.
    const auto contactsOf = [&](std::size_t k) {
      const std::size_t reach_end = bodyStart(std::min(k + 2, slabs));
      double reach_moved2 = 0.0;
      for (std::size_t blk = blockOf(bodyStart(k)); blk < blocks && blk * kBlock < reach_end; ++blk)
        reach_moved2 = std::max(reach_moved2, block_moved2_[blk]);
      if (reach_moved2 > limit2) {
        slab_left_[k] = 1;
        left = 1;
        return;
      }
      pair_kernel(pair_context, {list_.owners.data(), list_.partners.data(), list_.history_x.data(),
                                 list_.history_y.data(), list_.history_z.data(), list_.slabEntryBegin(k),
                                 list_.slabEntryEnd(k)});
    };
    const auto signal = [&] {
      if (t > 0) ready[t].store(1, std::memory_order_release);
    };

    if (a == e) {  // no slabs: pass the next thread's flag on
      sweepThrough(bodyStart(e));
      awaitNext();
      signal();
    }
    for (std::size_t k = a; k < e; ++k) {
      sweepThrough(bodyStart(std::min(k + 2, slabs)));
      if (k % 2 == 0) {
        contactsOf(k);
        if (k == a) signal();
        if (k > a) contactsOf(k - 1);  // after the even slab above it
      } else if (k + 1 == e) {
        awaitNext();  // the next thread's first (even) slab is done
        contactsOf(k);
      }
    }
    sweepThrough(bodyStart(e));
    busy[t] = secondsSince(t_start) - waited;
  }
  if (integrate) bodies_behind_ = true;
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
  busy.resize(team);
  extra_cap.resize(team);
  balanceThreads(busy, extra_cap);
  // The pass's time, split between the body pass and the contacts as the threads spent it.
  const double pass = secondsSince(t0);
  const double total_busy = std::accumulate(busy.begin(), busy.end(), 0.0);
  const double swept_share = total_busy > 0 ? std::accumulate(sweeping.begin(), sweeping.end(), 0.0) / total_busy : 0.5;
  times_.bodies += pass * swept_share;
  times_.pairs += pass * (1.0 - swept_share);

  if (integrate && moved2 > limit2) {
    const auto t1 = Clock::now();
    remakeContactList(left != 0, dt_history);
    times_.neighbor += secondsSince(t1);
  }
}

// One block of the body pass: each body integrated, then its wall contacts while the block is in
// cache; the membrane nodes among its bodies gathered, those a plane carries put in place.
detail::IntegrationSweep Simulation::sweepBlock(std::size_t block, const detail::SweepContext& context,
                                                double dt_history) {
  const std::size_t n = bodies_.size(), per_block = planes_.size() + 1;
  const std::size_t begin = block * kBlock, end = std::min(n, begin + kBlock);
  const auto sweep = kernel_ == PairKernel::Avx512 ? detail::integrateAvx512 : detail::integratePortable;
  const detail::IntegrationSweep done = sweep(bodies_, begin, end, context);
  WallLoad* loads = &block_loads_[block * per_block];
  addWallForces(block, dt_history, loads, loads[per_block - 1]);
  gatherNodes(begin, end);
  placeCarriedNodes(begin, end);
  return done;
}

// After a pass where some body moved contact_skin/2: refreshes the list (or rebuilds it), then
// runs the contacts of the slabs the pass left, on the new list, one thread, in entry order.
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
  if (!list_.refresh(bodies_, threads_)) order = rebuildNeighbors();
  if (!slabs_left) return;
  // A pair's row was that of its lower old index.
  const auto oldIndex = [&](std::uint32_t i) { return order.empty() ? i : order[i]; };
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
  const detail::PairContext context{model_.contact, model_.dt, dt_history, kin_.data(), spin_.data(),
                                    bodies_.wrench.data(), static_cast<std::uint32_t>(bodies_.size())};
  const auto kernel = kernel_ == PairKernel::Avx512 ? detail::pairForcesAvx512 : detail::pairForcesPortable;
  kernel(context, {owners.data(), partners.data(), sx.data(), sy.data(), sz.data(), 0, entries.size()});
  for (std::size_t m = 0; m < entries.size(); ++m) list_.setHistory(entries[m], {sx[m], sy[m], sz[m]});
}

// Moves a block of the body pass at a time to the thread that finished earlier, at each
// boundary (the upper thread takes extra blocks below its slabs). Results do not depend on it.
void Simulation::balanceThreads(const std::vector<double>& busy, const std::vector<std::size_t>& extra_cap) {
  constexpr double kMargin = 2e-6;  // [s] about the time of a block's sweep: no dithering below it
  for (std::size_t t = 1; t < busy.size(); ++t) {
    std::size_t& extra = extra_blocks_[t];
    extra = std::min(extra, extra_cap[t]);
    if (busy[t - 1] > busy[t] + kMargin && extra < extra_cap[t]) ++extra;
    else if (busy[t] > busy[t - 1] + kMargin && extra > 0) --extra;
  }
}

// Of `threads` threads, thread t takes slabs [S_t, S_t+1): a run holding about its share of the
// list's entries (slabs differ by tens of percent: the sample's ends are thinner), its first slab
// even (the contact order needs it), rounded up so the upper thread has the smaller share and
// balanceThreads evens it out with blocks of the body pass.
std::vector<std::size_t> Simulation::threadSlabs(std::size_t threads) const {
  const std::size_t slabs = list_.slabCount();
  const std::size_t entries = list_.entryCount();
  std::vector<std::size_t> first(threads + 1, slabs);
  first[0] = 0;
  std::size_t t = 1;
  for (std::size_t k = 0; k < slabs; ++k) {
    // A slab goes to the thread whose share holds its middle entry.
    const std::size_t middle = (list_.slabEntryBegin(k) + list_.slabEntryEnd(k)) / 2;
    while (t < threads && middle >= entries * t / threads) first[t++] = k;
  }
  for (std::size_t u = 1; u < threads; ++u) first[u] = std::min(slabs, (first[u] + 1) & ~std::size_t{1});
  return first;
}

}  // namespace triax
