#include "triax/scenarios/RandomPlacement.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "triax/granular/Error.hpp"

namespace triax {

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double NormalDeviates::next(std::mt19937_64& rng) {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u = 1.0 - uniform01(rng);  // (0, 1]: the logarithm is finite
  const double v = uniform01(rng);
  const double radius = std::sqrt(-2.0 * std::log(u));
  spare_ = radius * std::sin(2.0 * std::numbers::pi * v);
  has_spare_ = true;
  return radius * std::cos(2.0 * std::numbers::pi * v);
}

std::vector<double> drawDiameters(std::int64_t count, double mean, double sd, std::mt19937_64& rng) {
  NormalDeviates normal;
  std::vector<double> d(static_cast<std::size_t>(count));
  for (auto& x : d) {
    do x = mean + sd * normal.next(rng);
    while (!(x > 0.0));
  }
  return d;
}

namespace {

// Cells of edge >= the largest diameter: an overlapping sphere lies in the 27 cells around.
class PlacementGrid {
 public:
  PlacementGrid(double R, double height, double cell)
      : origin_{-R, -R, 0.0}, n_{count(2 * R, cell), count(2 * R, cell), count(height, cell)},
        edge_{2 * R / n_[0], 2 * R / n_[1], height / n_[2]},
        cells_(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2]) {}

  template <class Visit>
  bool none_near(const Vec3& x, Visit&& overlaps) const {
    const auto c = coords(x);
    for (int k = std::max(0, c[2] - 1); k <= std::min(n_[2] - 1, c[2] + 1); ++k)
      for (int j = std::max(0, c[1] - 1); j <= std::min(n_[1] - 1, c[1] + 1); ++j)
        for (int i = std::max(0, c[0] - 1); i <= std::min(n_[0] - 1, c[0] + 1); ++i)
          for (const std::uint32_t other : cells_[index(i, j, k)])
            if (overlaps(other)) return false;
    return true;
  }
  void add(const Vec3& x, std::uint32_t sphere) {
    const auto c = coords(x);
    cells_[index(c[0], c[1], c[2])].push_back(sphere);
  }

 private:
  static int count(double length, double cell) { return std::max(1, static_cast<int>(length / cell)); }
  std::array<int, 3> coords(const Vec3& x) const {
    const double p[3] = {x.x - origin_.x, x.y - origin_.y, x.z - origin_.z};
    std::array<int, 3> c{};
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>(p[a] / edge_[a]), 0, n_[a] - 1);
    return c;
  }
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * n_[1] + j) * n_[0] + i;
  }

  Vec3 origin_;
  std::array<int, 3> n_;
  std::array<double, 3> edge_;
  std::vector<std::vector<std::uint32_t>> cells_;
};

}  // namespace

std::vector<Vec3> placeInCylinder(const std::vector<double>& radii, double R, double height, double max_overlap,
                                  std::mt19937_64& rng, std::int64_t max_attempts) {
  const double r_max = radii.empty() ? 0.0 : *std::max_element(radii.begin(), radii.end());
  PlacementGrid grid(R, height, 2.0 * r_max);
  const double keep = 1.0 - max_overlap;  // centres at least keep (r_i + r_j) apart
  std::vector<Vec3> x(radii.size());
  for (std::size_t s = 0; s < radii.size(); ++s) {
    const double r = radii[s];
    if (!(R - r > 0.0 && height - 2.0 * r > 0.0))
      throw InputError("sphere " + std::to_string(s) + " (radius " + std::to_string(r) + " m) does not fit the cylinder");
    bool placed = false;
    for (std::int64_t attempt = 0; attempt < max_attempts && !placed; ++attempt) {
      // Uniform over the disc of radius R - r, and over [r, height - r].
      const double rho = (R - r) * std::sqrt(uniform01(rng));
      const double angle = 2.0 * std::numbers::pi * uniform01(rng);
      const Vec3 p{rho * std::cos(angle), rho * std::sin(angle), r + (height - 2.0 * r) * uniform01(rng)};
      placed = grid.none_near(p, [&](std::uint32_t other) {
        const double reach = keep * (r + radii[other]);
        return norm2(p - x[other]) < reach * reach;
      });
      if (placed) x[s] = p;
    }
    if (!placed)
      throw InputError("no place found for sphere " + std::to_string(s) + " of " + std::to_string(radii.size()) +
                       " in " + std::to_string(max_attempts) + " tries: the cylinder is too full");
    grid.add(x[s], static_cast<std::uint32_t>(s));
  }
  return x;
}

}  // namespace triax
