#pragma once
// The contact law of ContactLaw.hpp for eight contacts at a time, shared by the AVX-512 loops of
// grain-grain and grain-wall contacts. Include only from files compiled for AVX-512 and FMA.
// The square root of the overlap is the hardware's; the other square roots and the divisions come
// from the 14-bit hardware estimates refined by two Newton steps (relative error near 1e-16):
// results agree with evaluateContact to round-off.
#include <immintrin.h>

#include "triax/granular/ContactLaw.hpp"

namespace triax::detail::avx512 {

inline __m512d reciprocalSqrt(__m512d x) {
  const __m512d half = _mm512_set1_pd(0.5), three_halves = _mm512_set1_pd(1.5);
  __m512d y = _mm512_rsqrt14_pd(x);
  for (int k = 0; k < 2; ++k) {
    const __m512d hxy2 = _mm512_mul_pd(_mm512_mul_pd(half, x), _mm512_mul_pd(y, y));
    y = _mm512_mul_pd(y, _mm512_sub_pd(three_halves, hxy2));
  }
  return y;
}

inline __m512d reciprocal(__m512d x) {
  const __m512d two = _mm512_set1_pd(2.0);
  __m512d y = _mm512_rcp14_pd(x);
  for (int k = 0; k < 2; ++k) y = _mm512_mul_pd(y, _mm512_fnmadd_pd(x, y, two));
  return y;
}

inline __m512d dot3(__m512d ax, __m512d ay, __m512d az, __m512d bx, __m512d by, __m512d bz) {
  return _mm512_fmadd_pd(ax, bx, _mm512_fmadd_pd(ay, by, _mm512_mul_pd(az, bz)));
}

// The law's parameters broadcast once per loop.
struct LawConstants {
  __m512d kn, gn, kt, gt, mu, inv_kt, dt_gt, dth;
  LawConstants(const ContactParams& law, double dt, double dt_history)
      : kn(_mm512_set1_pd(law.kn)), gn(_mm512_set1_pd(law.gamma_n)), kt(_mm512_set1_pd(law.kt)),
        gt(_mm512_set1_pd(law.gamma_t)), mu(_mm512_set1_pd(law.mu)), inv_kt(_mm512_set1_pd(1.0 / law.kt)),
        dt_gt(_mm512_set1_pd(dt * law.gamma_t)), dth(_mm512_set1_pd(dt_history)) {}
};

// One contact per lane: unit normal n, overlap d, normal relative velocity vn, tangential
// relative velocity vt, mobility M of the implicit dashpot.
struct LawInput {
  __m512d nx, ny, nz, overlap, vn, vtx, vty, vtz, mobility;
};
struct LawOutput {
  __m512d fn;             // normal force [N]
  __m512d ftx, fty, ftz;  // tangential force [N]
};

// evaluateContact in every lane; (sx, sy, sz) is the tangential displacement, advanced in place.
inline LawOutput contactLaw(const LawConstants& k, const LawInput& in, __m512d& sx, __m512d& sy, __m512d& sz) {
  const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd(), tiny = _mm512_set1_pd(1e-300);
  const __m512d safe_overlap = _mm512_max_pd(in.overlap, tiny);
  // The hardware root: its latency hides behind the other vectors in flight, where an estimate
  // with Newton steps adds operations to the chain.
  const __m512d root_d = _mm512_sqrt_pd(safe_overlap);
  const __m512d fn = _mm512_max_pd(zero, _mm512_mul_pd(root_d, _mm512_fmsub_pd(k.kn, in.overlap, _mm512_mul_pd(k.gn, in.vn))));
  const __m512d sn = dot3(sx, sy, sz, in.nx, in.ny, in.nz);
  sx = _mm512_fmadd_pd(k.dth, in.vtx, _mm512_fnmadd_pd(sn, in.nx, sx));
  sy = _mm512_fmadd_pd(k.dth, in.vty, _mm512_fnmadd_pd(sn, in.ny, sy));
  sz = _mm512_fmadd_pd(k.dth, in.vtz, _mm512_fnmadd_pd(sn, in.nz, sz));
  const __m512d friction = _mm512_mul_pd(k.mu, fn);
  const __m512d s_max = _mm512_mul_pd(friction, k.inv_kt);
  const __m512d s2 = dot3(sx, sy, sz, sx, sy, sz);
  const __mmask8 clip_s = _mm512_cmp_pd_mask(s2, _mm512_mul_pd(s_max, s_max), _CMP_GT_OQ);
  const __m512d fs = _mm512_mask_mov_pd(one, clip_s, _mm512_mul_pd(s_max, reciprocalSqrt(_mm512_max_pd(s2, tiny))));
  sx = _mm512_mul_pd(sx, fs);
  sy = _mm512_mul_pd(sy, fs);
  sz = _mm512_mul_pd(sz, fs);
  const __m512d minus_g_eff = _mm512_sub_pd(zero, _mm512_mul_pd(k.gt, reciprocal(_mm512_fmadd_pd(k.dt_gt, in.mobility, one))));
  __m512d ftx = _mm512_fnmadd_pd(k.kt, sx, _mm512_mul_pd(minus_g_eff, in.vtx));
  __m512d fty = _mm512_fnmadd_pd(k.kt, sy, _mm512_mul_pd(minus_g_eff, in.vty));
  __m512d ftz = _mm512_fnmadd_pd(k.kt, sz, _mm512_mul_pd(minus_g_eff, in.vtz));
  const __m512d ft2 = dot3(ftx, fty, ftz, ftx, fty, ftz);
  const __mmask8 clip_f = _mm512_cmp_pd_mask(ft2, _mm512_mul_pd(friction, friction), _CMP_GT_OQ);
  const __m512d ff = _mm512_mask_mov_pd(one, clip_f, _mm512_mul_pd(friction, reciprocalSqrt(_mm512_max_pd(ft2, tiny))));
  return {fn, _mm512_mul_pd(ftx, ff), _mm512_mul_pd(fty, ff), _mm512_mul_pd(ftz, ff)};
}

}  // namespace triax::detail::avx512
