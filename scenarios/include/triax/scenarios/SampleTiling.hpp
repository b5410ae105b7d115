#pragma once
// A larger sample of the same shape from a prepared one, without preparing it: the prepared
// grains of a square prism inside the sample (away from its wall and platens by two mean
// diameters, where the wall's layering is) are copied side by side and on top of each other to
// fill a cylinder k times as wide and as tall, which keeps the grains inside it; where copies
// meet, a grain that overlaps one kept before it by more than a hundredth of the smaller radius
// is left out. The seams are a little looser than the packing, and the sample is not at rest
// under the membrane's pressure: for timing the stepping of large samples, not for physics
// (docs/performance.md, "Cost as the sample grows").
#include <cstdint>

#include "triax/scenarios/Preparation.hpp"

namespace triax {

struct TilingReport {
  std::int64_t copies = 0;         // of the prism, at least partly inside the cylinder
  std::int64_t prism_grains = 0;   // grains in one prism
  std::int64_t seam_dropped = 0;   // grains left out where copies meet
  double solid_fraction = 0.0;     // grain volume / (pi R^2 H) of the result
};

// The sample scaled by `scale` (D and H; about scale^3 times the grains), grains at rest, ids
// 0 .. n-1 in placement order, platens at z = 0 and k H. Throws InputError for a scale below 1
// or a sample too small to hold a prism.
PreparedSample tileSample(const PreparedSample& sample, double scale, TilingReport& report);

}  // namespace triax
