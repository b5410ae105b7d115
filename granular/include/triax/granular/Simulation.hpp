#pragma once
// A granular system in time: the bodies, the walls' current positions, the contact
// histories, and the step that advances them (the Model is what the run is; this is the state).
//
// One step, from forces F(t) at positions x(t):
//   1. integrate every body (Integrator.hpp) to v(t + dt/2), x(t + dt);
//   2. move the planes by dt times their velocity;
//   3. rebuild the neighbour list if any body moved more than skin/2 since the last build;
//   4. compute the contact forces at x(t + dt) with the velocities v(t + dt/2), advancing
//      each tangential displacement by v_t dt.
// The constructor computes the first forces (with no tangential increment).
//
// Threads: the force loop runs over the neighbour list's slabs, even slabs in parallel, then
// odd slabs; a pair only reaches into the next slab, so no two threads write one body, and
// every sum is taken in an order fixed by the state alone. Results are bitwise identical for
// any thread count.
#include <cstdint>
#include <utility>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Model.hpp"
#include "triax/granular/NeighborList.hpp"

namespace triax {

// Wall-clock seconds spent in each part of the step.
struct PhaseTimes {
  double neighbor = 0.0, pairs = 0.0, walls = 0.0, integrate = 0.0;
  double total() const { return neighbor + pairs + walls + integrate; }
};

class Simulation {
 public:
  Simulation(Model model, BodyStore bodies, int threads = 1);

  void advance(std::int64_t steps = 1);

  const Model& model() const { return model_; }
  const BodyStore& bodies() const { return bodies_; }
  double time() const { return time_; }
  std::int64_t stepCount() const { return step_; }

  int threads() const { return threads_; }
  void setThreads(int threads);

  // Current wall positions and velocities (a plane's normal is fixed by the model).
  const std::vector<PlaneWall>& planes() const { return planes_; }
  void setPlaneMotion(std::size_t k, const Vec3& point, const Vec3& velocity);

  // What the grains put on each wall at the last force pass.
  const std::vector<WallLoad>& planeLoads() const { return plane_loads_; }
  const WallLoad& cylinderLoad() const { return cylinder_load_; }

  // Touching body pairs at the last force pass.
  std::size_t pairContactCount() const { return pair_contacts_; }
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
  void computeForces(double dt_history);
  void computePairForces(std::size_t slab, double dt_history);
  WallLoad computeWallForces(std::size_t body, double dt_history, std::vector<WallLoad>& planes);
  void integrate();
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
  std::vector<double> mobility_;                  // per body, for the implicit dashpot
  std::vector<WallLoad> plane_loads_;
  WallLoad cylinder_load_;
  std::size_t pair_contacts_ = 0;
  PhaseTimes times_;
};

}  // namespace triax
