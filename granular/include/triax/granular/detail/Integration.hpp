#pragma once
// The integration sweep of the body pass (Integrator.hpp) over a range of bodies, written
// twice like the contact loop: portable, and AVX-512 over eight bodies at a time. The AVX-512
// sweep does the same operations in the same order without fused multiply-adds, so the two give
// bitwise identical states. Internal to the granular library.
#include <cstddef>
#include <cstdint>

#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Walls.hpp"

namespace triax::detail {

struct IntegrationSweep {
  double moved2 = 0.0;               // largest squared displacement from built_at [m^2]
  std::size_t first_bad = SIZE_MAX;  // first body whose position became non-finite
};

// The walls, for a cheap test of which ones a body may touch after its step.
struct WallScreen {
  const PlaneWall* planes = nullptr;
  std::size_t plane_count = 0;
  const CylinderWall* cylinder = nullptr;  // null: none
};

// Bit w of near[i]: body i overlaps plane w after the step; bit 15: it overlaps the cylinder.
constexpr std::uint16_t kCylinderBit = 1u << 15;

IntegrationSweep integratePortable(BodyStore& b, std::size_t begin, std::size_t end, double dt,
                                   const Vec3& gravity, const Vec3* built_at, const WallScreen& walls,
                                   std::uint16_t* near);
IntegrationSweep integrateAvx512(BodyStore& b, std::size_t begin, std::size_t end, double dt,
                                 const Vec3& gravity, const Vec3* built_at, const WallScreen& walls,
                                 std::uint16_t* near);

// The same test for one body.
inline std::uint16_t screenWalls(const WallScreen& walls, const Vec3& x, double radius) {
  std::uint16_t near = 0;
  for (std::size_t w = 0; w < walls.plane_count; ++w)
    if (dot(x - walls.planes[w].point, walls.planes[w].normal) < radius) near |= static_cast<std::uint16_t>(1u << w);
  if (const CylinderWall* c = walls.cylinder) {
    const Vec3 rel = x - c->center;
    const double inner = c->radius - radius;
    if (inner <= 0.0 || norm2(rel - dot(rel, c->axis) * c->axis) > inner * inner) near |= kCylinderBit;
  }
  return near;
}

}  // namespace triax::detail
