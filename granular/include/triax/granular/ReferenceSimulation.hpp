#pragma once
// The plain reference: the model of docs/model.md written out a second time, on its own, and
// deliberately simple: an all-pairs contact search, one thread, no re-sorting, histories in
// ordered maps, and its own contact geometry, contact law, wall contacts and integrator (it
// shares none of the engine's physics code, only the body and model records). It is slow
// (O(N^2)) on purpose; the fast engine (Simulation) is tested against it.
#include <map>
#include <utility>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Model.hpp"

namespace triax {

class ReferenceSimulation {
 public:
  ReferenceSimulation(Model model, BodyStore bodies);
  void advance(std::int64_t steps = 1);

  const BodyStore& bodies() const { return bodies_; }
  // Touching pairs at the last force pass, as (lower id, higher id).
  const std::vector<std::pair<std::int64_t, std::int64_t>>& touchingPairs() const { return touching_; }
  // Tangential displacement of the lower id relative to the higher one.
  const std::map<std::pair<std::int64_t, std::int64_t>, Vec3>& pairHistories() const { return pair_history_; }
  // Rolling angle of the lower id relative to the higher one [rad] (none without rolling resistance).
  const std::map<std::pair<std::int64_t, std::int64_t>, Vec3>& pairRollingAngles() const { return pair_rolling_; }
  // Load the grains put on plane k: force, and torque about its point.
  const WallLoad& planeLoad(std::size_t k) const { return plane_loads_.at(k); }

 private:
  void integrate();
  void computeForces(double dt_history);

  Model model_;
  BodyStore bodies_;
  std::vector<PlaneWall> planes_;
  std::vector<WallLoad> plane_loads_;
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> pair_history_;
  std::map<std::pair<std::size_t, std::int64_t>, Vec3> wall_history_;
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> pair_rolling_;
  std::map<std::pair<std::size_t, std::int64_t>, Vec3> wall_rolling_;
  std::vector<std::pair<std::int64_t, std::int64_t>> touching_;
};

}  // namespace triax
