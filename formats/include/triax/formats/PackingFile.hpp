#pragma once
// The benchmark packing format (tests/data/packing-27000.txt): '#' header lines, one of
// which names the container ("cylinder ... radius R; bottom plane z=0; top plane z=H"),
// then one sphere per line "x y z radius" in metres. Grains are at rest.
#include <string>
#include <vector>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Model.hpp"

namespace triax {

struct PackedSphere {
  Vec3 position;   // [m]
  double radius;   // [m]
};

struct Packing {
  std::vector<PackedSphere> spheres;
  double cylinder_radius = 0.0;  // [m]
  double bottom_z = 0.0;         // [m]
  double top_z = 0.0;            // [m]
};

// Throws InputError naming the line of the first problem.
Packing readPacking(const std::string& path);

// The packing in its container as a runnable system (the reference workload of
// docs/performance.md): grains at rest with ids 1..N in file order, the inner cylinder, a
// fixed bottom plane and a top plane moving along -z at top_speed [m/s]. With top_z > 0 only
// the grains wholly below top_z are kept and the top plane is put there.
struct PackedSystem {
  Model model;
  BodyStore bodies;
};
PackedSystem makePackedSystem(const Packing& packing, const Model& base, double density, double top_speed,
                              double top_z = 0.0);

}  // namespace triax
