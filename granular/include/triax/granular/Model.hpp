#pragma once
// What a granular run is: the contact law, the time step, gravity, the neighbour skins and
// the walls. Fixed for the run (walls' current positions are state, in Simulation).
#include <cstddef>
#include <optional>
#include <vector>

#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/Walls.hpp"

namespace triax {

// How the tangential dashpot is integrated (docs/model.md, "The tangential dashpot").
enum class TangentialDamping {
  Explicit,         // g_t as given: unstable for the paper's g_t at dt = 1e-6 s
  ImplicitPair,     // linearly implicit per contact, M = the pair's own mobility
  ImplicitNetwork,  // linearly implicit, M scaled by each body's contact count (default)
};

// A body's wall flags are 16 bits: one per plane, and the last for the cylinder
// (detail/Integration.hpp), so a model holds at most 15 planes.
inline constexpr std::size_t kMaxPlanes = 15;

struct Model {
  ContactParams contact;
  TangentialDamping tangential_damping = TangentialDamping::ImplicitNetwork;
  double dt = 1e-6;     // [s]
  Vec3 gravity;         // [m/s^2]
  // Neighbour lists (NeighborList.hpp; defaults measured fastest, docs/performance.md):
  double skin = 1e-4;          // skin of the candidates built on the cell grid [m]
  double contact_skin = 1e-5;  // skin of the contact list the force loop walks [m], <= skin
  std::vector<PlaneWall> planes;
  std::optional<CylinderWall> cylinder;
  // Friction coefficient of a body on a plane (lubricated platens: 0); none: contact.mu, the
  // grains' own. The cylinder always takes contact.mu.
  std::optional<double> plane_friction;

  // The law of a body on a plane: contact with plane_friction as its mu where one is given.
  ContactParams planeContact() const {
    ContactParams law = contact;
    if (plane_friction) law.mu = *plane_friction;
    return law;
  }

  // Throws InputError naming the first impossible value.
  void validate() const;
};

}  // namespace triax
