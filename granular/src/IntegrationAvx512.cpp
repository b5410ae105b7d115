// The integration sweep eight bodies at a time (compiled with AVX-512 flags and
// -ffp-contract=off: each lane does exactly the operations of integrateBody, in its order).
#include "triax/granular/detail/Integration.hpp"

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// GCC 12 warns inside its own intrinsics (they start from an undefined vector).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>

#include <algorithm>

#include "triax/granular/Integrator.hpp"

namespace triax::detail {
namespace {

struct V3 {
  __m512d x, y, z;
};

// Eight consecutive Vec3 (24 doubles) into three vectors, and back.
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

inline void storeVec3(Vec3* p, const V3& v) {
  double* d = &p->x;
  // Output element e of vector k holds component e % 3 of body e / 3 (e counted over all 24).
  const __m512d a = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(v.x, _mm512_setr_epi64(0, 8, 0, 1, 9, 0, 2, 10), v.y),
                                               0x24, _mm512_setr_epi64(0, 0, 0, 0, 0, 1, 0, 0), v.z);
  const __m512d b = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(v.x, _mm512_setr_epi64(0, 3, 11, 0, 4, 12, 0, 5), v.y),
                                               0x49, _mm512_setr_epi64(2, 0, 0, 3, 0, 0, 4, 0), v.z);
  const __m512d c = _mm512_mask_permutexvar_pd(_mm512_permutex2var_pd(v.x, _mm512_setr_epi64(13, 0, 6, 14, 0, 7, 15, 0), v.y),
                                               0x92, _mm512_setr_epi64(0, 5, 0, 0, 6, 0, 0, 7), v.z);
  _mm512_storeu_pd(d, a);
  _mm512_storeu_pd(d + 8, b);
  _mm512_storeu_pd(d + 16, c);
}

struct V4 {
  __m512d a, b, c, d;
};

// Fields `offset`..`offset`+3 of eight consecutive records of `stride` doubles.
inline V4 loadFields4(const double* p, std::size_t stride, std::size_t offset) {
  auto pairOf = [&](int l) {
    return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(p + l * stride + offset)),
                              _mm256_loadu_pd(p + (l + 1) * stride + offset), 1);
  };
  const __m512d z0 = pairOf(0), z1 = pairOf(2), z2 = pairOf(4), z3 = pairOf(6);
  const __m512i ab = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13), cd = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);
  const __m512d p0 = _mm512_permutex2var_pd(z0, ab, z1), q0 = _mm512_permutex2var_pd(z2, ab, z3);
  const __m512d r0 = _mm512_permutex2var_pd(z0, cd, z1), t0 = _mm512_permutex2var_pd(z2, cd, z3);
  return {_mm512_shuffle_f64x2(p0, q0, 0x44), _mm512_shuffle_f64x2(p0, q0, 0xee), _mm512_shuffle_f64x2(r0, t0, 0x44),
          _mm512_shuffle_f64x2(r0, t0, 0xee)};
}

// Eight quaternions (32 consecutive doubles) from four vectors w, x, y, z.
inline void storeQuaternions(double* p, const V4& q) {
  const __m512i pair = _mm512_setr_epi64(0, 8, 0, 0, 1, 9, 0, 0);
  for (int k = 0; k < 4; ++k) {
    const __m512i lo = _mm512_add_epi64(pair, _mm512_set1_epi64(2 * k));
    const __m512d wx = _mm512_permutex2var_pd(q.a, lo, q.b), yz = _mm512_permutex2var_pd(q.c, lo, q.d);
    _mm512_storeu_pd(p + 8 * k, _mm512_permutex2var_pd(wx, _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), yz));
  }
}

}  // namespace

IntegrationSweep integrateAvx512(BodyStore& b, std::size_t begin, std::size_t end, double dt, const Vec3& gravity,
                                 const Vec3* built_at, const WallScreen& walls, std::uint16_t* near) {
  IntegrationSweep out;
  const CylinderWall* cyl = walls.cylinder;
  const __m512d vdt = _mm512_set1_pd(dt), h = _mm512_set1_pd(0.5 * dt);
  const __m512d gx = _mm512_set1_pd(gravity.x), gy = _mm512_set1_pd(gravity.y), gz = _mm512_set1_pd(gravity.z);
  const __m512d three_halves = _mm512_set1_pd(1.5), half = _mm512_set1_pd(0.5), huge = _mm512_set1_pd(1e300);
  __m512d moved2 = _mm512_setzero_pd();
  std::size_t i = begin;
  for (; i + 8 <= end; i += 8) {
    const V4 f = loadFields4(&b.wrench[i].force.x, 8, 0);  // fx, fy, fz, tx
    const V4 t = loadFields4(&b.wrench[i].force.x, 8, 4);  // ty, tz, contacts, -
    const __m512d m = _mm512_loadu_pd(&b.mass[i]);
    const __m512d am = _mm512_mul_pd(vdt, _mm512_loadu_pd(&b.inv_mass[i]));
    const __m512d ai = _mm512_mul_pd(vdt, _mm512_loadu_pd(&b.inv_inertia[i]));
    V3 v = loadVec3(&b.velocity[i]);
    v.x = _mm512_add_pd(v.x, _mm512_mul_pd(am, _mm512_add_pd(f.a, _mm512_mul_pd(gx, m))));
    v.y = _mm512_add_pd(v.y, _mm512_mul_pd(am, _mm512_add_pd(f.b, _mm512_mul_pd(gy, m))));
    v.z = _mm512_add_pd(v.z, _mm512_mul_pd(am, _mm512_add_pd(f.c, _mm512_mul_pd(gz, m))));
    storeVec3(&b.velocity[i], v);
    V3 w = loadVec3(&b.angular_velocity[i]);
    w.x = _mm512_add_pd(w.x, _mm512_mul_pd(ai, f.d));
    w.y = _mm512_add_pd(w.y, _mm512_mul_pd(ai, t.a));
    w.z = _mm512_add_pd(w.z, _mm512_mul_pd(ai, t.b));
    storeVec3(&b.angular_velocity[i], w);
    V3 x = loadVec3(&b.position[i]);
    x.x = _mm512_add_pd(x.x, _mm512_mul_pd(vdt, v.x));
    x.y = _mm512_add_pd(x.y, _mm512_mul_pd(vdt, v.y));
    x.z = _mm512_add_pd(x.z, _mm512_mul_pd(vdt, v.z));
    storeVec3(&b.position[i], x);

    // Orientation (advanceOrientation), for the bodies that rotate.
    double* qp = &b.orientation[i].w;
    const V4 q = loadFields4(qp, 4, 0);  // w, x, y, z
    auto dot3 = [](__m512d a0, __m512d a1, __m512d a2, __m512d b0, __m512d b1, __m512d b2) {
      return _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(a0, b0), _mm512_mul_pd(a1, b1)), _mm512_mul_pd(a2, b2));
    };
    auto cross1 = [](__m512d s, __m512d a0, __m512d b0, __m512d c0, __m512d d0, __m512d e0) {  // s a0 + b0 c0 - d0 e0
      return _mm512_sub_pd(_mm512_add_pd(_mm512_mul_pd(s, a0), _mm512_mul_pd(b0, c0)), _mm512_mul_pd(d0, e0));
    };
    V4 r{_mm512_sub_pd(q.a, _mm512_mul_pd(h, dot3(w.x, w.y, w.z, q.b, q.c, q.d))),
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
    storeQuaternions(qp, r);

    const V3 o = loadVec3(&built_at[i]);
    const __m512d dx = _mm512_sub_pd(x.x, o.x), dy = _mm512_sub_pd(x.y, o.y), dz = _mm512_sub_pd(x.z, o.z);
    const __m512d d2 = dot3(dx, dy, dz, dx, dy, dz);
    const __mmask8 finite = _mm512_cmp_pd_mask(d2, huge, _CMP_LT_OQ);
    if (finite != 0xff && out.first_bad == SIZE_MAX) out.first_bad = i + static_cast<std::size_t>(__builtin_ctz(~finite & 0xffu));
    moved2 = _mm512_mask_max_pd(moved2, finite, moved2, d2);

    // Which walls each body may touch (screenWalls for eight bodies).
    const __m512d radius = _mm512_loadu_pd(&b.radius[i]);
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
    _mm_storeu_si128(reinterpret_cast<__m128i*>(&near[i]), _mm512_cvtepi64_epi16(bits));
  }
  out.moved2 = _mm512_reduce_max_pd(moved2);
  if (i < end) {
    const IntegrationSweep rest = integratePortable(b, i, end, dt, gravity, built_at, walls, near);
    out.moved2 = std::max(out.moved2, rest.moved2);
    if (out.first_bad == SIZE_MAX) out.first_bad = rest.first_bad;
  }
  return out;
}

}  // namespace triax::detail

#else

namespace triax::detail {
IntegrationSweep integrateAvx512(BodyStore& b, std::size_t begin, std::size_t end, double dt, const Vec3& gravity,
                                 const Vec3* built_at, const WallScreen& walls, std::uint16_t* near) {
  return integratePortable(b, begin, end, dt, gravity, built_at, walls, near);
}
}  // namespace triax::detail

#endif
