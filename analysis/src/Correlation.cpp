#include "triax/analysis/Correlation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "triax/granular/Error.hpp"

namespace triax::analysis {
namespace {

double value(const GrainSample& g, int q) { return q == 0 ? g.void_ratio : q == 1 ? g.Z : g.R; }

// The binned means and the fits, without intervals.
Correlation fitCollapse(std::span<const GrainSample> all, const CorrelationOptions& o) {
  const int bins_per_decade = o.bins_per_decade;
  const std::size_t min_count = o.min_count;
  if (bins_per_decade < 1) throw InputError("correlation: at least one bin per decade");
  std::vector<GrainSample> grains;
  for (const GrainSample& g : all)
    if (g.S > 0.0 && std::isfinite(g.S)) grains.push_back(g);
  Correlation c;
  c.grains = grains.size();
  if (grains.size() < 2 * min_count) throw InputError("correlation: too few grains with a shear intensity");
  double s_min = grains[0].S, s_max = grains[0].S;
  double x_sum[3] = {0, 0, 0}, s_sum = 0.0;
  std::size_t x_count[3] = {0, 0, 0};
  for (const GrainSample& g : grains) {
    s_min = std::min(s_min, g.S);
    s_max = std::max(s_max, g.S);
    s_sum += g.S;
    for (int q = 0; q < 3; ++q)
      if (std::isfinite(value(g, q))) x_sum[q] += value(g, q), ++x_count[q];
  }
  c.S_av = s_sum / static_cast<double>(grains.size());
  for (int q = 0; q < 3; ++q) c.X_av[q] = x_count[q] ? x_sum[q] / static_cast<double>(x_count[q]) : 0.0;

  const double width = std::log(10.0) / bins_per_decade;  // in ln S
  const std::size_t nbins = static_cast<std::size_t>(std::floor(std::log(s_max / s_min) / width)) + 1;
  struct Sums {
    double s = 0, x[3] = {0, 0, 0};
    std::size_t n = 0, nx[3] = {0, 0, 0};
  };
  std::vector<Sums> sums(nbins);
  for (const GrainSample& g : grains) {
    const std::size_t b = std::min(nbins - 1, static_cast<std::size_t>(std::log(g.S / s_min) / width));
    sums[b].s += g.S;
    ++sums[b].n;
    for (int q = 0; q < 3; ++q)
      if (std::isfinite(value(g, q))) sums[b].x[q] += value(g, q), ++sums[b].nx[q];
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Sums& b : sums) {
    if (b.n < min_count) continue;
    CorrelationBin bin;
    bin.count = b.n;
    bin.eta = std::log(b.s / static_cast<double>(b.n) / c.S_av);
    for (int q = 0; q < 3; ++q) {
      const double mean = b.nx[q] ? b.x[q] / static_cast<double>(b.nx[q]) : nan;
      bin.xi[q] = mean > 0.0 && c.X_av[q] > 0.0 ? std::log(mean / c.X_av[q]) : nan;
    }
    c.bins.push_back(bin);
  }
  if (c.bins.size() < 2) throw InputError("correlation: fewer than two bins hold enough grains");
  // Per quantity: xi = beta eta + xi0 by least squares; alpha = 1 / beta.
  for (int q = 0; q < 3; ++q) {
    double w = 0, se = 0, sx = 0, see = 0, sex = 0;
    const auto fitted = [&](const CorrelationBin& b) { return std::isfinite(b.xi[q]) && (!o.band_only || b.eta > 0.0); };
    for (const CorrelationBin& b : c.bins) {
      if (!fitted(b)) continue;
      const double k = o.weighted ? static_cast<double>(b.count) : 1.0;
      w += k, se += k * b.eta, sx += k * b.xi[q], see += k * b.eta * b.eta, sex += k * b.eta * b.xi[q];
    }
    CollapseFit& f = c.fit[q];
    const double denominator = w * see - se * se;
    if (!(w > 0.0) || !(std::abs(denominator) > 0.0)) {
      f = {nan, nan, nan};
      continue;
    }
    const double beta = (w * sex - se * sx) / denominator;
    f.xi0 = (sx - beta * se) / w;
    f.alpha = 1.0 / beta;
    double r2 = 0.0;
    for (const CorrelationBin& b : c.bins)
      if (fitted(b)) {
        const double r = f.alpha * (b.xi[q] - f.xi0) - b.eta;
        r2 += (o.weighted ? static_cast<double>(b.count) : 1.0) * r * r;
      }
    f.residual = std::sqrt(r2 / w);
  }
  return c;
}

double quantile(std::vector<double> v, double p) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double at = p * static_cast<double>(v.size() - 1);
  const std::size_t k = static_cast<std::size_t>(at);
  return k + 1 < v.size() ? v[k] + (at - static_cast<double>(k)) * (v[k + 1] - v[k]) : v[k];
}

}  // namespace

Correlation correlate(std::span<const GrainSample> grains, const CorrelationOptions& o) {
  Correlation c = fitCollapse(grains, o);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (CollapseInterval& i : c.interval) i = {nan, nan, nan, nan};
  if (o.resamples <= 0) return c;
  std::mt19937_64 random(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, grains.size() - 1);
  std::vector<GrainSample> resample(grains.size());
  std::vector<double> alpha[3], residual[3];
  for (int r = 0; r < o.resamples; ++r) {
    for (GrainSample& g : resample) g = grains[pick(random)];
    try {
      const Correlation b = fitCollapse(resample, o);
      for (int q = 0; q < 3; ++q) alpha[q].push_back(b.fit[q].alpha), residual[q].push_back(b.fit[q].residual);
    } catch (const InputError&) {
      // a resample with too few bins: left out
    }
  }
  for (int q = 0; q < 3; ++q)
    c.interval[q] = {quantile(alpha[q], 0.025), quantile(alpha[q], 0.975), quantile(residual[q], 0.025),
                     quantile(residual[q], 0.975)};
  return c;
}

}  // namespace triax::analysis
