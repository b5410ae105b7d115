// The contact law of docs/model.md ("The contact law", "The tangential dashpot") over the lanes
// of a ContactBatch, the one implementation every engine loop runs (grain-grain and grain-wall,
// on every target). ReferenceContacts.hpp has its own, written apart, as the oracle:
//
//   F_n = max(0, k_n d^1.5 - g_n d^0.5 v_n)      d: overlap [m], v_n = v.n: normal relative velocity
//   s  <- s - (s.n) n + v_t dt_history            tangential displacement, kept in the tangent plane
//   |s| <= mu F_n / k_t                            (the paper's sliding rule)
//   F_t = -k_t s - g_t' v_t,  |F_t| <= mu F_n      (Coulomb), g_t' = g_t / (1 + dt g_t M)
//
// Included once per Highway target by Kernels.cpp.
#if defined(TRIAX_CONTACT_LAW_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TRIAX_CONTACT_LAW_INL_H_
#undef TRIAX_CONTACT_LAW_INL_H_
#else
#define TRIAX_CONTACT_LAW_INL_H_
#endif

#include <hwy/highway.h>

#include <initializer_list>

// The grain-grain loop's phases (collection, law, forces) are inlined; scripts/count-instructions
// builds them apart (TRIAX_COUNT_PHASES) to count each one's instructions per target.
#ifndef TRIAX_PHASE
#ifdef TRIAX_COUNT_PHASES
#define TRIAX_PHASE HWY_NOINLINE
#else
#define TRIAX_PHASE HWY_INLINE
#endif
#endif

#include "triax/granular/ContactLaw.hpp"
#include "triax/granular/detail/WallContacts.hpp"

HWY_BEFORE_NAMESPACE();
namespace triax::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

template <class D, class V = hn::Vec<D>>
HWY_INLINE V dot3(V ax, V ay, V az, V bx, V by, V bz) {
  return hn::MulAdd(ax, bx, hn::MulAdd(ay, by, hn::Mul(az, bz)));
}

// Hertz with its dashpot: F_n = max(0, k_n d^1.5 - g_n d^0.5 v_n) [N] (a tiny root where d <= 0).
template <class D, class V = hn::Vec<D>>
HWY_INLINE V normalForce(D d, const ContactParams& p, V overlap, V vn) {
  const V root_d = hn::Sqrt(hn::Max(overlap, hn::Set(d, 1e-300)));
  return hn::Max(hn::Zero(d), hn::Mul(root_d, hn::MulSub(hn::Set(d, p.kn), overlap, hn::Mul(hn::Set(d, p.gamma_n), vn))));
}

// The rolling law's constants, worked out once per loop (a root among them).
struct RollingConstants {
  double stiffness;  // beta k_t: k_r = beta k_t R*^2 [N/m]
  double friction;   // mu_r
  double damping;    // 2 eta_r sqrt(3.5 beta k_t): C_r = damping R* / sqrt(1/I_i + 1/I_j)
  double dt_history;  // [s]
  RollingConstants(const ContactParams& p, double dt_h)
      : stiffness(p.rolling_stiffness * p.kt),
        friction(p.rolling_friction),
        damping(2.0 * p.rolling_damping * std::sqrt(3.5 * p.rolling_stiffness * p.kt)),
        dt_history(dt_h) {}
};

// The rolling resistance of ContactLaw.hpp on lanes: the rolling angle (ax, ay, az) advanced and
// clipped, the torque on i into (mx, my, mz). In: the unit normal, the spin of i relative to the
// other side, the rolling radius R* [m], 1/I_i + 1/I_j [1/(kg m^2)] and the normal force [N]; lanes
// of zeros give zeros. A lane at the cap needs limit / |k_r theta|, one below it the dashpot
// C_r = 2 eta_r sqrt(3.5 beta k_t) R* / sqrt(1/I_i + 1/I_j): both a number over a root, so one root
// and one division serve either.
//
// Below the cap the dashpot may push the torque past the limit, returned in `limit`: capRollingTorques
// caps it there (a pass of its own over the batch: the clip is often taken under shear, and a
// branch in the pair loop's collection slows it more than the pass costs; without a dashpot it
// is not needed).
template <class D, class V = hn::Vec<D>>
HWY_INLINE void rollingTorque(D d, const RollingConstants& law, V nx, V ny, V nz, V wx, V wy, V wz, V radius,
                              V inv_inertia, V fn, V& ax, V& ay, V& az, V& mx, V& my, V& mz, V& limit) {
  const V zero = hn::Zero(d), tiny = hn::Set(d, 1e-300);
  const V wn = dot3<D>(wx, wy, wz, nx, ny, nz);
  const V wrx = hn::NegMulAdd(wn, nx, wx), wry = hn::NegMulAdd(wn, ny, wy), wrz = hn::NegMulAdd(wn, nz, wz);
  const V an = dot3<D>(ax, ay, az, nx, ny, nz);
  const V dth = hn::Set(d, law.dt_history);
  ax = hn::MulAdd(dth, wrx, hn::NegMulAdd(an, nx, ax));
  ay = hn::MulAdd(dth, wry, hn::NegMulAdd(an, ny, ay));
  az = hn::MulAdd(dth, wrz, hn::NegMulAdd(an, nz, az));
  const V stiffness = hn::Mul(hn::Set(d, law.stiffness), hn::Mul(radius, radius));
  limit = hn::Mul(hn::Mul(hn::Set(d, law.friction), radius), fn);
  // The spring's torque k_r |theta| against the limit (0 = 0 where there is no contact: no cap).
  const V spring2 = hn::Mul(hn::Mul(stiffness, stiffness), dot3<D>(ax, ay, az, ax, ay, az));
  const auto capped = hn::Gt(spring2, hn::Mul(limit, limit));
  const V numerator = hn::IfThenElse(capped, limit, hn::Mul(hn::Set(d, law.damping), radius));
  const V ratio = hn::Div(numerator, hn::Sqrt(hn::Max(hn::IfThenElse(capped, spring2, inv_inertia), tiny)));
  const V scale = hn::IfThenElse(capped, ratio, hn::Set(d, 1.0));
  ax = hn::Mul(ax, scale), ay = hn::Mul(ay, scale), az = hn::Mul(az, scale);
  // No dashpot at the cap, nor where neither side turns.
  const V dashpot = hn::IfThenElseZero(hn::AndNot(capped, hn::Gt(inv_inertia, zero)), ratio);
  mx = hn::NegMulSub(stiffness, ax, hn::Mul(dashpot, wrx));  // -k_r theta - C_r w_r
  my = hn::NegMulSub(stiffness, ay, hn::Mul(dashpot, wry));
  mz = hn::NegMulSub(stiffness, az, hn::Mul(dashpot, wrz));
}

// The rolling torques of contacts [0, size) of the batch capped at their limits, |M| <= mu_r R*
// F_n (where the dashpot pushed them past it). The slots past the last contact are zeroed first.
inline void capRollingTorques(RollingBatch& r, std::size_t size) {
  const hn::ScalableTag<double> d;
  using V = hn::Vec<decltype(d)>;
  for (RollingBatch::Array<double>* in : {&r.mx, &r.my, &r.mz, &r.limit}) hn::StoreU(hn::Zero(d), d, in->slot + size);
  for (std::size_t k = 0; k < size; k += hn::Lanes(d)) {
    V mx = hn::Load(d, r.mx + k), my = hn::Load(d, r.my + k), mz = hn::Load(d, r.mz + k);
    const V limit = hn::Load(d, r.limit + k), m2 = dot3<decltype(d)>(mx, my, mz, mx, my, mz);
    const auto over = hn::Gt(m2, hn::Mul(limit, limit));
    if (hn::AllFalse(d, over)) continue;
    const V scale = hn::IfThenElse(over, hn::Div(limit, hn::Sqrt(hn::Max(m2, hn::Set(d, 1e-300)))), hn::Set(d, 1.0));
    hn::Store(hn::Mul(mx, scale), d, r.mx + k), hn::Store(hn::Mul(my, scale), d, r.my + k);
    hn::Store(hn::Mul(mz, scale), d, r.mz + k);
  }
}

// The law for lanes [k, k + Lanes(d)) of the batch, k below its size. Lanes past its size read
// zeros (contactLaw), are stored in the arrays' room past the last contact (BatchArray) and
// ignored by the caller. kNormalForceGiven: the batch holds the normal forces already (the pair
// loop with rolling resistance computes them at collection).
template <bool kNormalForceGiven = false, class D>
TRIAX_PHASE void contactLawLanes(D d, const ContactParams& p, double dt, double dt_history, ContactBatch& b,
                                std::size_t k) {
  static_assert(hn::MaxLanes(D()) <= kMaxLanes, "a batch array has room for a vector of kMaxLanes past its contacts");
  using V = hn::Vec<D>;
  const V one = hn::Set(d, 1.0), tiny = hn::Set(d, 1e-300);
  const V nx = hn::Load(d, b.nx + k), ny = hn::Load(d, b.ny + k), nz = hn::Load(d, b.nz + k);
  const V vx = hn::Load(d, b.vx + k), vy = hn::Load(d, b.vy + k), vz = hn::Load(d, b.vz + k);
  const V overlap = hn::Load(d, b.overlap + k);
  const V vn = dot3<D>(vx, vy, vz, nx, ny, nz);
  const V vtx = hn::NegMulAdd(vn, nx, vx), vty = hn::NegMulAdd(vn, ny, vy), vtz = hn::NegMulAdd(vn, nz, vz);
  V fn;
  if constexpr (kNormalForceGiven) fn = hn::Load(d, b.fn + k);
  else fn = normalForce(d, p, overlap, vn);

  V sx = hn::Load(d, b.sx + k), sy = hn::Load(d, b.sy + k), sz = hn::Load(d, b.sz + k);
  const V sn = dot3<D>(sx, sy, sz, nx, ny, nz);
  const V dth = hn::Set(d, dt_history);
  sx = hn::MulAdd(dth, vtx, hn::NegMulAdd(sn, nx, sx));
  sy = hn::MulAdd(dth, vty, hn::NegMulAdd(sn, ny, sy));
  sz = hn::MulAdd(dth, vtz, hn::NegMulAdd(sn, nz, sz));
  const V friction = hn::Mul(hn::Set(d, p.mu), fn);
  const V s_max = hn::Mul(friction, hn::Set(d, 1.0 / p.kt));
  // The clips' roots and divisions only where some lane slides (most vectors stick).
  const V s2 = dot3<D>(sx, sy, sz, sx, sy, sz);
  const auto slide_s = hn::Gt(s2, hn::Mul(s_max, s_max));
  if (!hn::AllFalse(d, slide_s)) {
    const V s_scale = hn::IfThenElse(slide_s, hn::Div(s_max, hn::Sqrt(hn::Max(s2, tiny))), one);
    sx = hn::Mul(sx, s_scale), sy = hn::Mul(sy, s_scale), sz = hn::Mul(sz, s_scale);
  }

  const V gamma_t = hn::Div(hn::Set(d, p.gamma_t),
                            hn::MulAdd(hn::Set(d, dt * p.gamma_t), hn::Load(d, b.mobility + k), one));
  const V kt = hn::Set(d, p.kt);
  V ftx = hn::NegMulSub(kt, sx, hn::Mul(gamma_t, vtx));  // -kt s - g_t' v_t
  V fty = hn::NegMulSub(kt, sy, hn::Mul(gamma_t, vty));
  V ftz = hn::NegMulSub(kt, sz, hn::Mul(gamma_t, vtz));
  const V ft2 = dot3<D>(ftx, fty, ftz, ftx, fty, ftz);
  const auto slide_f = hn::Gt(ft2, hn::Mul(friction, friction));
  if (!hn::AllFalse(d, slide_f)) {
    const V f_scale = hn::IfThenElse(slide_f, hn::Div(friction, hn::Sqrt(hn::Max(ft2, tiny))), one);
    ftx = hn::Mul(ftx, f_scale), fty = hn::Mul(fty, f_scale), ftz = hn::Mul(ftz, f_scale);
  }
  hn::Store(sx, d, b.sx + k), hn::Store(sy, d, b.sy + k), hn::Store(sz, d, b.sz + k);
  hn::Store(fn, d, b.fn + k);
  hn::Store(ftx, d, b.ftx + k), hn::Store(fty, d, b.fty + k), hn::Store(ftz, d, b.ftz + k);
}

// The law for every contact of the batch. Its last vector reads up to Lanes(d) - 1 slots past the
// last contact: a vector of zeros there first, whatever the slots held (a batch's slots start
// uninitialised, and a flush leaves the last batch's), so those lanes compute finite forces,
// raise no floating-point exception and send no clip down its branch.
template <bool kNormalForceGiven = false>
void contactLawOf(const ContactParams& p, double dt, double dt_history, ContactBatch& b) {
  const hn::ScalableTag<double> d;
  static_assert(hn::MaxLanes(decltype(d)()) <= kMaxLanes, "a batch array has room for a vector of kMaxLanes past its contacts");
  for (ContactBatch::Array<double>* in : {&b.nx, &b.ny, &b.nz, &b.overlap, &b.vx, &b.vy, &b.vz, &b.mobility, &b.sx,
                                          &b.sy, &b.sz})
    hn::StoreU(hn::Zero(d), d, in->slot + b.size);
  if constexpr (kNormalForceGiven) hn::StoreU(hn::Zero(d), d, b.fn.slot + b.size);
  for (std::size_t k = 0; k < b.size; k += hn::Lanes(d)) contactLawLanes<kNormalForceGiven>(d, p, dt, dt_history, b, k);
}

inline void contactLaw(const ContactParams& p, double dt, double dt_history, ContactBatch& b) {
  contactLawOf<false>(p, dt, dt_history, b);
}

// The rolling resistance for lanes [k, k + Lanes(d)) of the batch, after the law (it reads the
// normal force).
template <class D>
TRIAX_PHASE void rollingLawLanes(D d, const RollingConstants& law, const ContactBatch& b, RollingBatch& r,
                                std::size_t k) {
  using V = hn::Vec<D>;
  V ax = hn::Load(d, r.ax + k), ay = hn::Load(d, r.ay + k), az = hn::Load(d, r.az + k), mx, my, mz, limit;
  rollingTorque(d, law, hn::Load(d, b.nx + k), hn::Load(d, b.ny + k), hn::Load(d, b.nz + k),
                hn::Load(d, r.wx + k), hn::Load(d, r.wy + k), hn::Load(d, r.wz + k), hn::Load(d, r.radius + k),
                hn::Load(d, r.inv_inertia + k), hn::Load(d, b.fn + k), ax, ay, az, mx, my, mz, limit);
  hn::Store(ax, d, r.ax + k), hn::Store(ay, d, r.ay + k), hn::Store(az, d, r.az + k);
  hn::Store(mx, d, r.mx + k), hn::Store(my, d, r.my + k), hn::Store(mz, d, r.mz + k), hn::Store(limit, d, r.limit + k);
}

// The rolling resistance of every contact of the batch, after contactLaw (which left the normal
// force of the lanes past the last contact at zero): its inputs past the last contact zeroed first.
inline void rollingLaw(const ContactParams& p, double dt_history, const ContactBatch& b, RollingBatch& r) {
  const hn::ScalableTag<double> d;
  for (RollingBatch::Array<double>* in : {&r.wx, &r.wy, &r.wz, &r.radius, &r.inv_inertia, &r.ax, &r.ay, &r.az})
    hn::StoreU(hn::Zero(d), d, in->slot + b.size);
  const RollingConstants law(p, dt_history);
  for (std::size_t k = 0; k < b.size; k += hn::Lanes(d)) rollingLawLanes(d, law, b, r, k);
  if (p.rolling_damping > 0.0) capRollingTorques(r, b.size);
}

}  // namespace triax::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // TRIAX_CONTACT_LAW_INL_H_
