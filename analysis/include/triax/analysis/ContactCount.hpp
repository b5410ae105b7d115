#pragma once
// Coordination numbers of a state: per grain, the grains it overlaps (|x_i - x_j| < r_i + r_j).
#include <span>
#include <vector>

#include "triax/granular/Vec3.hpp"

namespace triax::analysis {

std::vector<int> countContacts(std::span<const Vec3> position, std::span<const double> radius);

}  // namespace triax::analysis
