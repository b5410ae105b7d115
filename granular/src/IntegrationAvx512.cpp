// The integration sweep eight bodies at a time (compiled with AVX-512 flags and
// -ffp-contract=off: each lane does exactly the operations of integrateBody, in its order).
#include "triax/granular/detail/Integration.hpp"

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// GCC 12 warns inside its own intrinsics (they start from an undefined vector).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>

#include <algorithm>

#include "Avx512Registers.hpp"
#include "triax/granular/Integrator.hpp"

namespace triax::detail {
namespace {

using avx512::load4;
using avx512::Quad;
using avx512::V3;
using avx512::store4;
using avx512::transpose8x8;

// Eight consecutive Vec3 (24 doubles) into three vectors.
inline V3 loadVec3(const Vec3* p) {
  const double* d = &p->x;
  const __m512d a = _mm512_loadu_pd(d), b = _mm512_loadu_pd(d + 8), c = _mm512_loadu_pd(d + 16);
  const __m512d x = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(a, _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), b),
                                               0xC0, _mm512_setr_epi64(0, 0, 0, 0, 0, 0, 2, 5), c);
  const __m512d y = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(a, _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), b),
                                               0xE0, _mm512_setr_epi64(0, 0, 0, 0, 0, 0, 3, 6), c);
  const __m512d z = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(a, _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), b),
                                               0xE0, _mm512_setr_epi64(0, 0, 0, 0, 0, 1, 4, 7), c);
  return {x, y, z};
}

// Eight consecutive records of `stride` doubles, fields offset..offset+3, as four vectors.
inline Quad loadFields4(const double* p, std::size_t stride, std::size_t offset, std::size_t first) {
  alignas(32) std::uint32_t idx[8];
  for (int l = 0; l < 8; ++l) idx[l] = static_cast<std::uint32_t>(first + static_cast<std::size_t>(l));
  return load4(p, stride, offset, idx);
}

}  // namespace

IntegrationSweep integrateAvx512(BodyStore& b, std::size_t begin, std::size_t end, const SweepContext& ctx) {
  if (!ctx.move) return integratePortable(b, begin, end, ctx);
  IntegrationSweep out;
  const double dt = ctx.dt;
  const Vec3& gravity = ctx.gravity;
  const Vec3* listed_at = ctx.listed_at;
  const WallScreen& walls = ctx.walls;
  const CylinderWall* cyl = walls.cylinder;
  const bool damped = ctx.scheme != TangentialDamping::Explicit;
  const bool by_count = ctx.scheme == TangentialDamping::ImplicitNetwork;
  const __m512d vdt = _mm512_set1_pd(dt), h = _mm512_set1_pd(0.5 * dt);
  const __m512d gx = _mm512_set1_pd(gravity.x), gy = _mm512_set1_pd(gravity.y), gz = _mm512_set1_pd(gravity.z);
  const bool weightless = gravity == Vec3{};  // advanceMotion: no mass term, no mass stream
  const __m512d three_halves = _mm512_set1_pd(1.5), half = _mm512_set1_pd(0.5), huge = _mm512_set1_pd(kBlownUpDisplacement2);
  __m512d moved2 = _mm512_setzero_pd(), speed2 = _mm512_setzero_pd();
  const __m512d unchecked_speed2 = _mm512_set1_pd(ctx.unchecked_speed2);
  std::size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    const Quad f = loadFields4(&b.wrench[0].force.x, 8, 0, i);  // fx, fy, fz, tx
    const Quad t = loadFields4(&b.wrench[0].force.x, 8, 4, i);  // ty, tz, contacts, -
    const __m512d inv_m = _mm512_loadu_pd(&b.inv_mass[i]);
    const Quad spin = loadFields4(&ctx.spin[0].wx, 4, 0, i);  // wx, wy, wz, inverse inertia
    const __m512d inv_i = spin.d;
    // The bodies' position, radius and velocity from their kinematic records, spin from the spin records.
    __m512d kin[8];
    for (int l = 0; l < 8; ++l) kin[l] = _mm512_load_pd(&ctx.kin[i + static_cast<std::size_t>(l)].x);
    transpose8x8(kin);
    const __m512d radius = kin[3];
    const __m512d am = _mm512_mul_pd(vdt, inv_m);
    const __m512d ai = _mm512_mul_pd(vdt, inv_i);
    // dampingMobility: (1/m + r^2 / I), times the contact count (at least 1) for the network scheme.
    __m512d mobility = _mm512_setzero_pd();
    if (damped) {
      mobility = _mm512_add_pd(inv_m, _mm512_mul_pd(_mm512_mul_pd(radius, radius), inv_i));
      if (by_count) mobility = _mm512_mul_pd(mobility, _mm512_max_pd(t.c, _mm512_set1_pd(1.0)));
    }
    for (int l = 0; l < 8; ++l) _mm512_store_pd(&b.wrench[i + static_cast<std::size_t>(l)].force.x, _mm512_setzero_pd());
    V3 v{kin[4], kin[5], kin[6]};
    if (weightless) {
      v.x = _mm512_add_pd(v.x, _mm512_mul_pd(am, f.a));
      v.y = _mm512_add_pd(v.y, _mm512_mul_pd(am, f.b));
      v.z = _mm512_add_pd(v.z, _mm512_mul_pd(am, f.c));
    } else {
      const __m512d m = _mm512_loadu_pd(&b.mass[i]);
      v.x = _mm512_add_pd(v.x, _mm512_mul_pd(am, _mm512_add_pd(f.a, _mm512_mul_pd(gx, m))));
      v.y = _mm512_add_pd(v.y, _mm512_mul_pd(am, _mm512_add_pd(f.b, _mm512_mul_pd(gy, m))));
      v.z = _mm512_add_pd(v.z, _mm512_mul_pd(am, _mm512_add_pd(f.c, _mm512_mul_pd(gz, m))));
    }
    V3 w{spin.a, spin.b, spin.c};
    w.x = _mm512_add_pd(w.x, _mm512_mul_pd(ai, f.d));
    w.y = _mm512_add_pd(w.y, _mm512_mul_pd(ai, t.a));
    w.z = _mm512_add_pd(w.z, _mm512_mul_pd(ai, t.b));
    V3 x{kin[0], kin[1], kin[2]};
    x.x = _mm512_add_pd(x.x, _mm512_mul_pd(vdt, v.x));
    x.y = _mm512_add_pd(x.y, _mm512_mul_pd(vdt, v.y));
    x.z = _mm512_add_pd(x.z, _mm512_mul_pd(vdt, v.z));

    // Orientation (advanceOrientation), for the bodies that rotate.
    OrientationArrays& orient = *ctx.orientation;
    const Quad q{_mm512_loadu_pd(&orient.w[i]), _mm512_loadu_pd(&orient.x[i]), _mm512_loadu_pd(&orient.y[i]),
                 _mm512_loadu_pd(&orient.z[i])};
    auto dot3 = [](__m512d a0, __m512d a1, __m512d a2, __m512d b0, __m512d b1, __m512d b2) {
      return _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(a0, b0), _mm512_mul_pd(a1, b1)), _mm512_mul_pd(a2, b2));
    };
    auto cross1 = [](__m512d s, __m512d a0, __m512d b0, __m512d c0, __m512d d0, __m512d e0) {  // s a0 + b0 c0 - d0 e0
      return _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(s, a0), _mm512_mul_pd(b0, c0)), _mm512_mul_pd(d0, e0));
    };
    Quad r{_mm512_sub_pd(q.a, _mm512_mul_pd(h, dot3(w.x, w.y, w.z, q.b, q.c, q.d))),
         _mm512_add_pd(q.b, _mm512_mul_pd(h, cross1(w.x, q.a, w.y, q.d, w.z, q.c))),
         _mm512_add_pd(q.c, _mm512_mul_pd(h, cross1(w.y, q.a, w.z, q.b, w.x, q.d))),
         _mm512_add_pd(q.d, _mm512_mul_pd(h, cross1(w.z, q.a, w.x, q.c, w.y, q.b)))};
    const __m512d n2 = _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(r.a, r.a), _mm512_mul_pd(r.b, r.b)),
                                                   _mm512_mul_pd(r.c, r.c)),
                                     _mm512_mul_pd(r.d, r.d));
    const __m512d inv = _mm512_sub_pd(three_halves, _mm512_mul_pd(half, n2));
    const __mmask8 rotates = _mm512_test_epi64_mask(
        _mm512_cvtepu8_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(&b.rotates[i]))),
        _mm512_set1_epi64(0xff));
    r = {_mm512_mask_mul_pd(q.a, rotates, r.a, inv), _mm512_mask_mul_pd(q.b, rotates, r.b, inv),
         _mm512_mask_mul_pd(q.c, rotates, r.c, inv), _mm512_mask_mul_pd(q.d, rotates, r.d, inv)};
    _mm512_storeu_pd(&orient.w[i], r.a), _mm512_storeu_pd(&orient.x[i], r.b);
    _mm512_storeu_pd(&orient.y[i], r.c), _mm512_storeu_pd(&orient.z[i], r.d);

    // The displacement since the list was made, unless all eight are slow enough (then listed_at
    // is not read: the sweep waits on memory). A non-finite speed compares false: checked.
    const __m512d v2 = dot3(v.x, v.y, v.z, v.x, v.y, v.z);
    speed2 = _mm512_max_pd(speed2, v2);
    if (_mm512_cmp_pd_mask(v2, unchecked_speed2, _CMP_LE_OQ) != 0xff) {
      const V3 o = loadVec3(&listed_at[i]);
      const __m512d dx = _mm512_sub_pd(x.x, o.x), dy = _mm512_sub_pd(x.y, o.y), dz = _mm512_sub_pd(x.z, o.z);
      const __m512d d2 = dot3(dx, dy, dz, dx, dy, dz);
      const __mmask8 finite = _mm512_cmp_pd_mask(d2, huge, _CMP_LT_OQ);
      if (finite != 0xff && out.first_bad == SIZE_MAX)
        out.first_bad = i + static_cast<std::size_t>(__builtin_ctz(~finite & 0xffu));
      moved2 = _mm512_mask_max_pd(moved2, finite, moved2, d2);
    }

    // Which walls each body may touch (screenWalls for eight bodies).
    __m512i bits = _mm512_setzero_si512();
    for (std::size_t k = 0; k < walls.plane_count; ++k) {
      const PlaneWall& p = walls.planes[k];
      const __m512d dist = dot3(_mm512_sub_pd(x.x, _mm512_set1_pd(p.point.x)), _mm512_sub_pd(x.y, _mm512_set1_pd(p.point.y)),
                                _mm512_sub_pd(x.z, _mm512_set1_pd(p.point.z)), _mm512_set1_pd(p.normal.x),
                                _mm512_set1_pd(p.normal.y), _mm512_set1_pd(p.normal.z));
      bits = _mm512_mask_or_epi64(bits, _mm512_cmp_pd_mask(dist, radius, _CMP_LT_OQ), bits,
                                  _mm512_set1_epi64(std::int64_t{1} << k));
    }
    if (cyl) {
      const __m512d rx = _mm512_sub_pd(x.x, _mm512_set1_pd(cyl->center.x));
      const __m512d ry = _mm512_sub_pd(x.y, _mm512_set1_pd(cyl->center.y));
      const __m512d rz = _mm512_sub_pd(x.z, _mm512_set1_pd(cyl->center.z));
      const __m512d ax = _mm512_set1_pd(cyl->axis.x), ay = _mm512_set1_pd(cyl->axis.y), az = _mm512_set1_pd(cyl->axis.z);
      const __m512d along = dot3(rx, ry, rz, ax, ay, az);
      const __m512d px = _mm512_sub_pd(rx, _mm512_mul_pd(along, ax)), py = _mm512_sub_pd(ry, _mm512_mul_pd(along, ay)),
                    pz = _mm512_sub_pd(rz, _mm512_mul_pd(along, az));
      const __m512d inner = _mm512_sub_pd(_mm512_set1_pd(cyl->radius), radius);
      const __mmask8 out_of_reach = _mm512_cmp_pd_mask(inner, _mm512_setzero_pd(), _CMP_LE_OQ) |
                                    _mm512_cmp_pd_mask(dot3(px, py, pz, px, py, pz), _mm512_mul_pd(inner, inner), _CMP_GT_OQ);
      bits = _mm512_mask_or_epi64(bits, out_of_reach, bits, _mm512_set1_epi64(kCylinderBit));
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(&ctx.near[i]), _mm512_cvtepi64_epi16(bits));

    // The records of the contact loop.
    __m512d rec[8] = {x.x, x.y, x.z, radius, v.x, v.y, v.z, mobility};
    transpose8x8(rec);
    for (int l = 0; l < 8; ++l) _mm512_store_pd(&ctx.kin[i + static_cast<std::size_t>(l)].x, rec[l]);
    store4(&ctx.spin[i].wx, {w.x, w.y, w.z, inv_i});
  }
  out.moved2 = _mm512_reduce_max_pd(moved2);
  out.speed2 = _mm512_reduce_max_pd(speed2);
  if (i < end) {
    const IntegrationSweep rest = integratePortable(b, i, end, ctx);
    out.moved2 = std::max(out.moved2, rest.moved2);
    out.speed2 = std::max(out.speed2, rest.speed2);
    if (out.first_bad == SIZE_MAX) out.first_bad = rest.first_bad;
  }
  return out;
}

}  // namespace triax::detail

#else

namespace triax::detail {
IntegrationSweep integrateAvx512(BodyStore& b, std::size_t begin, std::size_t end, const SweepContext& c) {
  return integratePortable(b, begin, end, c);
}
}  // namespace triax::detail

#endif
