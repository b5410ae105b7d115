// The rebuild of Simulation: what the simulation holds per body (the store, the wall contacts'
// histories, the damping mobility) into rows, sorted and moved by the rank domain
// (RankDomain::rebuild), and back into the simulation's arrays for the new window.
#include "triax/granular/Simulation.hpp"

namespace triax {

Simulation::RebuiltRows Simulation::rebuild(std::vector<std::uint8_t> row_deferred) {
  syncBodies();
  const std::size_t n = bodies_.size();
  if (row_deferred.empty()) row_deferred.assign(n, 0);
  // The store moves out (bodies_ gets the new window's below); the others are made for this.
  detail::TravellingRows rows{std::move(bodies_), wall_contacts_.toPerBody(planes_.size(), detail::kCylinderBit),
                              std::vector<double>(n), std::vector<std::uint64_t>(n), std::move(row_deferred)};
  const std::uint64_t old_first = domain_.window().first_index;
  for (std::size_t i = 0; i < n; ++i) rows.mobility[i] = kinematics_[i].mobility, rows.old_index[i] = old_first + i;
  rows = domain_.rebuild(std::move(rows), list_, {model_.skin, model_.contact_skin, kBlock, threads_, planes_.size()});

  const std::size_t m = rows.bodies.size();
  bodies_ = std::move(rows.bodies);
  wall_contacts_.reset(m, kBlock);
  wall_contacts_.fromPerBody(rows.walls, detail::kCylinderBit);
  resizeRecords(m);
  packRecords(&rows.mobility);
  displacement_bound_ = 0.0;
  if (membrane_.present()) {
    membrane_.reindex(bodies_, rows.old_index, old_first, n, {domain_.ownedBegin(), domain_.ownedEnd(), domain_.link()});
    // This step's, which the old owner gathered: a new owner shares them.
    membrane_.gather(0, m, kinematics_);
  }
  return {std::move(rows.old_index), std::move(rows.row_deferred)};
}

}  // namespace triax
