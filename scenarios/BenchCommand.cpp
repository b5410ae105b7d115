// triax bench: the reference workload of docs/performance.md, timed by phase.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "Commands.hpp"
#include "triax/granular/Error.hpp"
#include "triax/granular/PackingFile.hpp"
#include "triax/granular/Simulation.hpp"

namespace triax::cli {
namespace {

void runOnce(const Packing& packing, std::int64_t steps, int threads, PairKernel kernel) {
  PackedSystem sys = makePackedSystem(packing, Model{}, 7500.0, 0.01);
  const std::size_t n = sys.bodies.size();
  Simulation sim(sys.model, std::move(sys.bodies), threads, kernel);
  int wall_contacts = sim.cylinderLoad().contacts;
  for (const auto& w : sim.planeLoads()) wall_contacts += w.contacts;
  std::printf("threads %d, %s loops: %zu grains, step 0: %zu grain-grain contacts, %d grain-wall contacts\n", threads,
              sim.pairKernel() == PairKernel::Avx512 ? "AVX-512" : "portable", n, sim.pairContactCount(),
              wall_contacts);
  sim.resetPhaseTimes();
  const std::size_t builds_before = sim.neighborList().builds();
  const auto t0 = std::chrono::steady_clock::now();
  sim.advance(steps);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const PhaseTimes& p = sim.phaseTimes();
  const double total = std::max(p.total(), 1e-30);
  std::printf("  %lld steps in %.3f s: %.3e particle-steps/s\n", static_cast<long long>(steps), seconds,
              static_cast<double>(n) * static_cast<double>(steps) / seconds);
  std::printf("  split: grain-grain contacts %.1f %%, bodies (integration, walls) %.1f %%, "
              "neighbour list %.1f %% (%zu rebuilds)\n",
              100 * p.pairs / total, 100 * p.bodies / total, 100 * p.neighbor / total,
              sim.neighborList().builds() - builds_before);
  std::printf("  end: %zu grain-grain contacts, kinetic energy %.4e J, top plane force %.6e N\n",
              sim.pairContactCount(), sim.calcKineticEnergy(), sim.planeLoads().at(1).force.z);
}

}  // namespace

Runner addBenchCommand(CLI::App& app) {
  struct Options {
    std::string packing;
    std::int64_t steps = 10000;
    std::vector<int> threads;
    std::string kernel = "auto";
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "bench", "Time the reference workload: a packing in its cylinder, top plane moving down at 0.01 m/s");
  cmd->add_option("--packing", o->packing, "Packing file (tests/data/packing-27000.txt)")->required();
  cmd->add_option("--steps", o->steps, "Time steps to run (default 10000)");
  cmd->add_option("--threads", o->threads, "Thread counts to run, e.g. --threads 1 2 (default: 1 and all cores)");
  cmd->add_option("--kernel", o->kernel, "Vector loops: auto (AVX-512 where the CPU has it), portable or avx512");
  return [o]() {
    if (o->steps < 1) throw InputError("--steps must be at least 1");
    std::vector<int> threads = o->threads;
    if (threads.empty()) threads = {1, omp_get_num_procs()};
    threads.erase(std::unique(threads.begin(), threads.end()), threads.end());
    for (int t : threads)
      if (t < 1) throw InputError("--threads must be at least 1");
    const PairKernel kernel = parsePairKernel(o->kernel);
    const Packing packing = readPacking(o->packing);
    for (int t : threads) runOnce(packing, o->steps, t, kernel);
    return 0;
  };
}

}  // namespace triax::cli
