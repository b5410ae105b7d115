#pragma once
// A granular system in time: the bodies, the walls' current positions, the contact
// histories, and the step that advances them (the Model is what the run is; this is the state).
//
// One step, from forces F(t) at positions x(t):
//   1. move the planes by dt times their velocity;
//   2. one pass over the bodies: integrate each (Integrator.hpp) to v(t + dt/2), x(t + dt),
//      then compute its wall contacts there and pack the records the contact loop reads;
//   3. rebuild the neighbour list if any body moved more than skin/2 since the last build;
//   4. add the grain-grain contact forces at x(t + dt), with the velocities v(t + dt/2).
// Every contact advances its tangential displacement by v_t dt. The constructor computes the
// first forces, with no tangential increment.
//
// Threads: the contact loop runs over the neighbour list's slabs, even slabs in parallel,
// then odd slabs; a pair only reaches into the next slab, so no two threads write one body.
// The body pass runs over fixed blocks of kBlock bodies, and wall loads are summed per block,
// then in block order. Every sum is taken in an order fixed by the state alone: results are
// bitwise identical for any thread count.
#include <cstdint>
#include <utility>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Model.hpp"
#include "triax/granular/NeighborList.hpp"
#include "triax/granular/detail/PairKernels.hpp"

namespace triax {

struct Touch;

// Wall-clock seconds spent in each part of the step.
struct PhaseTimes {
  double bodies = 0.0;    // integration, wall contacts, packing of the records
  double neighbor = 0.0;  // neighbour-list rebuilds
  double pairs = 0.0;     // grain-grain contacts
  double total() const { return bodies + neighbor + pairs; }
};

// Which grain-grain contact loop runs: the AVX-512 one where the CPU has it (Auto), or the
// portable scalar one. Both follow the same entry order; they agree to round-off.
enum class PairKernel { Auto, Portable, Avx512 };

class Simulation {
 public:
  Simulation(Model model, BodyStore bodies, int threads = 1, PairKernel kernel = PairKernel::Auto);

  void advance(std::int64_t steps = 1);

  const Model& model() const { return model_; }
  const BodyStore& bodies() const { return bodies_; }
  double time() const { return time_; }
  std::int64_t stepCount() const { return step_; }

  int threads() const { return threads_; }
  void setThreads(int threads);
  // Throws InputError for Avx512 on a CPU without it. Returns the loop in use.
  PairKernel setPairKernel(PairKernel kernel);
  PairKernel pairKernel() const { return kernel_; }

  // Current wall positions and velocities (a plane's normal is fixed by the model).
  const std::vector<PlaneWall>& planes() const { return planes_; }
  void setPlaneMotion(std::size_t k, const Vec3& point, const Vec3& velocity);

  // What the grains put on each wall at the last force pass.
  const std::vector<WallLoad>& planeLoads() const { return plane_loads_; }
  const WallLoad& cylinderLoad() const { return cylinder_load_; }

  // Touching body pairs at the last force pass.
  std::size_t pairContactCount() const;
  // Overlapping body pairs at the current positions, from the neighbour list, as
  // (lower id, higher id), sorted.
  std::vector<std::pair<std::int64_t, std::int64_t>> calcTouchingPairs() const;
  std::vector<PairHistory> pairHistories() const { return list_.exportHistories(bodies_.id); }
  const NeighborList& neighborList() const { return list_; }

  double calcKineticEnergy() const;   // translational + rotational [J]
  double calcElasticEnergy() const;   // stored in contacts, walls included [J]
  Vec3 calcLinearMomentum() const;    // [kg m/s]
  Vec3 calcAngularMomentum(const Vec3& origin) const;  // orbital + spin [kg m^2/s]

  const PhaseTimes& phaseTimes() const { return times_; }
  void resetPhaseTimes() { times_ = {}; }

 private:
  static constexpr std::size_t kBlock = 512;  // bodies per block of the body pass

  void updateBodies(bool integrate, double dt_history);
  void addWallForces(std::size_t begin, std::size_t end, double dt_history, WallLoad* plane_loads,
                     WallLoad& cylinder_load);
  void addWallContact(std::size_t body, const Touch& touch, double dt_history, Vec3& history,
                      const Vec3& reference, WallLoad& load);
  void addPairForces(double dt_history);
  void rebuildNeighbors();

  Model model_;
  BodyStore bodies_;
  int threads_ = 1;
  double time_ = 0.0;
  std::int64_t step_ = 0;
  std::vector<PlaneWall> planes_;
  NeighborList list_;
  std::vector<std::vector<Vec3>> plane_history_;  // per plane, per body: s of the body relative to the wall
  std::vector<Vec3> cylinder_history_;
  std::vector<std::uint16_t> wall_touch_;  // per body: bit w set if it touched plane w; bit 15: the cylinder
  std::vector<double> mobility_;           // per body: damping mobility of this step [1/kg]
  std::vector<std::uint16_t> near_;        // per body: the walls it may touch this step (body pass only)
  // Per-step packed copies for the contact loop, one padding record at the end (index N).
  std::vector<detail::KinematicRecord> kin_;
  std::vector<detail::SpinRecord> spin_;
  PairKernel kernel_ = PairKernel::Portable;
  std::vector<WallLoad> block_loads_;  // per block: the planes' loads, then the cylinder's
  std::vector<WallLoad> plane_loads_;
  WallLoad cylinder_load_;
  PhaseTimes times_;
};

}  // namespace triax
