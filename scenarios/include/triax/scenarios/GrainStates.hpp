#pragma once
// The grain states triax analyze compares: a snapshot of a run (RUNDIR@9%, RUNDIR@0.09, or a
// snapshot file) or a particle CSV file (docs/formats.md). Grains sorted by id.
#include <cstdint>
#include <string>
#include <vector>

#include "triax/granular/Quaternion.hpp"
#include "triax/granular/Vec3.hpp"

namespace triax {

struct GrainSnapshot {
  std::string source;    // what was read (a snapshot file or a CSV file)
  bool is_snapshot = false;
  double axial_strain = 0.0;  // of a snapshot; NaN for a CSV file
  std::vector<std::int64_t> id;
  std::vector<Vec3> position, angular_velocity;
  std::vector<Quaternion> orientation;  // empty where the state does not say (particle CSV files)
  std::vector<double> radius;
  // The engine's contacts of each grain (snapshots of runs): with other grains, and with anything
  // (grains, membrane nodes, platens). Empty where the state does not say (particle CSV files:
  // both; snapshots of older runs: the first).
  std::vector<int> grain_contacts, all_contacts;
};

// Throws InputError naming the problem (no such run, no snapshot near that strain, bad file).
GrainSnapshot readGrainState(const std::string& spec);

}  // namespace triax
