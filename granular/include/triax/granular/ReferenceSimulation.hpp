#pragma once
// The plain reference: the same model stepped with an all-pairs contact search, one thread,
// no re-sorting and histories in an ordered map. It is slow (O(N^2)) on purpose; the fast
// engine (Simulation) is tested against it.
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

 private:
  void computeForces(double dt_history);

  Model model_;
  BodyStore bodies_;
  std::vector<PlaneWall> planes_;
  std::map<std::pair<std::int64_t, std::int64_t>, Vec3> pair_history_;
  std::map<std::pair<std::size_t, std::int64_t>, Vec3> wall_history_;  // (wall, id); the cylinder is wall planes.size()
  std::vector<std::pair<std::int64_t, std::int64_t>> touching_;
};

}  // namespace triax
