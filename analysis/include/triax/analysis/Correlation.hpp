#pragma once
// The paper's correlation of per-grain quantities with the local shear intensity (its Fig. 3):
// logarithmic bins of S; per bin the mean S, nu, Z and R; the averages over all grains S_av,
// nu_av, Z_av, R_av; per bin eta = ln(S_bin / S_av) and xi_X = ln(X_bin / X_av); and for each X
// the data-collapse fit F(xi) = alpha (xi - xi0) = eta, found as the least-squares line
// xi = eta / alpha + xi0 through the bins (weighted by their grain counts).
#include <cstddef>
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
  double residual = 0.0;  // count-weighted rms of alpha (xi - xi0) - eta over the bins
};

struct Correlation {
  double S_av = 0.0, X_av[3] = {0.0, 0.0, 0.0};
  std::vector<CorrelationBin> bins;
  CollapseFit fit[3];  // void ratio, Z, R
  std::size_t grains = 0;
};

inline constexpr const char* kQuantityName[3] = {"void_ratio", "Z", "R"};

// bins_per_decade logarithmic bins from the smallest to the largest S; bins with fewer than
// min_count grains are left out of the fits. Throws InputError if fewer than two bins remain.
Correlation correlate(std::span<const GrainSample> grains, int bins_per_decade = 10, std::size_t min_count = 20);

}  // namespace triax::analysis
