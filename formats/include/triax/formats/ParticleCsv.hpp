#pragma once
// Particle state files, CSV with a header line (docs/formats.md).
// Input columns: id,x,y,z,r,vx,vy,vz,wx,wy,wz, optional density and fixed, in any order.
// Output adds fx,fy,fz,tx,ty,tz,contacts (the contact forces and torques at the last force
// pass, and the number of touching partners); reading such a file ignores those columns, so
// one run's output is the next run's input. SI units throughout.
#include <string>

#include "triax/granular/BodyStore.hpp"

namespace triax {

struct ParticleFile {
  BodyStore bodies;
  bool has_density = false;  // the file gave a density column
  bool has_fixed = false;    // the file gave a fixed column
};

// Throws InputError naming the file and line of the first problem.
ParticleFile readParticleCsv(const std::string& path, double default_density);

// Writes rows sorted by id, with the optional columns the input had.
void writeParticleCsv(const std::string& path, const BodyStore& bodies, bool with_density, bool with_fixed,
                      bool overwrite);

}  // namespace triax
