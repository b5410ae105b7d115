// The tiling of a prepared sample into a larger one (SampleTiling.hpp): every grain inside the
// new cylinder and platens, no two overlapping beyond the seam tolerance (against all pairs),
// the cylinder filled as densely as the prism it is tiled from, and bad scales refused.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "triax/granular/Error.hpp"
#include "triax/scenarios/SampleTiling.hpp"

using namespace triax;

namespace {

// Grains of diameter d on a simple cubic lattice, touching, in a cylinder of R = 6 d, H = 12 d
// (a stand-in for a prepared packing: any packing tiles the same way).
PreparedSample latticeSample() {
  PreparedSample s;
  const double d = s.config.grains.diameter_mean, R = 6 * d, H = 12 * d;
  s.config.sample.diameter = 2 * R;
  s.config.sample.height = H;
  s.bottom_z = 0.0;
  s.top_z = H;
  for (int k = 0; k < 12; ++k)
    for (int j = -6; j < 6; ++j)
      for (int i = -6; i < 6; ++i) {
        const Vec3 x{(i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d};
        if (std::hypot(x.x, x.y) > R - 0.5 * d) continue;
        SphereSpec g;
        g.id = static_cast<std::int64_t>(s.grains.size());
        g.position = x;
        g.radius = 0.5 * d;
        g.density = s.config.grains.density;
        g.velocity = {1e-3, 0, 0};
        s.grains.add(g);
      }
  s.config.grains.count = static_cast<std::int64_t>(s.grains.size());
  return s;
}

}  // namespace

TEST_CASE("A tiled sample fills a cylinder k times the size, inside it, without overlaps", "[tiling]") {
  const PreparedSample source = latticeSample();
  const double k = 2.5, d = source.config.grains.diameter_mean;
  TilingReport report;
  const PreparedSample big = tileSample(source, k, report);
  const BodyStore& g = big.grains;
  const double R = 0.5 * big.config.sample.diameter, H = big.top_z - big.bottom_z;
  CHECK(R == Approx(k * source.radius()).epsilon(1e-12));
  CHECK(H == Approx(k * (source.top_z - source.bottom_z)).epsilon(1e-12));
  CHECK(big.config.grains.count == static_cast<std::int64_t>(g.size()));
  REQUIRE(report.prism_grains > 0);
  for (std::size_t i = 0; i < g.size(); ++i) {
    INFO("grain " << i);
    REQUIRE(g.id[i] == static_cast<std::int64_t>(i));
    REQUIRE(std::hypot(g.position[i].x, g.position[i].y) <= R - g.radius[i] + 1e-15);
    REQUIRE(g.position[i].z >= g.radius[i] - 1e-15);
    REQUIRE(g.position[i].z <= H - g.radius[i] + 1e-15);
    REQUIRE(g.velocity[i] == Vec3{});
  }
  double worst = 0.0;  // all pairs
  for (std::size_t i = 0; i < g.size(); ++i)
    for (std::size_t j = i + 1; j < g.size(); ++j)
      worst = std::max(worst, (g.radius[i] + g.radius[j] - norm(g.position[i] - g.position[j])) / std::min(g.radius[i], g.radius[j]));
  CHECK(worst <= 1e-2);
  // The lattice's prism holds one grain per d^3; the seams (every 5.7 d here) and the curved wall
  // leave out some, but no hole: every point of the cylinder has a grain centre within 1.25 d
  // (the lattice's own deepest point is 0.87 d from one; a copy left out would leave 2.8 d).
  const double per_volume = static_cast<double>(g.size()) / (std::numbers::pi * R * R * H);
  INFO(g.size() << " grains, " << report.copies << " copies, " << report.seam_dropped << " left at the seams");
  CHECK(per_volume * d * d * d > 0.6);
  CHECK(per_volume * d * d * d < 1.0);
  double farthest = 0.0;
  for (int a = 0; a < 24; ++a)
    for (int h = 0; h < 24; ++h)
      for (int r = 0; r < 6; ++r) {
        const double rho = (R - d) * (r + 0.5) / 6, phi = 2 * std::numbers::pi * (a + 0.5) / 24;
        const Vec3 p{rho * std::cos(phi), rho * std::sin(phi), d + (H - 2 * d) * (h + 0.5) / 24};
        double nearest = 1.0;
        for (const Vec3& x : g.position) nearest = std::min(nearest, norm(x - p));
        farthest = std::max(farthest, nearest);
      }
  CHECK(farthest < 1.25 * d);
  CHECK(report.solid_fraction == Approx(per_volume * std::numbers::pi / 6 * d * d * d).epsilon(1e-9));

  TilingReport again;
  CHECK(tileSample(source, k, again).grains == g);  // the same every time
}

TEST_CASE("Tiling refuses a scale below 1 and a sample too small for a prism", "[tiling]") {
  TilingReport report;
  CHECK_THROWS_WITH(tileSample(latticeSample(), 0.5, report), Catch::Contains("at least 1"));
  PreparedSample tiny = latticeSample();
  tiny.config.sample.diameter = 6 * tiny.config.grains.diameter_mean;
  CHECK_THROWS_WITH(tileSample(tiny, 2.0, report), Catch::Contains("too small"));
}
