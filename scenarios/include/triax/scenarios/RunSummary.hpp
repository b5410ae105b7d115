#pragma once
// What a run's series.csv says in a few numbers (docs/study.md, "summary.csv"): the peak of
// sigma/sigma0 and its strain, the values at 5, 10, 15, 20 and 25 % axial strain, the slope over
// 15-25 %, the tilt at the end, the friction and dilatancy angles at the peak, over the band's
// strain interval and at the residual state (20-25 %).
// Every value at a strain is the mean of the 21 series lines centred on the line nearest it (the
// raw lines carry the grains' rattle; at the run's first and last lines the window is one-sided);
// a strain the run has not reached gives NaN.
#include <array>
#include <string>
#include <vector>

namespace triax {

// The columns of series.csv as numbers, by name; throws InputError naming the file and column.
struct Series {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  const std::vector<double>& operator[](const std::string& name) const;
  bool has(const std::string& name) const;
  std::size_t size() const { return columns.empty() ? 0 : columns[0].size(); }
};
Series readSeries(const std::string& path);

inline constexpr std::array<double, 5> kSummaryStrains = {0.05, 0.10, 0.15, 0.20, 0.25};

// The mobilised angles over a window of strain: sigma1 and sigma3 (the lateral stress the grains
// feel) averaged over its lines, phi from them, psi from the least-squares slope of eps_v against
// eps_1 over it. NaN where the run has not reached the window (or its series has no sigma3).
struct WindowAngles {
  double low = 0.0, high = 0.0;  // axial strain
  double sigma1 = 0.0, sigma3 = 0.0;  // [Pa]
  double friction_deg = 0.0, dilatancy_deg = 0.0;
};

inline constexpr double kResidualLow = 0.20, kResidualHigh = 0.25;  // the residual state's window

struct RunSummary {
  double reached_strain = 0.0;
  double peak_ratio = 0.0, peak_strain = 0.0;  // of the 21-line mean of sigma/sigma0
  std::array<double, 5> ratio{}, volumetric{}, area_ratio{};  // at kSummaryStrains
  double slope_15_25 = 0.0;          // least-squares d(sigma/sigma0)/d(axial strain) over 15-25 %
  double tilt_rad = 0.0;             // |(tilt_x, tilt_y)| at the end
  double peak_friction_deg = 0.0;    // asin((s1 - s3) / (s1 + s3)) at the peak of sigma
  double dilatancy_at_peak_deg = 0.0;  // from the slope of eps_v over +-0.25 % of strain around the peak
  // With sigma3 the lateral stress the grains feel: at the peak (sigma1, sigma3 the 21-line means,
  // psi as above), over the band's interval, and at the residual state.
  WindowAngles peak, band, residual;
};

// confining_pressure: s3 of peak_friction_deg [Pa]; band_low, band_high: the band's strain interval.
RunSummary summariseSeries(const Series& series, double confining_pressure, double band_low = 0.09,
                           double band_high = 0.10);

// The band's dip [degrees from horizontal] by Mohr-Coulomb (45 + phi/2), Arthur et al.
// (45 + (phi + psi)/4) and Roscoe (45 + psi/2).
double mohrCoulombDipDeg(double friction_deg);
double arthurDipDeg(double friction_deg, double dilatancy_deg);
double roscoeDipDeg(double dilatancy_deg);

// The mobilised friction angle asin((s1 - s3) / (s1 + s3)) [degrees].
double frictionAngleDeg(double s1, double s3);
// The dilatancy angle from the rates of volumetric strain (compression positive) and axial
// strain: sin psi = -d eps_v / (2 d eps_1 - d eps_v) [degrees]; positive when the sample dilates.
double dilatancyAngleDeg(double d_volumetric, double d_axial);

}  // namespace triax
