// The per-grain measures against exact answers: the shear intensity of affine fields, void
// ratios of lattice packings, and power cells that tile what they cover.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "triax/analysis/LocalMeasures.hpp"
#include "triax/granular/Error.hpp"

using namespace triax;
using namespace triax::analysis;

namespace {

// Grains on a jittered cubic grid, 1 mm apart, radii 0.3-0.5 mm: a generic weighted triangulation.
GrainState jitteredGrains(int side, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> jitter(-0.15e-3, 0.15e-3), radius(0.3e-3, 0.5e-3);
  GrainState s;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < side; ++k) {
        s.position.push_back({i * 1e-3 + jitter(random), j * 1e-3 + jitter(random), k * 1e-3 + jitter(random)});
        s.radius.push_back(radius(random));
      }
  return s;
}

std::vector<Vec3> moved(const GrainState& s, const double a[3][3], const Vec3& shift) {
  std::vector<Vec3> out;
  for (const Vec3& x : s.position)
    out.push_back(x + Vec3{a[0][0] * x.x + a[0][1] * x.y + a[0][2] * x.z, a[1][0] * x.x + a[1][1] * x.y + a[1][2] * x.z,
                           a[2][0] * x.x + a[2][1] * x.y + a[2][2] * x.z} +
                  shift);
  return out;
}

std::size_t interiorCount(const LocalMeasures& m) {
  std::size_t n = 0;
  for (const auto b : m.boundary) n += b == 0;
  return n;
}

// Equal touching spheres of radius r on a lattice given by its cell's basis points, side^3 cells.
GrainState lattice(const std::vector<Vec3>& basis, double cell, double r, int side) {
  GrainState s;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < side; ++k)
        for (const Vec3& b : basis) {
          s.position.push_back(cell * (Vec3{static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)} + b));
          s.radius.push_back(r);
        }
  return s;
}

}  // namespace

TEST_CASE("S and the maximum shear of simple shear and of axisymmetric strain", "[analysis]") {
  // Simple shear u_x = gamma y: principal strains -gamma/2, 0, gamma/2.
  const double gamma = 0.03;
  const double shear[3][3] = {{0.0, gamma, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  CHECK(maximumShear(shear) == Approx(gamma / 2).epsilon(1e-12));
  CHECK(shearIntensity(shear) == Approx(gamma / 2).epsilon(1e-12));
  // Axisymmetric compression along z with lateral swelling: -e, e/2, e/2, plus a volume change
  // (which neither measure sees).
  const double e = 0.02, v = 0.004;
  const double axisymmetric[3][3] = {{e / 2 + v, 0.0, 0.0}, {0.0, e / 2 + v, 0.0}, {0.0, 0.0, -e + v}};
  CHECK(maximumShear(axisymmetric) == Approx(0.75 * e).epsilon(1e-12));
  CHECK(shearIntensity(axisymmetric) == Approx(e).epsilon(1e-12));
  CHECK(shearIntensity(axisymmetric) / maximumShear(axisymmetric) == Approx(4.0 / 3.0).epsilon(1e-12));
  // Any gradient: the deviatoric principal strains d1 <= d2 <= d3 sum to 0, so S = max(-d1, d3)
  // lies between (d3 - d1) / 2 (d2 = 0) and 4/3 of it (d2 = d1 or d3).
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> entry(-0.02, 0.02);
  for (int trial = 0; trial < 1000; ++trial) {
    double g[3][3];
    for (auto& row : g)
      for (double& component : row) component = entry(random);
    const double m = maximumShear(g), S = shearIntensity(g);
    REQUIRE(S >= m * (1 - 1e-12));
    REQUIRE(S <= 4.0 / 3.0 * m * (1 + 1e-12));
  }
  // A rotation alone strains nothing.
  const double spin[3][3] = {{0.0, -0.01, 0.0}, {0.01, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  CHECK(std::abs(maximumShear(spin)) < 1e-15);
}

TEST_CASE("An affine displacement gives every interior grain the S of that field", "[analysis]") {
  const GrainState s = jitteredGrains(8, 1);
  std::mt19937_64 random(2);
  std::uniform_real_distribution<double> entry(-0.02, 0.02);
  double a[3][3];
  for (auto& row : a)
    for (double& v : row) v = entry(random);
  const LocalMeasures m = computeLocalMeasures(s, moved(s, a, {3e-4, -1e-4, 2e-4}));
  const double exact = shearIntensity(a), exact_shear = maximumShear(a);
  REQUIRE(exact > 1e-3);
  REQUIRE(interiorCount(m) > 200);
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    if (m.boundary[i]) {
      REQUIRE(m.shear_intensity[i] == 0.0);
      REQUIRE(m.maximum_shear[i] == 0.0);
      continue;
    }
    REQUIRE(m.shear_intensity[i] == Approx(exact).margin(1e-10));
    REQUIRE(m.maximum_shear[i] == Approx(exact_shear).margin(1e-10));
  }
}

TEST_CASE("Rigid rotation, dilation and simple shear: S = 0, 0 and gamma / 2", "[analysis]") {
  const GrainState s = jitteredGrains(6, 3);
  auto worst = [&](const double a[3][3], double expected) {
    const LocalMeasures m = computeLocalMeasures(s, moved(s, a, {}));
    double w = 0.0;
    for (std::size_t i = 0; i < s.position.size(); ++i)
      if (!m.boundary[i]) w = std::max(w, std::abs(m.shear_intensity[i] - expected));
    return w;
  };
  const double rotation[3][3] = {{0, -0.03, 0.01}, {0.03, 0, -0.02}, {-0.01, 0.02, 0}};  // u = w x x
  CHECK(worst(rotation, 0.0) < 1e-14);
  const double dilation[3][3] = {{0.05, 0, 0}, {0, 0.05, 0}, {0, 0, 0.05}};
  CHECK(worst(dilation, 0.0) < 1e-14);
  const double gamma = 0.04;
  const double shear[3][3] = {{0, gamma, 0}, {0, 0, 0}, {0, 0, 0}};  // u_x = gamma y
  CHECK(worst(shear, gamma / 2) < 1e-14);
  // A finite turn by theta about z: the symmetric part of R - I is diag(c - 1, c - 1, 0), so the
  // small-strain measure of the paper gives S = 2 (1 - cos theta) / 3, second order in theta.
  const double theta = 0.3, c = std::cos(theta), sn = std::sin(theta);
  const double turn[3][3] = {{c - 1, -sn, 0}, {sn, c - 1, 0}, {0, 0, 0}};
  CHECK(worst(turn, 2 * (1 - c) / 3) < 1e-13);
}

TEST_CASE("Void ratios of lattice packings: simple cubic, body-centred, face-centred", "[analysis]") {
  const double r = 0.45e-3;
  struct Case {
    const char* name;
    std::vector<Vec3> basis;
    double cell, expected;
  };
  const double bcc = 4 * r / std::sqrt(3.0), fcc = 2 * std::sqrt(2.0) * r;
  const Case cases[] = {
      {"simple cubic", {{0, 0, 0}}, 2 * r, 6 / std::numbers::pi - 1},
      {"body-centred cubic", {{0, 0, 0}, {0.5, 0.5, 0.5}}, bcc, 8 / (std::numbers::pi * std::sqrt(3.0)) - 1},
      {"face-centred cubic", {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}}, fcc, 3 * std::sqrt(2.0) / std::numbers::pi - 1},
  };
  for (const Case& k : cases) {
    DYNAMIC_SECTION(k.name) {
      const GrainState s = lattice(k.basis, k.cell, r, 6);
      const LocalMeasures m = computeLocalMeasures(s, s.position);
      REQUIRE(interiorCount(m) > 20);
      std::size_t defined = 0;
      for (std::size_t i = 0; i < s.position.size(); ++i) {
        if (m.boundary[i]) continue;
        REQUIRE(m.shear_intensity[i] == 0.0);  // no displacement
        if (std::isnan(m.void_ratio[i])) continue;
        ++defined;
        REQUIRE(m.void_ratio[i] == Approx(k.expected).margin(1e-9));
      }
      CHECK(defined > 10);
    }
  }
}

TEST_CASE("Bounded power cells tile what they cover (Monte Carlo over the power distance)", "[analysis]") {
  const GrainState s = jitteredGrains(7, 5);
  const LocalMeasures m = computeLocalMeasures(s, s.position);
  // Each random point belongs to the grain of least power distance |x - p|^2 - r^2.
  std::mt19937_64 random(6);
  std::uniform_real_distribution<double> coordinate(-1e-3, 7e-3);
  const int samples = 300000;
  std::vector<int> hits(s.position.size(), 0);
  for (int n = 0; n < samples; ++n) {
    const Vec3 x{coordinate(random), coordinate(random), coordinate(random)};
    std::size_t best = 0;
    double least = 1e300;
    for (std::size_t i = 0; i < s.position.size(); ++i) {
      const double power = norm2(x - s.position[i]) - s.radius[i] * s.radius[i];
      if (power < least) least = power, best = i;
    }
    ++hits[best];
  }
  const double box = std::pow(8e-3, 3);
  double sum = 0.0, estimate = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    if (std::isnan(m.cell_volume[i])) continue;
    REQUIRE(m.cell_volume[i] > 0.0);
    sum += m.cell_volume[i];
    const double mc = box * hits[i] / samples;
    estimate += mc;
    worst = std::max(worst, std::abs(mc / m.cell_volume[i] - 1.0));
  }
  // About 125 cells of about 1 mm^3, 580 points each: 4 % one sigma per cell, 0.4 % for all.
  CHECK(sum == Approx(estimate).epsilon(0.01));
  CHECK(worst < 0.25);
  INFO("union " << sum << " m^3 against the Monte Carlo " << estimate << "; worst cell " << worst);
}

TEST_CASE("Hull and hidden grains are boundary grains, and bad input is refused", "[analysis]") {
  GrainState s = jitteredGrains(5, 7);
  // A tiny grain next to a big one's centre: its weight hides it from the regular triangulation.
  s.position.push_back(s.position[62] + Vec3{1e-6, 0, 0});
  s.radius.push_back(1e-6);
  const LocalMeasures m = computeLocalMeasures(s, s.position);
  CHECK(m.boundary.back() == 1);
  CHECK(m.boundary[0] == 1);   // a corner of the grid is on the hull
  CHECK(m.boundary[62] == 0);  // the middle of the grid is not
  std::vector<Vec3> fewer(s.position.begin(), s.position.end() - 1);
  CHECK_THROWS_AS(computeLocalMeasures(s, fewer), InputError);
  s.radius[3] = -1e-4;
  CHECK_THROWS_WITH(computeLocalMeasures(s, s.position), Catch::Contains("grain 3"));
}
