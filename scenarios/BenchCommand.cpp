// triax bench: the reference workload of docs/performance.md, timed by phase; or a prepared
// sample's test step, with and without its membrane, and with the Simbody platen.
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <vector>

#include "Commands.hpp"
#include "ContactLoopBench.hpp"
#include "triax/coupling/PlatenCoupler.hpp"
#include "triax/granular/Error.hpp"
#include "triax/formats/PackingFile.hpp"
#include "triax/granular/Simulation.hpp"
#include "triax/scenarios/Preparation.hpp"
#include "triax/scenarios/SampleFiles.hpp"

namespace triax::cli {
namespace {

// printf on the job's rank 0 alone (the one that reports).
template <class... Values>
void report(const char* format, Values... values) {
  if (speaksForJob()) std::printf(format, values...);
}

void resetCommCounts() {
  if (parallel::MpiRankLink* link = jobLink()) link->resetCounts();
}

// Per rank, on a job of several: its bodies and ghosts, and what it sent and waited for a step
// since resetCommCounts (the figures of docs/performance.md's scaling model).
void reportRanks(const Simulation& sim, std::int64_t steps, double seconds) {
  parallel::MpiRankLink* link = jobLink();
  if (!link) return;
  const parallel::CommCounts c = link->counts();
  const double per_step = 1.0 / static_cast<double>(steps);
  const PhaseTimes& p = sim.phaseTimes();
  const std::vector<double> mine{static_cast<double>(sim.ownedCount()), static_cast<double>(sim.ghostCount()),
                                 c.messages * per_step, c.bytes * per_step, c.collectives * per_step,
                                 c.seconds * per_step, c.transfer_seconds * per_step,
                                 p.pairs * per_step, p.bodies * per_step, p.neighbor * per_step, p.membrane * per_step};
  constexpr std::size_t kValues = 11;
  const std::vector<double> all = link->gatherAll(mine);
  if (!speaksForJob()) return;
  for (std::size_t r = 0; r + kValues <= all.size(); r += kValues) {
    const double* v = &all[r];
    std::printf("    rank %zu: %.0f bodies, %.0f ghosts; a step: %.1f messages and %.1f kB to other ranks in %.1f "
                "collectives, %.1f us in MPI (%.1f %% of the step; %.1f us point to point)\n",
                r / kValues, v[0], v[1], v[2], 1e-3 * v[3], v[4], 1e6 * v[5], 100.0 * v[5] / (seconds * per_step),
                1e6 * v[6]);
    // The phases' times include the MPI calls made inside them.
    std::printf("      a step's phases: grain-grain contacts %.1f us, bodies %.1f us, neighbour list %.1f us, "
                "membrane %.1f us\n", 1e6 * v[7], 1e6 * v[8], 1e6 * v[9], 1e6 * v[10]);
  }
}

void runOnce(const Packing& packing, std::int64_t steps, int threads, KernelTarget kernel, double rolling_friction,
             double rolling_damping) {
  Model model;
  model.contact.rolling_friction = rolling_friction;
  model.contact.rolling_damping = rolling_damping;
  PackedSystem sys = makePackedSystem(packing, model, 7500.0, 0.01);
  const std::size_t n = sys.bodies.size();
  // On several ranks rank 0 reports (its own split and lists).
  Simulation sim = startJob(sys.model, sys.bodies, jobLink(), threads, kernel);
  int wall_contacts = sim.cylinderLoad().contacts;
  for (const auto& w : sim.planeLoads()) wall_contacts += w.contacts;
  char rolling[64] = "";
  if (rolling_friction > 0.0)
    std::snprintf(rolling, sizeof rolling, ", rolling friction %g, damping %g", rolling_friction, rolling_damping);
  report("%s, %s loops: %zu grains, step 0: %zu grain-grain contacts, %d grain-wall contacts%s\n",
              ranksAndThreads(threads).c_str(), kernelTargetName(sim.kernel()), n, sim.pairContactCount(),
              wall_contacts, rolling);
  sim.resetPhaseTimes();
  const std::size_t builds_before = sim.neighborList().builds(), refreshes_before = sim.neighborList().refreshes();
  resetCommCounts();
  const auto t0 = std::chrono::steady_clock::now();
  sim.advance(steps);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  reportRanks(sim, steps, seconds);
  const PhaseTimes& p = sim.phaseTimes();
  const double total = std::max(p.total(), 1e-30);
  report("  %lld steps in %.3f s: %.3e particle-steps/s\n", static_cast<long long>(steps), seconds,
              static_cast<double>(n) * static_cast<double>(steps) / seconds);
  report("  split: grain-grain contacts %.1f %%, bodies (integration, walls) %.1f %%, "
              "neighbour list %.1f %% (%zu rebuilds, %zu refreshes); a step: %.1f, %.1f and %.1f us\n",
              100 * p.pairs / total, 100 * p.bodies / total, 100 * p.neighbor / total,
              sim.neighborList().builds() - builds_before, sim.neighborList().refreshes() - refreshes_before,
              1e6 * p.pairs / static_cast<double>(steps), 1e6 * p.bodies / static_cast<double>(steps),
              1e6 * p.neighbor / static_cast<double>(steps));
  report("  lists (rank 0's): %zu candidates, %zu in the contact list\n", sim.neighborList().candidateCount(),
              sim.neighborList().entryCount());
  const std::size_t touching = sim.pairContactCount();
  const double kinetic = sim.calcKineticEnergy();
  report("  end: %zu grain-grain contacts, kinetic energy %.4e J, top plane force %.6e N\n", touching, kinetic,
         sim.planeLoads().at(1).force.z);
}

// The largest resident memory of the process so far [bytes].
double peakResidentBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return 1024.0 * static_cast<double>(usage.ru_maxrss);  // Linux gives kilobytes
}

// The cost of the membrane in a test step: the prepared sample with its membrane and the top
// platen moving down at 10 mm/s, against the same grains held by the preparation's rigid cylinder;
// then the test's step with the platen a Simbody body. One simulation at a time, so the peak
// memory is that of the largest.
void runSample(const std::string& dir, std::int64_t steps, std::int64_t warm_up, int threads, KernelTarget kernel) {
  const SampleFolder folder = readSampleFolder(dir);
  const PreparedSample& sample = folder.sample;
  const Vec3 platen_velocity{0.0, 0.0, -0.01};
  // Untimed first: the membrane's hand-over from the cylinder (its light nodes settle on the
  // grains) is not what a test step costs.
  auto time = [&](Simulation& sim, const char* what, const std::function<void(std::int64_t)>& advance, std::size_t n) {
    advance(warm_up);
    sim.resetPhaseTimes();
    const std::size_t builds = sim.neighborList().builds(), refreshes = sim.neighborList().refreshes();
    resetCommCounts();
    const auto t0 = std::chrono::steady_clock::now();
    advance(steps);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    reportRanks(sim, steps, seconds);
    const PhaseTimes& p = sim.phaseTimes();
    const double total = std::max(p.total(), 1e-30);
    report("  %s: %zu bodies, %zu list entries (rank 0's), %.1f steps/s (%.3f ms a step, %.1f ns a body-step); split: "
                "contacts %.1f %%, bodies %.1f %%, neighbour list %.1f %% (%zu rebuilds, %zu refreshes), membrane "
                "springs and pressure %.1f %%\n",
                what, n, sim.neighborList().entryCount(), static_cast<double>(steps) / seconds,
                1e3 * seconds / static_cast<double>(steps),
                1e9 * seconds / static_cast<double>(steps) / static_cast<double>(n),
                100 * p.pairs / total, 100 * p.bodies / total, 100 * p.neighbor / total,
                sim.neighborList().builds() - builds, sim.neighborList().refreshes() - refreshes, 100 * p.membrane / total);
    // The state it ends in, in full: the same for any rank and thread counts.
    const std::size_t touching = sim.pairContactCount();
    const double kinetic = sim.calcKineticEnergy();
    const WallLoad& top = sim.planeLoads()[kTopPlaten];
    report("    end: %zu grain-grain contacts, kinetic energy %.17g J, top platen force (%.17g, %.17g, %.17g) N, "
           "torque (%.17g, %.17g, %.17g) N m\n", touching, kinetic, top.force.x, top.force.y, top.force.z, top.torque.x,
           top.torque.y, top.torque.z);
    return seconds;
  };
  report("%s, %s loops, sample %s: %zu grains, %lld steps after %lld untimed, top platen at -10 mm/s\n",
              ranksAndThreads(threads).c_str(), kernelTargetName(resolveKernelTarget(kernel)), dir.c_str(), sample.grains.size(), static_cast<long long>(steps),
              static_cast<long long>(warm_up));

  const MembraneSystem m = withMembrane(sample);
  Model kinematic = m.model;
  kinematic.planes[kTopPlaten].velocity = platen_velocity;
  double t_with = 0.0, t_without = 0.0;
  {
    Simulation with = startJob(kinematic, m.bodies, jobLink(), threads, kernel);
    with.setMembrane(m.membrane, m.carried_by);
    t_with = time(with, "with the membrane", [&](std::int64_t n) { with.advance(n); }, m.bodies.size());
  }
  {
    Model rigid = kinematic;
    rigid.cylinder = CylinderWall{{0, 0, 0}, {0, 0, 1}, sample.radius()};
    Simulation without = startJob(rigid, sample.grains, jobLink(), threads, kernel);
    t_without = time(without, "rigid cylinder  ", [&](std::int64_t n) { without.advance(n); }, sample.grains.size());
  }
  report("  the membrane (%zu nodes: springs, pressure, node contacts) costs %.1f %% of a test step\n",
              m.membrane.nodeCount(), 100.0 * (t_with - t_without) / t_with);

  // The same membrane test with the top platen a free-tilting Simbody body (test A's).
  Simulation posed = startJob(m.model, m.bodies, jobLink(), threads, kernel);
  posed.setMembrane(m.membrane, m.carried_by);
  rigid::PlatenSpec spec;
  const Vec3 top = posed.planes()[kTopPlaten].point;
  spec.initial_position = {top.x, top.y, top.z};
  spec.axial_speed = -platen_velocity.z;
  coupling::PlatenCoupler coupler(std::move(posed), kTopPlaten, rigid::PlatenSystem(spec));
  double coupling_before = 0.0;
  const double t_coupled = time(coupler.granular(), "Simbody platen   ", [&](std::int64_t n) {
    coupling_before = coupler.couplingSeconds();
    coupler.advance(n);
  }, m.bodies.size());
  const double coupling = coupler.couplingSeconds() - coupling_before;
  report("  Simbody's step and the exchange: %.2f us a step, %.2f %% of a coupled test step\n",
              1e6 * coupling / static_cast<double>(steps), 100.0 * coupling / t_coupled);
  const double bodies = static_cast<double>(m.bodies.size());
  report("  peak resident memory (rank 0's) %.1f MB, %.0f bytes a body (grains and membrane nodes)\n",
              1e-6 * peakResidentBytes(), peakResidentBytes() / bodies);
}

}  // namespace

Runner addBenchCommand(CLI::App& app) {
  struct Options {
    std::string packing, sample;
    std::int64_t steps = 10000, warm_up = 2000;
    std::vector<int> threads;
    std::string kernel = "auto";
    bool contact_loop = false;
    double rolling_friction = 0.0, rolling_damping = 0.0;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "bench", "Time the reference workload: a packing in its cylinder, top plane moving down at 0.01 m/s");
  auto* packing_option = cmd->add_option("--packing", o->packing, "Packing file (tests/data/packing-27000.txt)");
  auto* sample_option = cmd->add_option("--sample", o->sample,
                                 "Instead: a prepared sample folder; times a test step with and without the membrane");
  packing_option->excludes(sample_option);
  sample_option->excludes(packing_option);
  auto* steps_option = cmd->add_option("--steps", o->steps, "Time steps to run (default 10000)");
  auto* warm_up_option =
      cmd->add_option("--warm-up", o->warm_up, "With --sample: untimed steps before each timing (default 2000)");
  cmd->add_flag("--contact-loop", o->contact_loop,
                "Instead: the contact loop alone over the packing's list, every instruction set this CPU runs in turn, "
                "one thread; --steps passes each (default 300)");
  auto* threads_option =
      cmd->add_option("--threads", o->threads, "Thread counts to run, e.g. --threads 1 2 (default: 1 and all cores)");
  auto* kernel_option =
      cmd->add_option("--kernel", o->kernel, kKernelOptionHelp);
  auto* rolling_option = cmd->add_option("--rolling-friction", o->rolling_friction,
                                         "With --packing: the grains' rolling friction mu_r (default 0: none)");
  auto* damping_option = cmd->add_option("--rolling-damping", o->rolling_damping,
                                         "With --rolling-friction: the rolling dashpot eta_r (default 0: none)");
  return [o, steps_option, warm_up_option, threads_option, kernel_option, rolling_option, damping_option]() {
    if (o->steps < 1) throw InputError("--steps must be at least 1");
    if (o->warm_up < 0) throw InputError("--warm-up must be zero or positive");
    if (warm_up_option->count() > 0 && o->sample.empty()) throw InputError("--warm-up goes with --sample");
    if (rolling_option->count() > 0 && (o->packing.empty() || o->contact_loop))
      throw InputError("--rolling-friction goes with --packing (the reference workload)");
    if (!(o->rolling_friction >= 0.0)) throw InputError("--rolling-friction must be zero or positive");
    if (damping_option->count() > 0 && rolling_option->count() == 0)
      throw InputError("--rolling-damping goes with --rolling-friction");
    if (!(o->rolling_damping >= 0.0)) throw InputError("--rolling-damping must be zero or positive");
    if (o->contact_loop) {
      if (!o->sample.empty() || o->packing.empty()) throw InputError("--contact-loop needs --packing FILE");
      if (threads_option->count() > 0 || kernel_option->count() > 0)
        throw InputError("--contact-loop runs every kernel on one thread: it takes no --threads or --kernel");
      runContactLoop(readPacking(o->packing), steps_option->count() > 0 ? o->steps : 300);
      return 0;
    }
    std::vector<int> threads = o->threads;
    if (threads.empty()) threads = {1, omp_get_num_procs()};
    threads.erase(std::unique(threads.begin(), threads.end()), threads.end());
    for (int t : threads)
      if (t < 1) throw InputError("--threads must be at least 1");
    const KernelTarget kernel = parseKernelTarget(o->kernel);
    if (!o->sample.empty()) {
      for (int t : threads) runSample(o->sample, o->steps, o->warm_up, t, kernel);
      return 0;
    }
    if (o->packing.empty()) throw InputError("give --packing FILE or --sample DIR");
    const Packing packing = readPacking(o->packing);
    for (int t : threads) runOnce(packing, o->steps, t, kernel, o->rolling_friction, o->rolling_damping);
    return 0;
  };
}

}  // namespace triax::cli
