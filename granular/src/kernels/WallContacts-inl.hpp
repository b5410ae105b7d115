// The grain-wall contacts' collection and forces (KernelSet::collect_plane, collect_cylinder,
// apply_wall_forces), a vector of candidates at a time, the contacts found packed into the batch
// in candidate order. Included once per Highway target by Kernels.cpp.
#if defined(TRIAX_WALL_CONTACTS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TRIAX_WALL_CONTACTS_INL_H_
#undef TRIAX_WALL_CONTACTS_INL_H_
#else
#define TRIAX_WALL_CONTACTS_INL_H_
#endif

#include <hwy/highway.h>

#include <algorithm>

#include "kernels/PairForces-inl.hpp"
#include "kernels/RecordLanes-inl.hpp"
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/WallContacts.hpp"

HWY_BEFORE_NAMESPACE();
namespace triax::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Candidates [first, first + Lanes(d)) and the wall's geometry: touch(body state..., n, overlap)
// gives the touching lanes, the unit normal towards the body and the overlap [m]; what the wall
// adds to the contact point's velocity comes from wall_velocity(contact point, n), its spin from
// wallSpin. Where `rolling` is given, the contacts' spins relative to the wall, rolling radii and
// inverse inertias go to it (their rolling angles are left to the caller).
template <class D, class Touch>
HWY_INLINE void collectWallLanes(D d, const WallCandidates& c, std::size_t first, std::uint32_t bit,
                                 ContactBatch& b, RollingBatch* rolling, const Touch& touch) {
  using V = hn::Vec<D>;
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  const std::size_t lanes = hn::Lanes(d);
  HWY_ALIGN std::uint32_t idx[kLanes];
  HWY_ALIGN double screened[kLanes];
  bool any = false;
  for (std::size_t l = 0; l < lanes; ++l) {
    idx[l] = c.body[first + l];
    screened[l] = (c.near[first + l] & bit) ? 1.0 : 0.0;
    any = any || screened[l] != 0.0;
  }
  if (!any) return;
  V x, y, z, radius, vx, vy, vz, mobility, wx, wy, wz, inv_inertia;
  loadFields4(d, &c.kin[0].x, 8, 0, idx, x, y, z, radius);
  V nx, ny, nz, overlap, ux, uy, uz;  // u: the wall's velocity at the contact point
  const auto hit = hn::And(hn::Gt(hn::Load(d, screened), hn::Zero(d)), touch(x, y, z, radius, nx, ny, nz, overlap));
  if (hn::AllFalse(d, hit)) return;
  loadFields4(d, &c.kin[0].x, 8, 4, idx, vx, vy, vz, mobility);
  loadFields4(d, &c.spin[0].wx, 4, 0, idx, wx, wy, wz, inv_inertia);
  const V lever = hn::NegMulAdd(hn::Set(d, 0.5), overlap, radius);
  touch.wallVelocity(hn::NegMulAdd(lever, nx, x), hn::NegMulAdd(lever, ny, y), hn::NegMulAdd(lever, nz, z), ux, uy, uz);
  // The contact point's velocity v - lever (w x n), relative to the wall's.
  V cx, cy, cz;
  cross3(wx, wy, wz, nx, ny, nz, cx, cy, cz);
  const V rvx = hn::Sub(hn::NegMulAdd(lever, cx, vx), ux), rvy = hn::Sub(hn::NegMulAdd(lever, cy, vy), uy),
          rvz = hn::Sub(hn::NegMulAdd(lever, cz, vz), uz);
  const std::size_t k = b.size;
  const auto pack = packing(d, hit);
  packLanes(d, pack, b.nx + k, nx), packLanes(d, pack, b.ny + k, ny), packLanes(d, pack, b.nz + k, nz);
  packLanes(d, pack, b.overlap + k, overlap), packLanes(d, pack, b.mobility + k, mobility);
  packLanes(d, pack, b.vx + k, rvx), packLanes(d, pack, b.vy + k, rvy), packLanes(d, pack, b.vz + k, rvz);
  packLanes(d, pack, b.lever_i + k, lever);
  if (rolling) {
    V ox, oy, oz;
    touch.wallSpin(ox, oy, oz);
    packLanes(d, pack, rolling->wx + k, hn::Sub(wx, ox)), packLanes(d, pack, rolling->wy + k, hn::Sub(wy, oy));
    packLanes(d, pack, rolling->wz + k, hn::Sub(wz, oz));
    packLanes(d, pack, rolling->radius + k, radius), packLanes(d, pack, rolling->inv_inertia + k, inv_inertia);
  }
  std::uint8_t bits[(kLanes + 7) / 8] = {};
  hn::StoreMaskBits(d, hit, bits);
  std::size_t m = k;
  for (std::size_t l = 0; l < lanes; ++l) {
    b.body[m] = idx[l];
    m += (bits[l / 8] >> (l % 8)) & 1u;
  }
  b.size = m;
}

// The candidates from `first` on while the batch has room for a vector more.
template <class MakeTouch>
HWY_INLINE std::size_t collectWall(const WallCandidates& c, std::size_t first, std::uint32_t bit, ContactBatch& b,
                                   RollingBatch* rolling, const MakeTouch& make_touch) {
  const hn::ScalableTag<double> d;
  const hn::CappedTag<double, 1> d1;
  const std::size_t lanes = hn::Lanes(d);
  for (; first + lanes <= c.count && b.hasRoomFor(lanes); first += lanes)
    collectWallLanes(d, c, first, bit, b, rolling, make_touch(d));
  for (; first < c.count && first + lanes > c.count && b.hasRoomFor(lanes); ++first)
    collectWallLanes(d1, c, first, bit, b, rolling, make_touch(d1));
  return first;
}

// A plane: overlap r - (x - p).n where positive; the wall's velocity v_w + w_w x (contact - p).
template <class D>
struct PlaneTouch {
  using V = hn::Vec<D>;
  D d;
  const PlaneWall& w;
  auto operator()(V x, V y, V z, V radius, V& nx, V& ny, V& nz, V& overlap) const {
    nx = hn::Set(d, w.normal.x), ny = hn::Set(d, w.normal.y), nz = hn::Set(d, w.normal.z);
    const V dist = dot3<D>(hn::Sub(x, hn::Set(d, w.point.x)), hn::Sub(y, hn::Set(d, w.point.y)),
                           hn::Sub(z, hn::Set(d, w.point.z)), nx, ny, nz);
    overlap = hn::Sub(radius, dist);
    return hn::Gt(overlap, hn::Zero(d));
  }
  void wallVelocity(V px, V py, V pz, V& ux, V& uy, V& uz) const {
    V cx, cy, cz;
    cross3(hn::Set(d, w.angular_velocity.x), hn::Set(d, w.angular_velocity.y), hn::Set(d, w.angular_velocity.z),
           hn::Sub(px, hn::Set(d, w.point.x)), hn::Sub(py, hn::Set(d, w.point.y)), hn::Sub(pz, hn::Set(d, w.point.z)),
           cx, cy, cz);
    ux = hn::Add(hn::Set(d, w.velocity.x), cx), uy = hn::Add(hn::Set(d, w.velocity.y), cy),
    uz = hn::Add(hn::Set(d, w.velocity.z), cz);
  }
  void wallSpin(V& ox, V& oy, V& oz) const {
    ox = hn::Set(d, w.angular_velocity.x), oy = hn::Set(d, w.angular_velocity.y), oz = hn::Set(d, w.angular_velocity.z);
  }
};

// The cylinder (at rest): overlap rho + r - R where positive, rho the distance from the axis;
// the normal points to the axis.
template <class D>
struct CylinderTouch {
  using V = hn::Vec<D>;
  D d;
  const CylinderWall& w;
  auto operator()(V x, V y, V z, V radius, V& nx, V& ny, V& nz, V& overlap) const {
    const V rx = hn::Sub(x, hn::Set(d, w.center.x)), ry = hn::Sub(y, hn::Set(d, w.center.y)),
            rz = hn::Sub(z, hn::Set(d, w.center.z));
    const V ax = hn::Set(d, w.axis.x), ay = hn::Set(d, w.axis.y), az = hn::Set(d, w.axis.z);
    const V along = dot3<D>(rx, ry, rz, ax, ay, az);
    const V px = hn::NegMulAdd(along, ax, rx), py = hn::NegMulAdd(along, ay, ry), pz = hn::NegMulAdd(along, az, rz);
    const V rho = hn::Sqrt(dot3<D>(px, py, pz, px, py, pz));
    overlap = hn::Sub(hn::Add(rho, radius), hn::Set(d, w.radius));
    const V minus_inv_rho = hn::Div(hn::Set(d, -1.0), hn::Max(rho, hn::Set(d, 1e-300)));
    nx = hn::Mul(minus_inv_rho, px), ny = hn::Mul(minus_inv_rho, py), nz = hn::Mul(minus_inv_rho, pz);
    return hn::And(hn::Gt(overlap, hn::Zero(d)), hn::Gt(rho, hn::Zero(d)));
  }
  void wallVelocity(V, V, V, V& ux, V& uy, V& uz) const { ux = uy = uz = hn::Zero(d); }
  void wallSpin(V& ox, V& oy, V& oz) const { ox = oy = oz = hn::Zero(d); }
};

inline std::size_t collectPlane(const WallCandidates& c, std::size_t first, const PlaneWall& wall, std::uint32_t bit,
                                ContactBatch& b, RollingBatch* rolling) {
  return collectWall(c, first, bit, b, rolling, [&](auto d) { return PlaneTouch<decltype(d)>{d, wall}; });
}

inline std::size_t collectCylinder(const WallCandidates& c, std::size_t first, const CylinderWall& wall,
                                   ContactBatch& b, RollingBatch* rolling) {
  return collectWall(c, first, kCylinderBit, b, rolling, [&](auto d) { return CylinderTouch<decltype(d)>{d, wall}; });
}

// Each contact's force and torque (with its rolling torque M where `rolling` is given: M on the
// body, -M on the wall) into its body's wrench and out of the wall's load, in batch order.
inline void applyWallForces(const ContactBatch& b, const RollingBatch* rolling, const KinematicRecord* kin,
                            Wrench* wrench, const Vec3& reference, WallLoad& load) {
  const hn::ScalableTag<double> d;
  using V = hn::Vec<decltype(d)>;
  constexpr std::size_t kLanes = hn::MaxLanes(decltype(d)());
  static_assert(kLanes <= kMaxLanes, "a batch array has room for a vector of kMaxLanes past its contacts");
  const V one = hn::Set(d, 1.0), zero = hn::Zero(d);
  for (std::size_t k = 0; k < b.size; k += hn::Lanes(d)) {
    const std::size_t lanes = std::min(hn::Lanes(d), b.size - k);
    HWY_ALIGN std::uint32_t idx[kLanes];
    for (std::size_t l = 0; l < hn::Lanes(d); ++l) idx[l] = b.body[k + std::min(l, lanes - 1)];
    const V nx = hn::Load(d, b.nx + k), ny = hn::Load(d, b.ny + k), nz = hn::Load(d, b.nz + k);
    const V ftx = hn::Load(d, b.ftx + k), fty = hn::Load(d, b.fty + k), ftz = hn::Load(d, b.ftz + k);
    const V fn = hn::Load(d, b.fn + k), lever = hn::Load(d, b.lever_i + k);
    const V fx = hn::MulAdd(fn, nx, ftx), fy = hn::MulAdd(fn, ny, fty), fz = hn::MulAdd(fn, nz, ftz);
    V qx, qy, qz;
    cross3(nx, ny, nz, ftx, fty, ftz, qx, qy, qz);
    const V minus_lever = hn::Neg(lever);
    V x, y, z, radius;
    loadFields4(d, &kin[0].x, 8, 0, idx, x, y, z, radius);
    // The load's torque about the reference: (contact point - reference) x F.
    V lx, ly, lz;
    cross3(hn::Sub(hn::NegMulAdd(lever, nx, x), hn::Set(d, reference.x)),
           hn::Sub(hn::NegMulAdd(lever, ny, y), hn::Set(d, reference.y)),
           hn::Sub(hn::NegMulAdd(lever, nz, z), hn::Set(d, reference.z)), fx, fy, fz, lx, ly, lz);
    V tx = hn::Mul(minus_lever, qx), ty = hn::Mul(minus_lever, qy), tz = hn::Mul(minus_lever, qz);
    if (rolling) {
      const V mx = hn::Load(d, rolling->mx + k), my = hn::Load(d, rolling->my + k), mz = hn::Load(d, rolling->mz + k);
      tx = hn::Add(tx, mx), ty = hn::Add(ty, my), tz = hn::Add(tz, mz);
      lx = hn::Add(lx, mx), ly = hn::Add(ly, my), lz = hn::Add(lz, mz);  // the load is taken off below
    }
    HWY_ALIGN double on_body[kLanes][8], on_wall[kLanes][8];
    storeConsecutive4(d, &on_body[0][0], 8, 0, 0, fx, fy, fz, tx);
    storeConsecutive4(d, &on_body[0][0], 8, 4, 0, ty, tz, one, zero);
    storeConsecutive4(d, &on_wall[0][0], 8, 0, 0, fx, fy, fz, lx);
    storeConsecutive4(d, &on_wall[0][0], 8, 4, 0, ly, lz, zero, zero);
    for (std::size_t l = 0; l < lanes; ++l) {
      addWrenchRecord(&wrench[idx[l]].force.x, on_body[l]);
      const double* f = on_wall[l];
      load.force.x -= f[0], load.force.y -= f[1], load.force.z -= f[2];
      load.torque.x -= f[3], load.torque.y -= f[4], load.torque.z -= f[5];
    }
    load.contacts += static_cast<int>(lanes);
  }
}

}  // namespace triax::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // TRIAX_WALL_CONTACTS_INL_H_
