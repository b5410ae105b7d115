#include "triax/scenarios/RunSummary.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kHalfWindow = 10;             // lines each side of the 21-line mean
constexpr double kDilatancyHalfWidth = 0.0025;  // axial strain each side of the peak for psi

double meanAround(const std::vector<double>& v, std::size_t at) {
  const std::size_t begin = at >= kHalfWindow ? at - kHalfWindow : 0, end = std::min(v.size(), at + kHalfWindow + 1);
  double sum = 0.0;
  for (std::size_t k = begin; k < end; ++k) sum += v[k];
  return sum / static_cast<double>(end - begin);
}

// The line whose strain is nearest `strain`; size() if the run has not reached it.
std::size_t lineAt(const std::vector<double>& strain, double at) {
  if (strain.empty() || at > strain.back() + 1e-9) return strain.size();
  const auto it = std::lower_bound(strain.begin(), strain.end(), at);
  std::size_t k = static_cast<std::size_t>(it - strain.begin());
  if (k == strain.size() || (k > 0 && at - strain[k - 1] < strain[k] - at)) --k;
  return k;
}

// Least-squares slope of y against x over the lines with x in [low, high]; NaN with fewer than 3.
double slope(const std::vector<double>& x, const std::vector<double>& y, double low, double high) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (x[k] >= low && x[k] <= high) ++n, sx += x[k], sy += y[k], sxx += x[k] * x[k], sxy += x[k] * y[k];
  const double d = n * sxx - sx * sx;
  return n >= 3 && d > 0.0 ? (n * sxy - sx * sy) / d : kNaN;
}

}  // namespace

const std::vector<double>& Series::operator[](const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw InputError("series.csv has no column '" + name + "'");
  return columns[static_cast<std::size_t>(it - names.begin())];
}

bool Series::has(const std::string& name) const { return std::find(names.begin(), names.end(), name) != names.end(); }

Series readSeries(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": no such file");
  Series s;
  std::string line, cell;
  if (!std::getline(in, line)) throw InputError(path + ": empty");
  std::istringstream header(line);
  while (std::getline(header, cell, ',')) s.names.push_back(cell);
  s.columns.resize(s.names.size());
  for (int row = 2; std::getline(in, line); ++row) {
    std::istringstream cells(line);
    std::size_t k = 0;
    for (; k < s.names.size() && std::getline(cells, cell, ','); ++k) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str()) throw InputError(path + ":" + std::to_string(row) + ": '" + cell + "' is not a number");
      s.columns[k].push_back(v);
    }
    if (k != s.names.size()) throw InputError(path + ":" + std::to_string(row) + ": " + std::to_string(s.names.size()) + " columns expected");
  }
  return s;
}

double frictionAngleDeg(double s1, double s3) { return std::asin((s1 - s3) / (s1 + s3)) * 180.0 / std::numbers::pi; }

double mohrCoulombDipDeg(double friction_deg) { return 45.0 + 0.5 * friction_deg; }
double arthurDipDeg(double friction_deg, double dilatancy_deg) { return 45.0 + 0.25 * (friction_deg + dilatancy_deg); }
double roscoeDipDeg(double dilatancy_deg) { return 45.0 + 0.5 * dilatancy_deg; }

double dilatancyAngleDeg(double d_volumetric, double d_axial) {
  const double denominator = 2.0 * d_axial - d_volumetric;
  if (!(denominator != 0.0)) return kNaN;
  return std::asin(std::clamp(-d_volumetric / denominator, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

RunSummary summariseSeries(const Series& series, double confining_pressure, double band_low, double band_high) {
  const std::vector<double>& strain = series["axial_strain"];
  const std::vector<double>& ratio = series["sigma_over_sigma0"];
  const std::vector<double>& sigma = series["sigma_Pa"];
  const std::vector<double>& volumetric = series["volumetric_strain"];
  if (strain.empty()) throw InputError("series.csv has no lines");
  RunSummary r;
  r.reached_strain = strain.back();
  std::size_t peak = 0;
  double peak_mean = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < ratio.size(); ++k)
    if (const double m = meanAround(ratio, k); m > peak_mean) peak_mean = m, peak = k;
  r.peak_ratio = peak_mean;
  r.peak_strain = strain[peak];
  // sigma over the sample's current mean cross-section, relative to its own value at t0.
  std::vector<double> area_ratio;
  if (series.has("sigma_area_Pa")) {
    const std::vector<double>& area = series["sigma_area_Pa"];
    for (const double a : area) area_ratio.push_back(a / area[0]);
  }
  for (std::size_t k = 0; k < kSummaryStrains.size(); ++k) {
    const std::size_t at = lineAt(strain, kSummaryStrains[k]);
    const bool reached = at < strain.size();
    r.ratio[k] = reached ? meanAround(ratio, at) : kNaN;
    r.volumetric[k] = reached ? meanAround(volumetric, at) : kNaN;
    r.area_ratio[k] = reached && !area_ratio.empty() ? meanAround(area_ratio, at) : kNaN;
  }
  r.slope_15_25 = r.reached_strain >= 0.25 - 1e-9 ? slope(strain, ratio, 0.15, 0.25) : kNaN;
  r.tilt_rad = std::hypot(series["tilt_x_rad"].back(), series["tilt_y_rad"].back());
  r.peak_friction_deg = frictionAngleDeg(meanAround(sigma, peak), confining_pressure);
  const double rate = slope(strain, volumetric, r.peak_strain - kDilatancyHalfWidth, r.peak_strain + kDilatancyHalfWidth);
  r.dilatancy_at_peak_deg = dilatancyAngleDeg(rate, 1.0);

  const std::vector<double>* lateral = series.has("lateral_stress_Pa") ? &series["lateral_stress_Pa"] : nullptr;
  const auto over = [&](double low, double high) {
    WindowAngles w{low, high, kNaN, kNaN, kNaN, kNaN};
    if (r.reached_strain < high - 1e-9) return w;
    double n = 0.0, s1 = 0.0, s3 = 0.0;
    for (std::size_t k = 0; k < strain.size(); ++k)
      if (strain[k] >= low && strain[k] <= high) ++n, s1 += sigma[k], s3 += lateral ? (*lateral)[k] : kNaN;
    if (n == 0.0) return w;
    w.sigma1 = s1 / n, w.sigma3 = s3 / n;
    w.friction_deg = frictionAngleDeg(w.sigma1, w.sigma3);
    w.dilatancy_deg = dilatancyAngleDeg(slope(strain, volumetric, low, high), 1.0);
    return w;
  };
  r.peak = {r.peak_strain - kDilatancyHalfWidth, r.peak_strain + kDilatancyHalfWidth, meanAround(sigma, peak),
            lateral ? meanAround(*lateral, peak) : kNaN, kNaN, r.dilatancy_at_peak_deg};
  r.peak.friction_deg = frictionAngleDeg(r.peak.sigma1, r.peak.sigma3);
  r.band = over(band_low, band_high);
  r.residual = over(kResidualLow, kResidualHigh);
  return r;
}

}  // namespace triax
