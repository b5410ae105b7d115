#include "triax/scenarios/SampleTiling.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <unordered_map>
#include <vector>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

// Kept grains on a grid of cells one largest diameter wide, to find the ones a new grain overlaps.
class KeptGrains {
 public:
  explicit KeptGrains(double cell) : cell_(cell) {}

  // The largest overlap of a sphere (x, r) with a kept one, relative to the smaller radius.
  double relativeOverlap(const Vec3& x, double r) const {
    double worst = 0.0;
    const auto [cx, cy, cz] = cellOf(x);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto found = cells_.find(key(cx + dx, cy + dy, cz + dz));
          if (found == cells_.end()) continue;
          for (const std::size_t k : found->second) {
            const double overlap = r + radius_[k] - norm(x - position_[k]);
            worst = std::max(worst, overlap / std::min(r, radius_[k]));
          }
        }
    return worst;
  }

  void add(const Vec3& x, double r) {
    const auto [cx, cy, cz] = cellOf(x);
    cells_[key(cx, cy, cz)].push_back(position_.size());
    position_.push_back(x);
    radius_.push_back(r);
  }

 private:
  struct Cell {
    std::int64_t x, y, z;
  };
  Cell cellOf(const Vec3& x) const {
    return {static_cast<std::int64_t>(std::floor(x.x / cell_)), static_cast<std::int64_t>(std::floor(x.y / cell_)),
            static_cast<std::int64_t>(std::floor(x.z / cell_))};
  }
  static std::int64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return ((x + (1 << 20)) << 42) | ((y + (1 << 20)) << 21) | (z + (1 << 20));
  }

  double cell_;
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells_;
  std::vector<Vec3> position_;
  std::vector<double> radius_;
};

}  // namespace

PreparedSample tileSample(const PreparedSample& sample, double scale, TilingReport& report) {
  if (!(scale >= 1.0 && std::isfinite(scale))) throw InputError("the scale must be at least 1, got " + std::to_string(scale));
  const BodyStore& g = sample.grains;
  const double d = sample.config.grains.diameter_mean, margin = 2.0 * d;
  const double R = sample.radius(), H = sample.top_z - sample.bottom_z;
  const double half_side = (R - margin) / std::numbers::sqrt2, prism_height = H - 2.0 * margin;
  if (!(half_side > 2.0 * d && prism_height > 4.0 * d))
    throw InputError("the sample is too small to tile: its inner prism would be under four grains wide");
  // The prism's grains, relative to its lower corner.
  std::vector<std::size_t> prism;
  double r_max = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Vec3& x = g.position[i];
    if (std::abs(x.x) < half_side && std::abs(x.y) < half_side && x.z > sample.bottom_z + margin &&
        x.z < sample.top_z - margin) {
      prism.push_back(i);
      r_max = std::max(r_max, g.radius[i]);
    }
  }
  const double R_new = scale * R, H_new = scale * H, side = 2.0 * half_side;
  const Vec3 corner{-half_side, -half_side, sample.bottom_z + margin};
  const auto across = static_cast<std::int64_t>(std::ceil(R_new / side));
  const auto up = static_cast<std::int64_t>(std::ceil(H_new / prism_height));

  report = {};
  report.prism_grains = static_cast<std::int64_t>(prism.size());
  KeptGrains kept(2.0 * r_max);
  PreparedSample out;
  out.config = sample.config;
  out.config.sample.diameter = 2.0 * R_new;
  out.config.sample.height = scale * sample.config.sample.height;
  out.bottom_z = 0.0;
  out.top_z = H_new;
  double volume = 0.0;
  for (std::int64_t k = 0; k < up; ++k)
    for (std::int64_t j = -across; j < across; ++j)
      for (std::int64_t i = -across; i < across; ++i) {
        const Vec3 shift = Vec3{side * static_cast<double>(i), side * static_cast<double>(j), prism_height * static_cast<double>(k)} - corner;
        bool used = false;
        for (const std::size_t p : prism) {
          const Vec3 x = g.position[p] + shift;
          const double r = g.radius[p];
          if (std::hypot(x.x, x.y) > R_new - r || x.z < r || x.z > H_new - r) continue;
          if (kept.relativeOverlap(x, r) > 1e-2) {
            ++report.seam_dropped;
            continue;
          }
          kept.add(x, r);
          used = true;
          SphereSpec s = g.spec(p);
          s.id = static_cast<std::int64_t>(out.grains.size());
          s.position = x;
          s.velocity = {};
          s.angular_velocity = {};
          out.grains.add(s);
          volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
        }
        report.copies += used;
      }
  out.config.grains.count = static_cast<std::int64_t>(out.grains.size());
  out.config.validate();
  report.solid_fraction = volume / (std::numbers::pi * R_new * R_new * H_new);
  return out;
}

}  // namespace triax
