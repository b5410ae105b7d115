#pragma once
// The integration sweep of the body pass (Integrator.hpp) over a range of bodies, written
// twice like the contact loop: portable, and AVX-512 over eight bodies at a time. The AVX-512
// sweep does the same operations in the same order without fused multiply-adds, so the two give
// bitwise identical states. Internal to the granular library.
#include <cstddef>
#include <cstdint>

#include "triax/granular/BodyStore.hpp"

namespace triax::detail {

struct IntegrationSweep {
  double moved2 = 0.0;               // largest squared displacement from built_at [m^2]
  std::size_t first_bad = SIZE_MAX;  // first body whose position became non-finite
};

IntegrationSweep integratePortable(BodyStore& b, std::size_t begin, std::size_t end, double dt,
                                   const Vec3& gravity, const Vec3* built_at);
IntegrationSweep integrateAvx512(BodyStore& b, std::size_t begin, std::size_t end, double dt,
                                 const Vec3& gravity, const Vec3* built_at);

}  // namespace triax::detail
