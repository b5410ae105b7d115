// What summary.csv says of a run, against series built with known answers: the friction and
// dilatancy angles against their definitions in principal stresses and strains, the peak and the
// values at strains of a series whose curve is known, the slope over 15-25 %.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>

#include "../support/TempDir.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/RunSummary.hpp"

using namespace triax;

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// A series.csv with the columns the summary reads: sigma/sigma0 = f(strain), eps_v = g(strain).
Series makeSeries(const std::function<double(double)>& ratio, const std::function<double(double)>& volumetric,
                  double to_strain, double sigma0) {
  Series s;
  s.names = {"axial_strain", "sigma_Pa", "sigma_over_sigma0", "volumetric_strain", "tilt_x_rad", "tilt_y_rad",
             "sigma_area_Pa", "lateral_stress_Pa"};
  s.columns.resize(s.names.size());
  const int lines = static_cast<int>(std::lround(to_strain / 1e-5));
  for (int k = 0; k <= lines; ++k) {
    const double e = 1e-5 * k;
    const double r = ratio(e);
    s.columns[0].push_back(e);
    s.columns[1].push_back(r * sigma0);
    s.columns[2].push_back(r);
    s.columns[3].push_back(volumetric(e));
    s.columns[4].push_back(0.003);
    s.columns[5].push_back(-0.004);
    s.columns[6].push_back(2.0 * r * sigma0 * (1.0 - e));  // a cross-section growing as 1 / (1 - e)
    s.columns[7].push_back(550.0 + 100.0 * e);             // the membrane's push rising as it stretches
  }
  return s;
}

}  // namespace

TEST_CASE("The friction and dilatancy angles follow their definitions", "[summary]") {
  // Mohr's circle: sin(phi) = (s1 - s3) / (s1 + s3); s1 = 3 s3 gives 30 degrees.
  CHECK(frictionAngleDeg(1500.0, 500.0) == Approx(30.0).epsilon(1e-12));
  CHECK(frictionAngleDeg(500.0, 500.0) == Approx(0.0).margin(1e-12));
  // Triaxial flow rule in principal strain increments (compression positive): axial d1, lateral d3
  // (twice), sin(psi) = -(d1 + 2 d3) / (d1 - 2 d3); the summary's form takes d_v = d1 + 2 d3.
  for (const double d3 : {-0.7, -0.5, -0.3, -0.9}) {
    const double d1 = 1.0, dv = d1 + 2.0 * d3;
    const double expected = std::asin(-(d1 + 2.0 * d3) / (d1 - 2.0 * d3)) / kDegree;
    INFO("lateral rate " << d3);
    CHECK(dilatancyAngleDeg(dv, d1) == Approx(expected).epsilon(1e-12));
  }
  CHECK(dilatancyAngleDeg(0.0, 1.0) == 0.0);  // at constant volume
  CHECK(dilatancyAngleDeg(0.4, 1.0) < 0.0);   // compacting
}

TEST_CASE("The summary of a series with a known curve", "[summary]") {
  // sigma/sigma0 rises to a peak of 3 at 2 % and falls to a line; eps_v compacts, then dilates
  // from 1 % on. Lines every 1e-5 of strain, so that 5, 10, ... 25 % are lines.
  auto ratio = [](double e) { return e < 0.02 ? 1.0 + 2.0 * std::sin(0.5 * std::numbers::pi * e / 0.02) : 3.0 - 4.0 * (e - 0.02); };
  auto volumetric = [](double e) { return e < 0.01 ? 0.2 * e : 0.002 - 0.3 * (e - 0.01); };
  const Series s = makeSeries(ratio, volumetric, 0.25, 600.0);
  const RunSummary m = summariseSeries(s, 500.0);
  CHECK(m.reached_strain == Approx(0.25));
  CHECK(m.peak_strain == Approx(0.02).margin(1e-4));  // within the half window of the mean
  CHECK(m.peak_ratio == Approx(3.0).epsilon(1e-4));  // the 21-line mean of a smooth peak
  for (std::size_t k = 0; k < kSummaryStrains.size(); ++k) {
    // At the run's end the 21-line mean is one-sided: the last 11 lines, centred 5 lines back.
    const double e = kSummaryStrains[k] - (k + 1 == kSummaryStrains.size() ? 5e-5 : 0.0);
    CHECK(m.ratio[k] == Approx(ratio(e)).epsilon(1e-6));
    CHECK(m.volumetric[k] == Approx(volumetric(e)).margin(1e-12));
    CHECK(m.area_ratio[k] == Approx(ratio(e) * (1.0 - e)).epsilon(1e-5));
  }
  CHECK(m.slope_15_25 == Approx(-4.0).epsilon(1e-9));
  CHECK(m.tilt_rad == Approx(0.005).epsilon(1e-12));
  CHECK(m.peak_friction_deg == Approx(frictionAngleDeg(1800.0, 500.0)).epsilon(1e-4));
  // Around the peak eps_v falls at 0.3 per unit axial strain: psi = asin(0.3 / 2.3).
  CHECK(m.dilatancy_at_peak_deg == Approx(std::asin(0.3 / 2.3) / kDegree).epsilon(1e-6));

  // With the lateral stress the grains feel: at the peak, over the band's interval (9-10 %), and
  // at the residual state (20-25 %), where sigma/sigma0 and sigma3 are linear in the strain (their
  // means those at the window's middle) and eps_v falls at 0.3.
  const double psi = std::asin(0.3 / 2.3) / kDegree;
  CHECK(m.peak.sigma3 == Approx(552.0).epsilon(1e-4));  // the peak is found within the half window
  CHECK(m.peak.friction_deg == Approx(frictionAngleDeg(1800.0, 552.0)).epsilon(1e-4));
  CHECK(m.peak.dilatancy_deg == m.dilatancy_at_peak_deg);
  CHECK(m.band.sigma1 == Approx(600.0 * ratio(0.095)).epsilon(1e-6));
  CHECK(m.band.sigma3 == Approx(559.5).epsilon(1e-9));
  CHECK(m.band.dilatancy_deg == Approx(psi).epsilon(1e-6));
  CHECK(m.residual.sigma1 == Approx(600.0 * ratio(0.225)).epsilon(1e-6));
  CHECK(m.residual.friction_deg == Approx(frictionAngleDeg(600.0 * ratio(0.225), 572.5)).epsilon(1e-6));
  CHECK(m.residual.dilatancy_deg == Approx(psi).epsilon(1e-6));
  // The dips of the three theories.
  CHECK(mohrCoulombDipDeg(30.0) == 60.0);
  CHECK(arthurDipDeg(30.0, 10.0) == 55.0);
  CHECK(roscoeDipDeg(10.0) == 50.0);

  // A run that stopped at 12 %: the strains beyond are nan, and so are the slope and the residual state.
  const RunSummary short_run = summariseSeries(makeSeries(ratio, volumetric, 0.12, 600.0), 500.0);
  CHECK(std::isfinite(short_run.ratio[1]));
  CHECK(std::isnan(short_run.ratio[2]));
  CHECK(std::isnan(short_run.slope_15_25));
  CHECK(std::isfinite(short_run.band.friction_deg));
  CHECK(std::isnan(short_run.residual.friction_deg));
}

TEST_CASE("series.csv is read by its column names", "[summary]") {
  test::TempDir dir;
  const std::string path = dir.file("series.csv");
  {
    std::ofstream f(path);
    f << "step,axial_strain,sigma_Pa\n0,0,600\n100,0.001,700\n";
  }
  const Series s = readSeries(path);
  CHECK(s.size() == 2);
  CHECK(s["sigma_Pa"][1] == 700.0);
  CHECK_THROWS_WITH(s["tilt_x_rad"], Catch::Contains("no column 'tilt_x_rad'"));
  {
    std::ofstream f(path);
    f << "step,axial_strain\n0,0\n100,x\n";
  }
  CHECK_THROWS_WITH(readSeries(path), Catch::Contains("series.csv:3") && Catch::Contains("'x' is not a number"));
}
