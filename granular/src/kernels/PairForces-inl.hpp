// The grain-grain contact loop (KernelSet::pair_forces): the geometry of the list's entries a
// vector at a time, the touching pairs packed into a ContactBatch, the law over the batch, and
// each pair's force into its bodies' wrenches in entry order, body i then body j, as a loop of
// one pair at a time would add them (so the sums do not depend on the lane count). Included
// once per Highway target by Kernels.cpp.
#if defined(TRIAX_PAIR_FORCES_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TRIAX_PAIR_FORCES_INL_H_
#undef TRIAX_PAIR_FORCES_INL_H_
#else
#define TRIAX_PAIR_FORCES_INL_H_
#endif

#include <hwy/cache_control.h>
#include <hwy/highway.h>

#include <algorithm>

#include "kernels/ContactLaw-inl.hpp"
#include "kernels/RecordLanes-inl.hpp"
#include "triax/granular/detail/PairKernels.hpp"
#include "triax/granular/detail/WallContacts.hpp"

HWY_BEFORE_NAMESPACE();
namespace triax::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The cross product a x b, component by component.
template <class V>
HWY_INLINE void cross3(V ax, V ay, V az, V bx, V by, V bz, V& cx, V& cy, V& cz) {
  cx = hn::MulSub(ay, bz, hn::Mul(az, by));
  cy = hn::MulSub(az, bx, hn::Mul(ax, bz));
  cz = hn::MulSub(ax, by, hn::Mul(ay, bx));
}

// The centres of the pairs (ii[l], jj[l]): i's minus j's (dx, dy, dz), its square d2, the sum of
// the radii, and whether they overlap.
template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Mask<D> separation(D d, const double* kin, const std::uint32_t* ii, const std::uint32_t* jj, V& dx,
                                  V& dy, V& dz, V& d2, V& ri, V& rj, V& reach) {
  V xi, yi, zi, xj, yj, zj;
  loadFields4(d, kin, 8, 0, ii, xi, yi, zi, ri);
  loadFields4(d, kin, 8, 0, jj, xj, yj, zj, rj);
  dx = hn::Sub(xi, xj), dy = hn::Sub(yi, yj), dz = hn::Sub(zi, zj);
  d2 = dot3<D>(dx, dy, dz, dx, dy, dz);
  reach = hn::Add(ri, rj);
  return hn::Lt(d2, hn::Mul(reach, reach));
}

// The distance of the centres, from its square.
template <class D, class V = hn::Vec<D>>
HWY_INLINE V distance(D d, V d2) {
  return hn::Sqrt(hn::Max(d2, hn::Set(d, 1e-300)));
}

// Entries [e, e + Lanes(d)): their geometry; the touching pairs appended to the batch with their
// tangential displacements; the others' displacements zeroed. kRolling: the rolling resistance
// here, on the entries' own lanes (of the law it needs only the normal force, computed here and
// handed to the law): their rolling angles advanced in place (zeroed where the pair does not
// touch) and the touching pairs' rolling torques appended to the rolling batch.
template <bool kRolling, class D>
TRIAX_PHASE void collectPairs(D d, const PairContext& c, const PairRange& r, std::size_t e, ContactBatch& b,
                              RollingBatch* rb, const RollingConstants& rolling) {
  using V = hn::Vec<D>;
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  const std::size_t lanes = hn::Lanes(d);
  HWY_ALIGN std::uint32_t ii[kLanes], jj[kLanes];
  for (std::size_t l = 0; l < lanes; ++l) ii[l] = r.owner[e + l], jj[l] = r.partner[e + l];
  const double* kin = &c.kin[0].x;
  const double* spin = &c.spin[0].wx;
  V dx, dy, dz, d2, ri, rj, reach;
  const auto touch = separation(d, kin, ii, jj, dx, dy, dz, d2, ri, rj, reach);
  const V sx = hn::LoadU(d, r.sx + e), sy = hn::LoadU(d, r.sy + e), sz = hn::LoadU(d, r.sz + e);
  hn::StoreU(hn::IfThenElseZero(touch, sx), d, r.sx + e);
  hn::StoreU(hn::IfThenElseZero(touch, sy), d, r.sy + e);
  hn::StoreU(hn::IfThenElseZero(touch, sz), d, r.sz + e);
  if (hn::AllFalse(d, touch)) {
    if constexpr (kRolling)
      for (double* a : {r.rx, r.ry, r.rz}) hn::StoreU(hn::Zero(d), d, a + e);
    return;
  }

  V vxi, vyi, vzi, mi, vxj, vyj, vzj, mj, wxi, wyi, wzi, wxj, wyj, wzj, inv_inertia_i, inv_inertia_j;
  loadFields4(d, kin, 8, 4, ii, vxi, vyi, vzi, mi);
  loadFields4(d, kin, 8, 4, jj, vxj, vyj, vzj, mj);
  loadFields4(d, spin, 4, 0, ii, wxi, wyi, wzi, inv_inertia_i);
  loadFields4(d, spin, 4, 0, jj, wxj, wyj, wzj, inv_inertia_j);
  const V dist = distance(d, d2);
  // With rolling resistance 1/reach too (R* = r_i r_j / reach): one division for both.
  V inv_dist, inv_reach;
  if constexpr (kRolling) {
    const V inv_product = hn::Div(hn::Set(d, 1.0), hn::Mul(dist, reach));
    inv_dist = hn::Mul(reach, inv_product), inv_reach = hn::Mul(dist, inv_product);
  } else {
    inv_dist = hn::Div(hn::Set(d, 1.0), dist);
  }
  const V nx = hn::Mul(dx, inv_dist), ny = hn::Mul(dy, inv_dist), nz = hn::Mul(dz, inv_dist);
  const V overlap = hn::Sub(reach, dist);
  const V half = hn::Set(d, 0.5);
  const V lever_i = hn::NegMulAdd(half, overlap, ri), lever_j = hn::NegMulAdd(half, overlap, rj);
  // The contact points' velocities: v_i - lever_i (w_i x n) and v_j + lever_j (w_j x n).
  V cix, ciy, ciz, cjx, cjy, cjz;
  cross3(wxi, wyi, wzi, nx, ny, nz, cix, ciy, ciz);
  cross3(wxj, wyj, wzj, nx, ny, nz, cjx, cjy, cjz);
  const V vx = hn::Sub(hn::NegMulAdd(lever_i, cix, vxi), hn::MulAdd(lever_j, cjx, vxj));
  const V vy = hn::Sub(hn::NegMulAdd(lever_i, ciy, vyi), hn::MulAdd(lever_j, cjy, vyj));
  const V vz = hn::Sub(hn::NegMulAdd(lever_i, ciz, vzi), hn::MulAdd(lever_j, cjz, vzj));

  const std::size_t k = b.size;
  const auto pack = packing(d, touch);
  packLanes(d, pack, b.nx + k, nx), packLanes(d, pack, b.ny + k, ny), packLanes(d, pack, b.nz + k, nz);
  packLanes(d, pack, b.overlap + k, overlap), packLanes(d, pack, b.mobility + k, hn::Add(mi, mj));
  packLanes(d, pack, b.vx + k, vx), packLanes(d, pack, b.vy + k, vy), packLanes(d, pack, b.vz + k, vz);
  packLanes(d, pack, b.sx + k, sx), packLanes(d, pack, b.sy + k, sy), packLanes(d, pack, b.sz + k, sz);
  packLanes(d, pack, b.lever_i + k, lever_i), packLanes(d, pack, b.lever_j + k, lever_j);
  if constexpr (kRolling) {
    const V fn = normalForce(d, c.law, overlap, dot3<D>(vx, vy, vz, nx, ny, nz));
    packLanes(d, pack, b.fn + k, fn);  // for the law (contactLawOf<true>)
    V ax = hn::LoadU(d, r.rx + e), ay = hn::LoadU(d, r.ry + e), az = hn::LoadU(d, r.rz + e), mx, my, mz, limit;
    rollingTorque(d, rolling, nx, ny, nz, hn::Sub(wxi, wxj), hn::Sub(wyi, wyj), hn::Sub(wzi, wzj),
                  hn::Mul(hn::Mul(ri, rj), inv_reach), hn::Add(inv_inertia_i, inv_inertia_j), fn, ax, ay, az, mx, my,
                  mz, limit);
    hn::StoreU(hn::IfThenElseZero(touch, ax), d, r.rx + e);
    hn::StoreU(hn::IfThenElseZero(touch, ay), d, r.ry + e);
    hn::StoreU(hn::IfThenElseZero(touch, az), d, r.rz + e);
    packLanes(d, pack, rb->mx + k, mx), packLanes(d, pack, rb->my + k, my), packLanes(d, pack, rb->mz + k, mz);
    if (c.law.rolling_damping > 0.0) packLanes(d, pack, rb->limit + k, limit);
  }
  std::uint8_t bits[(kLanes + 7) / 8] = {};
  hn::StoreMaskBits(d, touch, bits);
  std::size_t m = k;
  for (std::size_t l = 0; l < lanes; ++l) {
    b.body[m] = ii[l], b.partner[m] = jj[l], b.entry[m] = static_cast<std::uint32_t>(e + l);
    m += (bits[l / 8] >> (l % 8)) & 1u;
  }
  b.size = m;
}

// Each wrench gets (force, torque, 1 contact, 0): records of eight fields (Wrench), added a
// vector of at most 4 lanes at a time. Consecutive contacts mostly share body i, so each add
// reads what the one before stored: on AMD's Zen 4 a 512-bit load waits long for a 512-bit store
// to the same record (it runs both as two 256-bit halves), and the contact loop ran 25 % longer
// with whole-record adds than with two 256-bit ones. The lanes must divide 8: 1, 2 or 4 do, and
// SVE's at most 4 (2 or 4), where 8 of them could be 6 (384-bit vectors).
HWY_INLINE void addWrenchRecord(double* to, const double* record) {
  const hn::CappedTag<double, 4> d;
  for (std::size_t f = 0; f < 8; f += hn::Lanes(d))
    hn::StoreU(hn::Add(hn::LoadU(d, to + f), hn::Load(d, record + f)), d, to + f);
}

// The forces of the batch's pairs [k, k + Lanes(d)) on their bodies (kRolling: with the rolling
// torques, +M on i and -M on j).
template <bool kRolling, class D>
TRIAX_PHASE void applyPairForces(D d, const ContactBatch& b, const RollingBatch* rb, std::size_t k, Wrench* wrench) {
  using V = hn::Vec<D>;
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  const std::size_t lanes = std::min(hn::Lanes(d), b.size - k);
  const V nx = hn::Load(d, b.nx + k), ny = hn::Load(d, b.ny + k), nz = hn::Load(d, b.nz + k);
  const V fn = hn::Load(d, b.fn + k), ftx = hn::Load(d, b.ftx + k), fty = hn::Load(d, b.fty + k),
          ftz = hn::Load(d, b.ftz + k);
  const V fx = hn::MulAdd(fn, nx, ftx), fy = hn::MulAdd(fn, ny, fty), fz = hn::MulAdd(fn, nz, ftz);
  V qx, qy, qz;  // n x F_t; body i's torque is -lever_i n x F_t, body j's -lever_j n x F_t
  cross3(nx, ny, nz, ftx, fty, ftz, qx, qy, qz);
  const V li = hn::Neg(hn::Load(d, b.lever_i + k)), lj = hn::Neg(hn::Load(d, b.lever_j + k));
  const V one = hn::Set(d, 1.0), zero = hn::Zero(d);
  V tix = hn::Mul(li, qx), tiy = hn::Mul(li, qy), tiz = hn::Mul(li, qz);
  V tjx = hn::Mul(lj, qx), tjy = hn::Mul(lj, qy), tjz = hn::Mul(lj, qz);
  if constexpr (kRolling) {
    const V mx = hn::Load(d, rb->mx + k), my = hn::Load(d, rb->my + k), mz = hn::Load(d, rb->mz + k);
    tix = hn::Add(tix, mx), tiy = hn::Add(tiy, my), tiz = hn::Add(tiz, mz);
    tjx = hn::Sub(tjx, mx), tjy = hn::Sub(tjy, my), tjz = hn::Sub(tjz, mz);
  }
  HWY_ALIGN double on_i[kLanes][8], on_j[kLanes][8];
  storeConsecutive4(d, &on_i[0][0], 8, 0, 0, fx, fy, fz, tix);
  storeConsecutive4(d, &on_i[0][0], 8, 4, 0, tiy, tiz, one, zero);
  storeConsecutive4(d, &on_j[0][0], 8, 0, 0, hn::Neg(fx), hn::Neg(fy), hn::Neg(fz), tjx);
  storeConsecutive4(d, &on_j[0][0], 8, 4, 0, tjy, tjz, one, zero);
  for (std::size_t l = 0; l < lanes; ++l) {
    addWrenchRecord(&wrench[b.body[k + l]].force.x, on_i[l]);
    addWrenchRecord(&wrench[b.partner[k + l]].force.x, on_j[l]);
  }
}

// The batch's law and forces (kRolling: with the rolling torques collected); the new
// displacements back to their entries.
template <bool kRolling>
void flushPairs(const PairContext& c, const PairRange& r, ContactBatch& b, RollingBatch* rb) {
  contactLawOf<kRolling>(c.law, c.dt, c.dt_history, b);
  if constexpr (kRolling)
    if (c.law.rolling_damping > 0.0) capRollingTorques(*rb, b.size);
  const hn::ScalableTag<double> d;
  for (std::size_t k = 0; k < b.size; k += hn::Lanes(d)) applyPairForces<kRolling>(d, b, rb, k, c.wrench);
  for (std::size_t k = 0; k < b.size; ++k) {
    const std::uint32_t e = b.entry[k];
    r.sx[e] = b.sx[k], r.sy[e] = b.sy[k], r.sz[e] = b.sz[k];
  }
  b.checkGuards();  // the bounds tests' layout only: a no-op in the engine's
  if constexpr (kRolling) rb->checkGuards();
  b.size = 0;
}

// The contact loop with (kRolling) or without rolling resistance; the rolling batch is only
// touched with it.
template <bool kRolling>
void pairForcesOf(const PairContext& c, const PairRange& r, RollingBatch* rolling) {
  const hn::ScalableTag<double> d;
  const hn::CappedTag<double, 1> d1;  // the entries after the last whole vector
  const std::size_t lanes = hn::Lanes(d);
  ContactBatch batch;
  const RollingConstants rolling_law(c.law, c.dt_history);
  std::size_t e = r.begin;
  while (e < r.end) {
    for (; e + lanes <= r.end && batch.hasRoomFor(lanes); e += lanes) {
      // The partners a few vectors ahead: their records are often not in cache yet.
      if (e + 5 * lanes <= r.end)
        for (std::size_t l = 0; l < lanes; ++l) {
          const std::uint32_t p = r.partner[e + 4 * lanes + l];
          hwy::Prefetch(&c.kin[p]), hwy::Prefetch(&c.spin[p]), hwy::Prefetch(&c.wrench[p]);
        }
      collectPairs<kRolling>(d, c, r, e, batch, rolling, rolling_law);
    }
    for (; e < r.end && e + lanes > r.end && batch.hasRoomFor(1); ++e)
      collectPairs<kRolling>(d1, c, r, e, batch, rolling, rolling_law);
    flushPairs<kRolling>(c, r, batch, rolling);
  }
}

inline void pairForces(const PairContext& c, const PairRange& r) {
  if (!c.law.rolls()) return pairForcesOf<false>(c, r, nullptr);
  RollingBatch rolling;
  pairForcesOf<true>(c, r, &rolling);
}

// Entries [e, e + Lanes(d)): each pair's overlap [m], 0 where it does not touch.
template <class D>
HWY_INLINE void overlapLanes(D d, const PairContext& c, const PairRange& r, std::size_t e, double* overlap) {
  using V = hn::Vec<D>;
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  HWY_ALIGN std::uint32_t ii[kLanes], jj[kLanes];
  for (std::size_t l = 0; l < hn::Lanes(d); ++l) ii[l] = r.owner[e + l], jj[l] = r.partner[e + l];
  V dx, dy, dz, d2, ri, rj, reach;
  const auto touch = separation(d, &c.kin[0].x, ii, jj, dx, dy, dz, d2, ri, rj, reach);
  hn::StoreU(hn::IfThenElseZero(touch, hn::Sub(reach, distance(d, d2))), d, overlap + (e - r.begin));
}

inline void pairOverlaps(const PairContext& c, const PairRange& r, double* overlap) {
  const hn::ScalableTag<double> d;
  const hn::CappedTag<double, 1> d1;
  std::size_t e = r.begin;
  for (; e + hn::Lanes(d) <= r.end; e += hn::Lanes(d)) overlapLanes(d, c, r, e, overlap);
  for (; e < r.end; ++e) overlapLanes(d1, c, r, e, overlap);
}

}  // namespace triax::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // TRIAX_PAIR_FORCES_INL_H_
