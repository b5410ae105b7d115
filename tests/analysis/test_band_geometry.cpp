// The band geometry against displacement fields with a known band: a plane of given dip, azimuth
// and thickness, a cone of given apex angle, and fields with no band (affine, random). The fields
// go through the same shear intensity as the runs' (the regular triangulation), so the test
// covers what the study measures.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "triax/analysis/BandGeometry.hpp"
#include "triax/analysis/LocalMeasures.hpp"

using namespace triax;
using namespace triax::analysis;

namespace {

constexpr double kD = 0.9e-3;  // grain spacing and mean diameter [m]
constexpr double kRadius = 8e-3, kHeight = 32e-3;
constexpr double kDegree = std::numbers::pi / 180.0;

// Grains on a jittered cubic grid filling a cylinder (about 9000), radii 0.40-0.45 mm. tilted:
// the grid turned 17 degrees about a horizontal axis, so that its layers are not horizontal (a
// horizontal band along a layer would see bins across it alternately full and empty).
GrainState cylinderOfGrains(bool tilted = false) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> jitter(-0.12 * kD, 0.12 * kD), radius(0.40e-3, 0.45e-3);
  const double turn = 17.0 * kDegree;
  const Vec3 centre{0.0, 0.0, 0.5 * kHeight};
  GrainState s;
  if (!tilted) {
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
  const int across = static_cast<int>(2.0 * kRadius / kD) + 24, up = static_cast<int>(kHeight / kD) + 24;
  for (int i = 0; i <= across; ++i)
    for (int j = 0; j <= across; ++j)
      for (int k = 0; k <= up; ++k) {
        const Vec3 grid{(i - 0.5 * across) * kD + jitter(random), (j - 0.5 * across) * kD + jitter(random),
                        (k - 0.5 * up) * kD + jitter(random)};
        // About the axis (1, 2, 0) / sqrt(5), by Rodrigues' formula.
        const Vec3 a{1.0 / std::sqrt(5.0), 2.0 / std::sqrt(5.0), 0.0};
        const Vec3 x = centre + std::cos(turn) * grid + std::sin(turn) * cross(a, grid) + (1.0 - std::cos(turn)) * dot(a, grid) * a;
        if (std::hypot(x.x, x.y) > kRadius - 0.5 * kD || x.z < 0.0 || x.z > kHeight) continue;
        s.position.push_back(x);
        s.radius.push_back(radius(random));
      }
  return s;
}

// 0 below -w/2, 1 above w/2, linear between: the displacement profile across a band of width w.
double ramp(double distance, double width) { return std::clamp(distance / width + 0.5, 0.0, 1.0); }

// noise: each grain's displacement gets an independent normal one of this deviation per axis [m].
BandGeometry bandOf(const GrainState& s, const std::vector<Vec3>& displacement, double noise = 0.0) {
  std::mt19937_64 random(11);
  std::normal_distribution<double> jiggle(0.0, 1.0);
  std::vector<Vec3> current;
  for (std::size_t i = 0; i < s.position.size(); ++i)
    current.push_back(s.position[i] + displacement[i] + noise * Vec3{jiggle(random), jiggle(random), jiggle(random)});
  const LocalMeasures m = computeLocalMeasures(s, current);
  std::vector<std::uint8_t> use(m.boundary.size());
  for (std::size_t i = 0; i < use.size(); ++i) use[i] = !m.boundary[i];
  return fitBandGeometry(s.position, m.shear_intensity, use, kD);
}

// Every model's fit, for the messages of a failed check.
std::string describe(const BandGeometry& g) {
  std::ostringstream o;
  const auto name = [](BandType t) { return kBandTypeName[static_cast<int>(t)]; };
  const auto fit = [&](const char* what, const SurfaceFit& f) {
    o << "; " << what << " explained " << f.explained << " chance " << f.chance << " thickness " << f.thickness / kD << " d";
  };
  o << name(g.type) << " (" << name(g.best) << ", margin " << g.margin << " over " << name(g.rival) << ", dip "
    << g.generator_dip_deg << ")";
  fit("plane", g.plane), o << " dip " << g.plane.dip_deg;
  fit("cone", g.cone), o << " dip " << g.cone.dip_deg() << " apex " << g.cone.apex_z;
  fit("zone", g.horizontal), o << " at " << g.horizontal.z;
  fit("hourglass", g.hourglass), o << " dips " << g.hourglass.upper_dip_deg << "/" << g.hourglass.lower_dip_deg;
  return o.str();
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
    INFO(describe(g));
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
    INFO(describe(g));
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
    INFO(describe(g));
    INFO("plane explained " << g.plane.explained << " chance " << g.plane.chance << "; cone explained "
                            << g.cone.explained << " chance " << g.cone.chance);
    CHECK(g.type == BandType::Diffuse);
  }
}

// The noise of the band tests: each grain's own displacement of 5 % of the band's slip, which
// brings the share of the high-S grains a band holds down to the runs' (0.5-0.9, docs/results.md).
constexpr double kSlip = 0.3e-3, kNoise = 0.05 * kSlip;

TEST_CASE("A horizontal zone is found with its height, and told from a plane and an hourglass", "[analysis][bands]") {
  const GrainState s = cylinderOfGrains(true);
  for (const auto& [height, width] : {std::tuple{0.45 * kHeight, 4.0}, std::tuple{0.6 * kHeight, 6.0}}) {
    INFO("height " << height << ", thickness " << width << " d");
    std::vector<Vec3> u;  // the upper block slides along x over the lower
    for (const Vec3& x : s.position) u.push_back(Vec3{kSlip * ramp(x.z - height, width * kD), 0.0, 0.0});
    const BandGeometry g = bandOf(s, u, kNoise);
    INFO(describe(g));
    INFO("type " << kBandTypeName[static_cast<int>(g.type)] << ", margin " << g.margin << " over "
                 << kBandTypeName[static_cast<int>(g.rival)] << "; zone at " << g.horizontal.z << ", explained "
                 << g.horizontal.explained << " chance " << g.horizontal.chance << "; plane dip " << g.plane.dip_deg
                 << " explained " << g.plane.explained << "; hourglass " << g.hourglass.upper_dip_deg << "/"
                 << g.hourglass.lower_dip_deg << " explained " << g.hourglass.explained);
    CHECK(g.type == BandType::Horizontal);
    CHECK(g.horizontal.z == Approx(height).margin(kD));
    CHECK(g.horizontal.thickness / kD == Approx(width).margin(1.5));
    CHECK(g.generator_dip_deg == 0.0);
    CHECK(g.margin >= 0.05);
  }
}

TEST_CASE("An hourglass of dead cones from both platens' rims is found with its generators' dips", "[analysis][bands]") {
  const GrainState s = cylinderOfGrains(true);
  // The grains' edges: the cones pass through the rims of the top and bottom layers.
  double rho = 0.0, z_low = 1.0, z_high = -1.0;
  for (const Vec3& x : s.position)
    rho = std::max(rho, std::hypot(x.x, x.y)), z_low = std::min(z_low, x.z), z_high = std::max(z_high, x.z);
  for (const auto& [upper, lower, width] : {std::tuple{50.0, 55.0, 3.0}, std::tuple{60.0, 45.0, 4.0}}) {
    INFO("generator dips " << upper << " and " << lower << ", thickness " << width << " d");
    const double bu = (90.0 - upper) * kDegree, bl = (90.0 - lower) * kDegree;
    const double zu = z_high - rho * std::tan(upper * kDegree), zl = z_low + rho * std::tan(lower * kDegree);
    std::vector<Vec3> u;
    for (const Vec3& x : s.position) {
      // Negative inside each cone (towards the axis, on its platen's side of the apex).
      const double r = std::hypot(x.x, x.y);
      const double du = x.z >= zu ? r * std::cos(bu) - (x.z - zu) * std::sin(bu) : 1.0;
      const double dl = x.z <= zl ? r * std::cos(bl) - (zl - x.z) * std::sin(bl) : 1.0;
      const double in_top = 1.0 - ramp(du, width * kD), in_bottom = 1.0 - ramp(dl, width * kD);
      const double outside = (1.0 - in_top) * (1.0 - in_bottom);
      // The top cone comes down with the platen, the bottom one stays, the rest goes down half as
      // far and out.
      const Vec3 out{x.x / rho, x.y / rho, 0.0};  // the radial strain uniform: 0.5 slip / rho
      u.push_back(in_top * Vec3{0.0, 0.0, -kSlip} + outside * (0.5 * kSlip * out + Vec3{0.0, 0.0, -0.5 * kSlip}));
    }
    const BandGeometry g = bandOf(s, u, kNoise);
    INFO(describe(g));
    INFO("type " << kBandTypeName[static_cast<int>(g.type)] << ", margin " << g.margin << " over "
                 << kBandTypeName[static_cast<int>(g.rival)] << "; hourglass " << g.hourglass.upper_dip_deg << "/"
                 << g.hourglass.lower_dip_deg << " explained " << g.hourglass.explained << " chance "
                 << g.hourglass.chance << "; cone dip " << g.cone.dip_deg() << " explained " << g.cone.explained
                 << "; plane dip " << g.plane.dip_deg << " explained " << g.plane.explained << "; zone explained "
                 << g.horizontal.explained);
    CHECK(g.type == BandType::Hourglass);
    CHECK(g.hourglass.upper_dip_deg == Approx(upper).margin(3.0));
    CHECK(g.hourglass.lower_dip_deg == Approx(lower).margin(3.0));
    CHECK(g.generator_dip_deg == Approx(0.5 * (upper + lower)).margin(3.0));
    CHECK(g.margin >= 0.05);
  }
}

TEST_CASE("Two bands of one strength are unresolved, and a plane is still found under noise", "[analysis][bands]") {
  const GrainState s = cylinderOfGrains(true);
  const double b = 55.0 * kDegree;
  const Vec3 normal{std::sin(b), 0.0, std::cos(b)}, down_dip{std::cos(b), 0.0, -std::sin(b)};
  const Vec3 centre{0.0, 0.0, 0.35 * kHeight};
  SECTION("a plane, noisy") {
    std::vector<Vec3> u;
    for (const Vec3& x : s.position) u.push_back(kSlip * ramp(dot(x - centre, normal), 4.0 * kD) * down_dip);
    const BandGeometry g = bandOf(s, u, kNoise);
    INFO(describe(g));
    INFO("margin " << g.margin << " over " << kBandTypeName[static_cast<int>(g.rival)] << ", explained " << g.plane.explained);
    CHECK(g.type == BandType::Planar);
    CHECK(g.generator_dip_deg == Approx(55.0).margin(2.0));
    CHECK(g.plane.explained < 0.9);  // the noise is felt
  }
  // A plane and a horizontal zone apart, the zone's slip and thickness scaled alike (one strain):
  // as the zone grows, the verdict goes from the plane over the zone, through unresolved, to the
  // zone over the plane.
  const auto twoBands = [&](double zone_scale) {
    std::vector<Vec3> u;
    for (const Vec3& x : s.position)
      u.push_back(kSlip * ramp(dot(x - centre, normal), 4.0 * kD) * down_dip +
                  Vec3{zone_scale * kSlip * ramp(x.z - 0.8 * kHeight, zone_scale * 4.0 * kD), 0.0, 0.0});
    return bandOf(s, u, kNoise);
  };
  SECTION("the plane the stronger") {
    const BandGeometry g = twoBands(1.0);
    INFO(describe(g));
    CHECK(g.type == BandType::Planar);
    CHECK(g.rival == BandType::Horizontal);
    CHECK(g.margin > 0.05);
  }
  SECTION("the two alike") {
    const BandGeometry g = twoBands(1.3);
    INFO(describe(g));
    CHECK(g.type == BandType::Unresolved);
    CHECK(g.margin < 0.05);
  }
  SECTION("the zone the stronger (its shell as large as the plane's: 1 / cos 55 degrees)") {
    const BandGeometry g = twoBands(1.0 / std::cos(b));
    INFO(describe(g));
    CHECK(g.type == BandType::Horizontal);
    CHECK(g.rival == BandType::Planar);
    CHECK(g.margin > 0.05);
  }
}
