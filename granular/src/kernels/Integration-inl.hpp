// The integration sweep (KernelSet::integrate, detail/Integration.hpp) a vector of bodies at a
// time: the step of docs/model.md, "Time integration" (leap-frog translation, spin, the
// orientation's Euler step with its first-order renormalisation), the damping mobility of the
// tangential dashpot (docs/model.md), the displacement since the list was made, the cleared
// wrench and the walls' screen. Included once per Highway target by Kernels.cpp.
#if defined(TRIAX_INTEGRATION_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TRIAX_INTEGRATION_INL_H_
#undef TRIAX_INTEGRATION_INL_H_
#else
#define TRIAX_INTEGRATION_INL_H_
#endif

#include <hwy/highway.h>

#include <algorithm>

#include "kernels/ContactLaw-inl.hpp"
#include "kernels/RecordLanes-inl.hpp"
#include "triax/granular/detail/Integration.hpp"

HWY_BEFORE_NAMESPACE();
namespace triax::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Bodies [i, i + Lanes(d)).
template <class D>
HWY_INLINE void sweepLanes(D d, BodyStore& b, std::size_t i, const SweepContext& c, IntegrationSweep& out) {
  using V = hn::Vec<D>;
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  const std::size_t lanes = hn::Lanes(d);
  double* wrench = &b.wrench[0].force.x;
  V fx, fy, fz, tx, ty, tz, contacts, unused;
  loadConsecutive4(d, wrench, 8, 0, i, fx, fy, fz, tx);
  loadConsecutive4(d, wrench, 8, 4, i, ty, tz, contacts, unused);
  V x, y, z, radius, vx, vy, vz, mobility, wx, wy, wz, inv_i;
  loadConsecutive4(d, &c.kin[0].x, 8, 0, i, x, y, z, radius);
  loadConsecutive4(d, &c.kin[0].x, 8, 4, i, vx, vy, vz, mobility);
  loadConsecutive4(d, &c.spin[0].wx, 4, 0, i, wx, wy, wz, inv_i);
  const V inv_m = hn::LoadU(d, &b.inv_mass[i]);
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0);
  for (std::size_t l = 0; l < lanes; ++l) b.wrench[i + l] = {};

  // The damping mobility: 1/m + r^2/I, times the contact count (at least 1) for the network scheme.
  mobility = zero;
  if (c.scheme != TangentialDamping::Explicit) {
    mobility = hn::MulAdd(hn::Mul(radius, radius), inv_i, inv_m);
    if (c.scheme == TangentialDamping::ImplicitNetwork) mobility = hn::Mul(mobility, hn::Max(contacts, one));
  }
  if (c.move) {
    const V dt = hn::Set(d, c.dt);
    const V am = hn::Mul(dt, inv_m), ai = hn::Mul(dt, inv_i);
    if (c.gravity == Vec3{}) {  // no mass term: the mass stream is not read
      vx = hn::MulAdd(am, fx, vx), vy = hn::MulAdd(am, fy, vy), vz = hn::MulAdd(am, fz, vz);
    } else {
      const V m = hn::LoadU(d, &b.mass[i]);
      vx = hn::MulAdd(am, hn::MulAdd(hn::Set(d, c.gravity.x), m, fx), vx);
      vy = hn::MulAdd(am, hn::MulAdd(hn::Set(d, c.gravity.y), m, fy), vy);
      vz = hn::MulAdd(am, hn::MulAdd(hn::Set(d, c.gravity.z), m, fz), vz);
    }
    wx = hn::MulAdd(ai, tx, wx), wy = hn::MulAdd(ai, ty, wy), wz = hn::MulAdd(ai, tz, wz);
    x = hn::MulAdd(dt, vx, x), y = hn::MulAdd(dt, vy, y), z = hn::MulAdd(dt, vz, z);

    // The orientation of the bodies that rotate: an explicit Euler step of dq/dt = 1/2 (0, w) q
    // (w in the ground frame), renormalised by one Newton step for 1/sqrt(|q|^2) from 1: the step
    // leaves |q|^2 = 1 + (|w| dt / 2)^2, so the error is about (|w| dt)^4 / 40 (2e-18 at
    // 100 rad/s and dt = 1e-6 s), and repeated steps pull a larger drift back to 1 quadratically.
    OrientationArrays& o = *c.orientation;
    const V qw = hn::LoadU(d, &o.w[i]), qx = hn::LoadU(d, &o.x[i]), qy = hn::LoadU(d, &o.y[i]),
            qz = hn::LoadU(d, &o.z[i]);
    const V h = hn::Set(d, 0.5 * c.dt);
    const V rw = hn::NegMulAdd(h, dot3<D>(wx, wy, wz, qx, qy, qz), qw);
    const V rx = hn::MulAdd(h, hn::MulSub(wx, qw, hn::MulSub(wz, qy, hn::Mul(wy, qz))), qx);
    const V ry = hn::MulAdd(h, hn::MulSub(wy, qw, hn::MulSub(wx, qz, hn::Mul(wz, qx))), qy);
    const V rz = hn::MulAdd(h, hn::MulSub(wz, qw, hn::MulSub(wy, qx, hn::Mul(wx, qy))), qz);
    const V n2 = hn::MulAdd(rw, rw, hn::MulAdd(rx, rx, hn::MulAdd(ry, ry, hn::Mul(rz, rz))));
    const V renorm = hn::NegMulAdd(hn::Set(d, 0.5), n2, hn::Set(d, 1.5));
    HWY_ALIGN double rotates[kLanes];
    for (std::size_t l = 0; l < lanes; ++l) rotates[l] = b.rotates[i + l] ? 1.0 : 0.0;
    const auto turn = hn::Gt(hn::Load(d, rotates), zero);
    hn::StoreU(hn::IfThenElse(turn, hn::Mul(rw, renorm), qw), d, &o.w[i]);
    hn::StoreU(hn::IfThenElse(turn, hn::Mul(rx, renorm), qx), d, &o.x[i]);
    hn::StoreU(hn::IfThenElse(turn, hn::Mul(ry, renorm), qy), d, &o.y[i]);
    hn::StoreU(hn::IfThenElse(turn, hn::Mul(rz, renorm), qz), d, &o.z[i]);

    // The displacement since the list was made, unless every lane is slow enough (then
    // listed_at is not read: the sweep waits on memory). A non-finite speed compares false.
    const V v2 = dot3<D>(vx, vy, vz, vx, vy, vz);
    out.speed2 = std::max(out.speed2, hn::GetLane(hn::MaxOfLanes(d, v2)));
    if (!hn::AllTrue(d, hn::Le(v2, hn::Set(d, c.unchecked_speed2)))) {
      HWY_ALIGN double lx[kLanes], ly[kLanes], lz[kLanes];
      for (std::size_t l = 0; l < lanes; ++l) lx[l] = c.listed_at[i + l].x, ly[l] = c.listed_at[i + l].y, lz[l] = c.listed_at[i + l].z;
      const V dx = hn::Sub(x, hn::Load(d, lx)), dy = hn::Sub(y, hn::Load(d, ly)), dz = hn::Sub(z, hn::Load(d, lz));
      const V d2 = dot3<D>(dx, dy, dz, dx, dy, dz);
      const auto finite = hn::Lt(d2, hn::Set(d, kBlownUpDisplacement2));
      if (!hn::AllTrue(d, finite) && out.first_bad == SIZE_MAX)
        out.first_bad = i + static_cast<std::size_t>(hn::FindFirstTrue(d, hn::Not(finite)));
      out.moved2 = std::max(out.moved2, hn::GetLane(hn::MaxOfLanes(d, hn::IfThenElseZero(finite, d2))));
    }
  }

  // Which walls each body may touch after its step: bit w for plane w, kCylinderBit for the
  // cylinder (summed as doubles: powers of two, exact).
  V bits = zero;
  for (std::size_t k = 0; k < c.walls.plane_count; ++k) {
    const PlaneWall& p = c.walls.planes[k];
    const V dist = dot3<D>(hn::Sub(x, hn::Set(d, p.point.x)), hn::Sub(y, hn::Set(d, p.point.y)),
                           hn::Sub(z, hn::Set(d, p.point.z)), hn::Set(d, p.normal.x), hn::Set(d, p.normal.y),
                           hn::Set(d, p.normal.z));
    bits = hn::IfThenElse(hn::Lt(dist, radius), hn::Add(bits, hn::Set(d, static_cast<double>(1u << k))), bits);
  }
  if (const CylinderWall* cyl = c.walls.cylinder) {
    const V rx = hn::Sub(x, hn::Set(d, cyl->center.x)), ry = hn::Sub(y, hn::Set(d, cyl->center.y)),
            rz = hn::Sub(z, hn::Set(d, cyl->center.z));
    const V ax = hn::Set(d, cyl->axis.x), ay = hn::Set(d, cyl->axis.y), az = hn::Set(d, cyl->axis.z);
    const V along = dot3<D>(rx, ry, rz, ax, ay, az);
    const V px = hn::NegMulAdd(along, ax, rx), py = hn::NegMulAdd(along, ay, ry), pz = hn::NegMulAdd(along, az, rz);
    const V inner = hn::Sub(hn::Set(d, cyl->radius), radius);
    const auto reach = hn::Or(hn::Le(inner, zero), hn::Gt(dot3<D>(px, py, pz, px, py, pz), hn::Mul(inner, inner)));
    bits = hn::IfThenElse(reach, hn::Add(bits, hn::Set(d, static_cast<double>(kCylinderBit))), bits);
  }
  HWY_ALIGN double near[kLanes];
  hn::Store(bits, d, near);
  for (std::size_t l = 0; l < lanes; ++l) c.near[i + l] = static_cast<std::uint16_t>(near[l]);

  // The records of the contact loop.
  storeConsecutive4(d, &c.kin[0].x, 8, 0, i, x, y, z, radius);
  storeConsecutive4(d, &c.kin[0].x, 8, 4, i, vx, vy, vz, mobility);
  storeConsecutive4(d, &c.spin[0].wx, 4, 0, i, wx, wy, wz, inv_i);
}

inline IntegrationSweep integrate(BodyStore& b, std::size_t begin, std::size_t end, const SweepContext& c) {
  const hn::ScalableTag<double> d;
  const hn::CappedTag<double, 1> d1;  // the bodies after the last whole vector
  IntegrationSweep out;
  std::size_t i = begin;
  for (; i + hn::Lanes(d) <= end; i += hn::Lanes(d)) sweepLanes(d, b, i, c, out);
  for (; i < end; ++i) sweepLanes(d1, b, i, c, out);
  return out;
}

}  // namespace triax::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // TRIAX_INTEGRATION_INL_H_
