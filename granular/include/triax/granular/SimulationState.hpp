#pragma once
// The whole state of a Simulation besides its model and its membrane's lattice, as one value: a
// Simulation made from it goes on bit for bit as the one it was taken from. Its parts name their
// fields in StateFields (below), which the checkpoint walks; nothing else lists them.
#include <cstdint>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/NeighborList.hpp"
#include "triax/granular/Quaternion.hpp"
#include "triax/granular/StateFields.hpp"
#include "triax/granular/WallRows.hpp"
#include "triax/granular/Walls.hpp"

namespace triax {

struct SimulationState {
  BodyStore bodies;  // every array, in storage order
  double time = 0.0;  // [s]
  std::int64_t step = 0;
  std::vector<PlaneWall> planes;           // current poses and velocities
  std::vector<Quaternion> plane_rotations;  // per plane: rotation from the model's plane
  std::vector<WallLoad> plane_loads;          // with the membrane's carried nodes
  std::vector<WallLoad> plane_contact_loads;  // the grains' contacts alone
  WallLoad cylinder_load;
  WallRows walls;  // the grain-wall contacts, per body (storage order)
  NeighborListState list;
  std::vector<int> carried_by;        // per membrane node: the plane carrying it, or -1
  std::vector<Vec3> carried_offsets;  // per membrane node: its place in the plane's frame [m]
  std::vector<Vec3> carried_velocities;  // per membrane node: its sliding velocity in that frame [m/s]
  bool operator==(const SimulationState&) const = default;
};

template <>
struct StateFields<NeighborListState> {
  static constexpr auto fields() {
    using L = NeighborListState;
    return std::tuple{StateField{"offsets", &L::offsets},
                      StateField{"partners", &L::partners},
                      StateField{"owners", &L::owners},
                      StateField{"slab_begin", &L::slab_begin},
                      StateField{"history_x", &L::history_x},
                      StateField{"history_y", &L::history_y},
                      StateField{"history_z", &L::history_z},
                      StateField{"rolling_x", &L::rolling_x},
                      StateField{"rolling_y", &L::rolling_y},
                      StateField{"rolling_z", &L::rolling_z},
                      StateField{"candidate_offsets", &L::candidate_offsets},
                      StateField{"candidate_partners", &L::candidate_partners},
                      StateField{"", &L::body_rows}};  // its columns at this level
  }
};

template <>
struct StateFields<SimulationState> {
  static constexpr auto fields() {
    using S = SimulationState;
    return std::tuple{StateField{"bodies", &S::bodies},
                      StateField{"time_s", &S::time},
                      StateField{"step", &S::step},
                      StateField{"planes", &S::planes},
                      StateField{"plane_rotations", &S::plane_rotations},
                      StateField{"plane_loads", &S::plane_loads},
                      StateField{"plane_contact_loads", &S::plane_contact_loads},
                      StateField{"cylinder_load", &S::cylinder_load},
                      StateField{"", &S::walls},  // its fields at this level
                      StateField{"neighbors", &S::list},
                      StateField{"carried_by", &S::carried_by},
                      StateField{"carried_offsets", &S::carried_offsets},
                      StateField{"carried_velocities", &S::carried_velocities}};
  }
};

}  // namespace triax
