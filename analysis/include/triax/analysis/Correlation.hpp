#pragma once
// The paper's correlation of per-grain quantities with the local shear intensity (its Fig. 3):
// logarithmic bins of S; per bin the mean S, nu, Z and R; the averages over all grains S_av,
// nu_av, Z_av, R_av; per bin eta = ln(S_bin / S_av) and xi_X = ln(X_bin / X_av); and for each X
// the data-collapse fit F(xi) = alpha (xi - xi0) = eta, found as the least-squares line
// xi = eta / alpha + xi0 through the bins: every bin alike (the paper's collapse by eye), or
// weighted by the bins' grain counts. 95 % intervals of alpha and of the fluctuation come from
// resampling the grains with replacement (a bootstrap; grains are taken as independent).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace triax::analysis {

// One grain's quantities; grains with S <= 0 are left out, as is a quantity that is not finite.
struct GrainSample {
  double S, void_ratio, Z, R;
};

struct CorrelationBin {
  double eta = 0.0;                // ln(mean S in the bin / S_av)
  std::size_t count = 0;           // grains in the bin
  double xi[3] = {0.0, 0.0, 0.0};  // ln(X_bin / X_av) for void ratio, Z, R (NaN where undefined)
};

struct CollapseFit {
  double alpha = 0.0, xi0 = 0.0;
  double residual = 0.0;  // the fluctuation: rms of alpha (xi - xi0) - eta over the bins (weighted as the fit)
};

// 2.5 % and 97.5 % quantiles over the resamples (NaN without resamples).
struct CollapseInterval {
  double alpha_low = 0.0, alpha_high = 0.0, residual_low = 0.0, residual_high = 0.0;
};

struct CorrelationOptions {
  int bins_per_decade = 10;
  std::size_t min_count = 20;  // bins with fewer grains are left out of the fits
  bool weighted = false;       // weight the bins by their grain counts (false: every bin alike)
  bool band_only = false;      // fit the bins with eta > 0 alone (where the band is)
  int resamples = 0;           // bootstrap resamples for the intervals (0: none)
  std::uint64_t seed = 1;      // of the resampling (the intervals are reproducible)
};

struct Correlation {
  double S_av = 0.0, X_av[3] = {0.0, 0.0, 0.0};
  std::vector<CorrelationBin> bins;
  CollapseFit fit[3];  // void ratio, Z, R
  CollapseInterval interval[3];
  std::size_t grains = 0;
};

inline constexpr const char* kQuantityName[3] = {"void_ratio", "Z", "R"};

// bins_per_decade logarithmic bins from the smallest to the largest S. Throws InputError if fewer
// than two bins hold min_count grains.
Correlation correlate(std::span<const GrainSample> grains, const CorrelationOptions& options = {});

}  // namespace triax::analysis
