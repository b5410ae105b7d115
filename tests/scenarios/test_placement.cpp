// The initial configuration of the preparation: Gaussian diameters, random placement without
// more than the allowed overlap, inside the cylinder, reproducible from the seed.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "triax/granular/Error.hpp"
#include "triax/scenarios/RandomPlacement.hpp"

using namespace triax;

TEST_CASE("Diameters are Gaussian with the paper's mean and spread", "[preparation]") {
  std::mt19937_64 rng(7);
  const std::int64_t n = 200000;
  const std::vector<double> d = drawDiameters(n, 0.9e-3, 0.025e-3, rng);
  double mean = 0.0, var = 0.0, third = 0.0;
  for (const double x : d) mean += x / n;
  for (const double x : d) {
    var += (x - mean) * (x - mean) / (n - 1);
    third += std::pow((x - mean) / 0.025e-3, 3) / n;
  }
  // Standard errors: sd / sqrt(n) = 5.6e-8 m for the mean, sd / sqrt(2n) relative for the sd.
  CHECK(std::abs(mean - 0.9e-3) < 4.0 * 0.025e-3 / std::sqrt(double(n)));
  CHECK(std::abs(std::sqrt(var) / 0.025e-3 - 1.0) < 4.0 / std::sqrt(2.0 * n));
  CHECK(std::abs(third) < 4.0 * std::sqrt(15.0 / n));  // no skew
  std::size_t within_one_sd = 0;
  for (const double x : d) within_one_sd += std::abs(x - 0.9e-3) < 0.025e-3;
  CHECK(double(within_one_sd) / n == Approx(0.682689).margin(0.005));
}

TEST_CASE("Random placement: inside the cylinder, overlaps within the limit, reproducible", "[preparation]") {
  const double R = 4e-3, height = 12e-3, max_overlap = 0.01;
  std::mt19937_64 rng(3);
  const std::vector<double> d = drawDiameters(400, 0.9e-3, 0.025e-3, rng);
  std::vector<double> r(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) r[k] = 0.5 * d[k];
  std::mt19937_64 place_rng(5);
  const std::vector<Vec3> x = placeInCylinder(r, R, height, max_overlap, place_rng);

  double worst_overlap = 0.0, solid = 0.0;
  std::size_t touching = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    CHECK(std::hypot(x[i].x, x[i].y) <= R - r[i]);
    CHECK(x[i].z >= r[i]);
    CHECK(x[i].z <= height - r[i]);
    solid += 4.0 / 3.0 * std::numbers::pi * r[i] * r[i] * r[i];
    for (std::size_t j = 0; j < i; ++j) {  // every pair, not the grid: an independent check
      const double overlap = 1.0 - norm(x[i] - x[j]) / (r[i] + r[j]);
      worst_overlap = std::max(worst_overlap, overlap);
      touching += overlap > 0.0;
    }
  }
  INFO("solid fraction " << solid / (std::numbers::pi * R * R * height) << ", overlapping pairs " << touching);
  CHECK(worst_overlap <= max_overlap);
  CHECK(touching > 0);  // the limit is used, not avoided: at this density some pairs overlap

  std::mt19937_64 again(5);
  CHECK(placeInCylinder(r, R, height, max_overlap, again) == x);
  std::mt19937_64 other(6);
  CHECK(placeInCylinder(r, R, height, max_overlap, other) != x);
}

TEST_CASE("A cylinder too small for its grains is an error, not a hang", "[preparation]") {
  std::mt19937_64 rng(1);
  const std::vector<double> r(400, 0.45e-3);
  CHECK_THROWS_AS(placeInCylinder(r, 2e-3, 4e-3, 0.01, rng, 2000), InputError);
  const std::vector<double> big{3e-3};
  CHECK_THROWS_WITH(placeInCylinder(big, 2e-3, 10e-3, 0.01, rng), Catch::Contains("does not fit"));
}
