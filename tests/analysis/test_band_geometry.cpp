// The band geometry against displacement fields with a known band: a plane of given dip, azimuth
// and thickness, a cone of given apex angle, and fields with no band (affine, random). The fields
// go through the same shear intensity as the runs' (the regular triangulation), so the test
// covers what the study measures.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "triax/analysis/BandGeometry.hpp"
#include "triax/analysis/LocalMeasures.hpp"

using namespace triax;
using namespace triax::analysis;

namespace {

constexpr double kD = 0.9e-3;  // grain spacing and mean diameter [m]
constexpr double kRadius = 8e-3, kHeight = 32e-3;
constexpr double kDegree = std::numbers::pi / 180.0;

// Grains on a jittered cubic grid filling a cylinder (about 9000), radii 0.40-0.45 mm.
GrainState cylinderOfGrains() {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> jitter(-0.12 * kD, 0.12 * kD), radius(0.40e-3, 0.45e-3);
  GrainState s;
  const int across = static_cast<int>(2.0 * kRadius / kD), up = static_cast<int>(kHeight / kD);
  for (int i = 0; i <= across; ++i)
    for (int j = 0; j <= across; ++j)
      for (int k = 0; k <= up; ++k) {
        const Vec3 x{-kRadius + i * kD + jitter(random), -kRadius + j * kD + jitter(random), k * kD + jitter(random)};
        if (std::hypot(x.x, x.y) > kRadius - 0.5 * kD) continue;
        s.position.push_back(x);
        s.radius.push_back(radius(random));
      }
  return s;
}

// 0 below -w/2, 1 above w/2, linear between: the displacement profile across a band of width w.
double ramp(double distance, double width) { return std::clamp(distance / width + 0.5, 0.0, 1.0); }

BandGeometry bandOf(const GrainState& s, const std::vector<Vec3>& displacement) {
  std::vector<Vec3> current;
  for (std::size_t i = 0; i < s.position.size(); ++i) current.push_back(s.position[i] + displacement[i]);
  const LocalMeasures m = computeLocalMeasures(s, current);
  std::vector<std::uint8_t> use(m.boundary.size());
  for (std::size_t i = 0; i < use.size(); ++i) use[i] = !m.boundary[i];
  return fitBandGeometry(s.position, m.shear_intensity, use, kD);
}

}  // namespace

TEST_CASE("A planar band is found with its dip, azimuth and thickness", "[analysis][bands]") {
  const GrainState s = cylinderOfGrains();
  REQUIRE(s.position.size() > 8000);
  // (dip, azimuth, thickness in diameters): the block above slides down the dip.
  for (const auto& [dip, azimuth, width] : {std::tuple{60.0, 30.0, 4.0}, std::tuple{50.0, 250.0, 3.0}}) {
    INFO("dip " << dip << ", azimuth " << azimuth << ", thickness " << width << " d");
    const double a = azimuth * kDegree, b = dip * kDegree;
    const Vec3 normal{std::sin(b) * std::cos(a), std::sin(b) * std::sin(a), std::cos(b)};
    const Vec3 down_dip{std::cos(b) * std::cos(a), std::cos(b) * std::sin(a), -std::sin(b)};
    const Vec3 centre{0.0, 0.0, 0.5 * kHeight};
    std::vector<Vec3> u;
    for (const Vec3& x : s.position) u.push_back(0.3e-3 * ramp(dot(x - centre, normal), width * kD) * down_dip);
    const BandGeometry g = bandOf(s, u);
    INFO("found dip " << g.plane.dip_deg << ", azimuth " << g.plane.azimuth_deg << ", thickness "
                      << g.plane.thickness / kD << " d, explained " << g.plane.explained << ", chance " << g.plane.chance
                      << "; cone explained " << g.cone.explained << ", chance " << g.cone.chance);
    CHECK(g.type == BandType::Planar);
    CHECK(g.plane.dip_deg == Approx(dip).margin(2.0));
    CHECK(g.plane.azimuth_deg == Approx(azimuth).margin(3.0));
    CHECK(g.plane.thickness / kD == Approx(width).margin(1.0));
    CHECK(g.plane.explained > 0.8);
    CHECK(std::abs(dot(g.plane.point - centre, normal)) < kD);
  }
}

TEST_CASE("A conical band is found with its apex angle, axis and thickness", "[analysis][bands]") {
  const GrainState s = cylinderOfGrains();
  // A cone of half-angle beta opening upwards from an apex on a vertical axis off the sample's:
  // the grains inside it come down as one block (the dead cone under a locked platen). The
  // distance is signed on the upper nappe alone, so that nothing shears below the apex.
  for (const auto& [half_angle, width] : {std::tuple{30.0, 3.0}, std::tuple{40.0, 4.0}}) {
    INFO("half-angle " << half_angle << ", thickness " << width << " d");
    const double beta = half_angle * kDegree, x0 = 0.6e-3, y0 = -0.4e-3, z0 = 10e-3;
    std::vector<Vec3> u;
    for (const Vec3& x : s.position) {
      const double distance = std::hypot(x.x - x0, x.y - y0) * std::cos(beta) - (x.z - z0) * std::sin(beta);
      u.push_back(Vec3{0.0, 0.0, -0.3e-3 * (1.0 - ramp(distance, width * kD))});
    }
    const BandGeometry g = bandOf(s, u);
    INFO("found half-angle " << g.cone.half_angle_deg << ", axis " << g.cone.axis_x << " " << g.cone.axis_y << ", apex "
                             << g.cone.apex_z << ", thickness " << g.cone.thickness / kD << " d, explained "
                             << g.cone.explained << "; plane explained " << g.plane.explained);
    CHECK(g.type == BandType::Conical);
    CHECK(g.cone.apex_deg() == Approx(2.0 * half_angle).margin(4.0));
    CHECK(std::hypot(g.cone.axis_x - x0, g.cone.axis_y - y0) < kD);
    CHECK(g.cone.apex_z == Approx(z0).margin(1.5 * kD));
    CHECK(g.cone.thickness / kD == Approx(width).margin(1.0));
    CHECK(g.cone.explained > 0.8);
  }
}

TEST_CASE("Fields without a band are diffuse", "[analysis][bands]") {
  const GrainState s = cylinderOfGrains();
  SECTION("an affine field (every grain the same S)") {
    std::vector<Vec3> u;
    for (const Vec3& x : s.position) u.push_back(Vec3{0.01 * x.x, 0.005 * x.y, -0.02 * x.z});
    CHECK(bandOf(s, u).type == BandType::Diffuse);
  }
  SECTION("an affine field with independent random displacements of every grain") {
    std::mt19937_64 random(3);
    std::normal_distribution<double> noise(0.0, 2e-6);
    std::vector<Vec3> u;
    for (const Vec3& x : s.position) u.push_back(Vec3{0.0, 0.0, -0.01 * x.z} + Vec3{noise(random), noise(random), noise(random)});
    const BandGeometry g = bandOf(s, u);
    INFO("plane explained " << g.plane.explained << " chance " << g.plane.chance << "; cone explained "
                            << g.cone.explained << " chance " << g.cone.chance);
    CHECK(g.type == BandType::Diffuse);
  }
}
