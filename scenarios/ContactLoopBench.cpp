// triax bench --contact-loop: the grain-grain contact loop alone, portable and AVX-512, over the
// contact list of a packing at rest (its grains given fixed pseudo-random velocities and spins),
// one thread, the two loops alternating; best and median times of many passes. This is how the
// "loop alone" figures of docs/performance.md are taken: run it with two builds to compare them.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "ContactLoopBench.hpp"
#include "triax/granular/NeighborList.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax::cli {
namespace {

struct LoopState {
  std::vector<Wrench> wrench;
  std::vector<double> sx, sy, sz;
};

}  // namespace

void runContactLoop(const Packing& packing, std::int64_t passes) {
  PackedSystem sys = makePackedSystem(packing, Model{}, 7500.0, 0.01);
  BodyStore& b = sys.bodies;
  NeighborList list;
  list.build(b, sys.model.skin, sys.model.contact_skin, 1);
  const std::size_t n = b.size(), entries = list.entryCount();
  std::vector<detail::KinematicRecord> kin(n + 1);
  std::vector<detail::SpinRecord> spin(n + 1);
  for (std::size_t i = 0; i < n; ++i) {
    // Velocities of a few mm/s and spins of a few rad/s, so that some contacts slide.
    b.velocity[i] = {1e-3 * static_cast<double>(i * 7 % 11) - 5e-3, 1e-3 * static_cast<double>(i * 3 % 7) - 3e-3, 1e-3};
    b.angular_velocity[i] = {0.5 * static_cast<double>(i * 5 % 9) - 2.0, 1.0, -0.3};
    detail::packRecords(b, i, 2.0 * b.inv_mass[i], kin[i], spin[i]);
  }
  kin[n] = {1e30, 1e30, 1e30, 0.0, 0.0, 0.0, 0.0, 0.0};  // the padding record
  const bool vector_loop = detail::avx512Available();
  std::vector<LoopState> state(2, {std::vector<Wrench>(n + 1), std::vector<double>(entries), std::vector<double>(entries),
                                   std::vector<double>(entries)});
  std::vector<std::vector<double>> seconds(2);
  for (std::int64_t pass = 0; pass < passes; ++pass)
    for (int k = 0; k < (vector_loop ? 2 : 1); ++k) {
      LoopState& s = state[k];
      const detail::PairContext context{sys.model.contact, sys.model.dt, sys.model.dt,   kin.data(),
                                        spin.data(),       s.wrench.data(), static_cast<std::uint32_t>(n)};
      const detail::PairRange range{list.owners.data(), list.partners.data(), s.sx.data(), s.sy.data(), s.sz.data(),
                                    0, entries};
      const auto t0 = std::chrono::steady_clock::now();
      (k == 0 ? detail::pairForcesPortable : detail::pairForcesAvx512)(context, range);
      seconds[k].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  std::printf("contact loop alone: %zu grains, %zu list entries, %lld passes each, one thread\n", n, entries,
              static_cast<long long>(passes));
  const char* names[2] = {"portable", "AVX-512 "};
  for (int k = 0; k < (vector_loop ? 2 : 1); ++k) {
    std::vector<double>& t = seconds[k];
    std::sort(t.begin(), t.end());
    const double per = 1e9 / static_cast<double>(entries);
    std::printf("  %s: best %.2f ns an entry, median %.2f ns\n", names[k], per * t.front(), per * t[t.size() / 2]);
  }
  if (!vector_loop) {
    std::printf("  (no AVX-512 on this CPU, or TRIAX_NO_AVX512 set)\n");
    return;
  }
  // Both loops did the same passes from the same state: their wrenches agree to round-off.
  double largest = 0.0, gap = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Wrench &p = state[0].wrench[i], &v = state[1].wrench[i];
    largest = std::max(largest, norm(p.force));
    gap = std::max(gap, norm(p.force - v.force));
  }
  std::printf("  forces of the two loops after the passes differ by %.1e of the largest\n", gap / std::max(largest, 1e-300));
}

}  // namespace triax::cli
