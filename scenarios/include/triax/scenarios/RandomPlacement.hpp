#pragma once
// The initial configuration of the preparation: grains with Gaussian diameters, placed one by
// one at random in a solid cylinder, a placement being accepted when it overlaps no grain
// placed before by more than max_overlap (r_i + r_j) and lies inside the cylinder.
// Reproducible: the random numbers come from std::mt19937_64 turned into doubles and normal
// deviates by code of this file, so a seed gives the same sample with any standard library.
#include <cstdint>
#include <random>
#include <vector>

#include "triax/granular/Vec3.hpp"

namespace triax {

// Uniform in [0, 1) from the top 53 bits.
double uniform01(std::mt19937_64& rng);
// Standard normal deviate (Box-Muller, both values used in turn).
class NormalDeviates {
 public:
  double next(std::mt19937_64& rng);

 private:
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// count diameters from N(mean, sd), redrawn while not positive.
std::vector<double> drawDiameters(std::int64_t count, double mean, double sd, std::mt19937_64& rng);

// Centres for spheres of the given radii in the cylinder of radius R around the z axis, from
// z = 0 to z = height: each sphere lies wholly inside (rho <= R - r, r <= z <= height - r).
// Throws InputError if some sphere finds no place in max_attempts tries (the cylinder is too full).
std::vector<Vec3> placeInCylinder(const std::vector<double>& radii, double R, double height, double max_overlap,
                                  std::mt19937_64& rng, std::int64_t max_attempts = 1'000'000);

}  // namespace triax
