#pragma once
// What a run's series.csv says in a few numbers (docs/study.md, "summary.csv"): the peak of
// sigma/sigma0 and its strain, the values at 5, 10, 15, 20 and 25 % axial strain, the slope over
// 15-25 %, the tilt at the end, the peak friction angle and the dilatancy angle at the peak.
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

struct RunSummary {
  double reached_strain = 0.0;
  double peak_ratio = 0.0, peak_strain = 0.0;  // of the 21-line mean of sigma/sigma0
  std::array<double, 5> ratio{}, volumetric{}, area_ratio{};  // at kSummaryStrains
  double slope_15_25 = 0.0;          // least-squares d(sigma/sigma0)/d(axial strain) over 15-25 %
  double tilt_rad = 0.0;             // |(tilt_x, tilt_y)| at the end
  double peak_friction_deg = 0.0;    // asin((s1 - s3) / (s1 + s3)) at the peak of sigma
  double dilatancy_at_peak_deg = 0.0;  // from the slope of eps_v over +-0.25 % of strain around the peak
};

// confining_pressure: s3 [Pa].
RunSummary summariseSeries(const Series& series, double confining_pressure);

// The mobilised friction angle asin((s1 - s3) / (s1 + s3)) [degrees].
double frictionAngleDeg(double s1, double s3);
// The dilatancy angle from the rates of volumetric strain (compression positive) and axial
// strain: sin psi = -d eps_v / (2 d eps_1 - d eps_v) [degrees]; positive when the sample dilates.
double dilatancyAngleDeg(double d_volumetric, double d_axial);

}  // namespace triax
