// triax bench --contact-loop: the grain-grain contact loop alone, compiled for each instruction
// set this CPU runs (KernelTarget.hpp), over the contact list of a packing at rest (its grains
// given fixed pseudo-random velocities and spins), one thread, the targets alternating; best and
// median times of many passes. This is how the
// "loop alone" figures of docs/performance.md are taken: run it with two builds to compare them.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "ContactLoopBench.hpp"
#include "triax/granular/NeighborList.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/KernelSet.hpp"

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
  const std::vector<KernelTarget> targets = supportedKernelTargets();
  const std::size_t count = targets.size();
  std::vector<LoopState> state(count, {std::vector<Wrench>(n + 1), std::vector<double>(entries),
                                       std::vector<double>(entries), std::vector<double>(entries)});
  std::vector<std::vector<double>> seconds(count);
  for (std::int64_t pass = 0; pass < passes; ++pass)
    for (std::size_t k = 0; k < count; ++k) {
      LoopState& s = state[k];
      const detail::PairContext context{sys.model.contact, sys.model.dt, sys.model.dt,   kin.data(),
                                        spin.data(),       s.wrench.data(), static_cast<std::uint32_t>(n)};
      const detail::PairRange range{list.owners.data(), list.partners.data(), s.sx.data(), s.sy.data(), s.sz.data(),
                                    0, entries};
      const auto pair_forces = detail::kernelSet(targets[k]).pair_forces;
      const auto t0 = std::chrono::steady_clock::now();
      pair_forces(context, range);
      seconds[k].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  std::printf("contact loop alone: %zu grains, %zu list entries, %lld passes each, one thread\n", n, entries,
              static_cast<long long>(passes));
  // Every target did the same passes from the same state: their wrenches agree with the scalar
  // target's (the last) to round-off.
  const std::vector<Wrench>& scalar = state.back().wrench;
  double largest = 0.0;
  for (std::size_t i = 0; i < n; ++i) largest = std::max(largest, norm(scalar[i].force));
  for (std::size_t k = 0; k < count; ++k) {
    std::vector<double>& t = seconds[k];
    std::sort(t.begin(), t.end());
    const double per = 1e9 / static_cast<double>(entries);
    double gap = 0.0;
    for (std::size_t i = 0; i < n; ++i) gap = std::max(gap, norm(state[k].wrench[i].force - scalar[i].force));
    std::printf("  %-7s best %.2f ns an entry, median %.2f ns; forces differ from scalar's by %.1e of the largest\n",
                kernelTargetName(targets[k]), per * t.front(), per * t[t.size() / 2], gap / std::max(largest, 1e-300));
  }
}

}  // namespace triax::cli
