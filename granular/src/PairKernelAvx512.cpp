// The contact loop 8 pairs at a time with AVX-512 (compiled with -mavx512f/dq/vl and -mfma;
// called only where the CPU has them). Same law as ContactLaw.hpp, same entry order as the
// portable loop; square roots and divisions come from the 14-bit hardware estimates refined
// by two Newton steps (relative error near 1e-16), so results agree with the portable loop to
// round-off, not bit for bit.
#include "triax/granular/detail/PairKernels.hpp"

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// GCC 12 warns inside its own unpack intrinsics (they start from an undefined vector).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <cstdlib>

#include "Avx512Registers.hpp"

namespace triax::detail {
namespace {

using avx512::load4;
using avx512::Quad;
using avx512::transpose8x8;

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

}  // namespace

bool avx512Available() {
  // TRIAX_NO_AVX512 set: behave as on a CPU without it (to test the portable paths anywhere).
  static const bool available = std::getenv("TRIAX_NO_AVX512") == nullptr && __builtin_cpu_supports("avx512f") &&
                                __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
  return available;
}

void pairForcesAvx512(const PairContext& c, const PairRange& r) {
  const __m512d kn = _mm512_set1_pd(c.law.kn), gn = _mm512_set1_pd(c.law.gamma_n);
  const __m512d kt = _mm512_set1_pd(c.law.kt), gt = _mm512_set1_pd(c.law.gamma_t);
  const __m512d mu = _mm512_set1_pd(c.law.mu), inv_kt = _mm512_set1_pd(1.0 / c.law.kt);
  const __m512d dt_gt = _mm512_set1_pd(c.dt * c.law.gamma_t), dth = _mm512_set1_pd(c.dt_history);
  const __m512d one = _mm512_set1_pd(1.0), half = _mm512_set1_pd(0.5), zero = _mm512_setzero_pd();
  const __m512d tiny = _mm512_set1_pd(1e-300);
  const __m256i dummy = _mm256_set1_epi32(static_cast<int>(c.dummy));
  const double* kin = &c.kin[0].x;
  const double* spin = &c.spin[0].wx;

  // Two passes over blocks of eight vectors: the geometry of all of them first, then the law and
  // the wrenches. Shorter dependent chains let the core overlap vectors (8 % faster than one pass).
  constexpr int kChunks = 8;
  struct Geometry {
    __m512d nx, ny, nz, overlap, lever_i, lever_j, vtx, vty, vtz, vn, mobility;
    alignas(32) std::uint32_t ii[8], jj[8];
    __mmask8 valid, touch;
  };
  alignas(64) Geometry g[kChunks];

  for (std::size_t block = r.begin; block < r.end; block += 8 * kChunks) {
    int chunks = 0;
    // Pass 1: geometry and relative velocities of up to kChunks vectors of pairs; prefetch the
    // partners of the next block (their records are often not in L1/L2 yet).
    for (std::size_t e = block; e < r.end && e < block + 8 * kChunks; e += 8) {
      Geometry& q = g[chunks++];
      const std::size_t left = r.end - e;
      q.valid = left >= 8 ? __mmask8(0xff) : __mmask8((1u << left) - 1);
      _mm256_store_si256(reinterpret_cast<__m256i*>(q.ii), _mm256_mask_loadu_epi32(dummy, q.valid, r.owner + e));
      _mm256_store_si256(reinterpret_cast<__m256i*>(q.jj), _mm256_mask_loadu_epi32(dummy, q.valid, r.partner + e));
      if (e + 8 * kChunks + 8 <= r.end)
        for (int l = 0; l < 8; ++l) {
          const std::uint32_t p = r.partner[e + 8 * kChunks + l];
          _mm_prefetch(reinterpret_cast<const char*>(&c.kin[p]), _MM_HINT_T0);
          _mm_prefetch(reinterpret_cast<const char*>(&c.spin[p]), _MM_HINT_T0);
          _mm_prefetch(reinterpret_cast<const char*>(&c.wrench[p]), _MM_HINT_T0);
        }
      const Quad pi = load4(kin, 8, 0, q.ii), pj = load4(kin, 8, 0, q.jj);
      const __m512d dx = _mm512_sub_pd(pi.a, pj.a), dy = _mm512_sub_pd(pi.b, pj.b), dz = _mm512_sub_pd(pi.c, pj.c);
      const __m512d d2 = dot3(dx, dy, dz, dx, dy, dz);
      const __m512d reach = _mm512_add_pd(pi.d, pj.d);
      q.touch = _mm512_mask_cmp_pd_mask(q.valid, d2, _mm512_mul_pd(reach, reach), _CMP_LT_OQ);
      const Quad vi = load4(kin, 8, 4, q.ii), vj = load4(kin, 8, 4, q.jj);
      const Quad wi = load4(spin, 4, 0, q.ii), wj = load4(spin, 4, 0, q.jj);
      const __m512d inv_dist = reciprocalSqrt(_mm512_max_pd(d2, tiny));
      const __m512d nx = _mm512_mul_pd(dx, inv_dist), ny = _mm512_mul_pd(dy, inv_dist), nz = _mm512_mul_pd(dz, inv_dist);
      const __m512d overlap = _mm512_sub_pd(reach, _mm512_mul_pd(d2, inv_dist));
      const __m512d lever_i = _mm512_fnmadd_pd(half, overlap, pi.d);
      const __m512d lever_j = _mm512_fnmadd_pd(half, overlap, pj.d);
      const __m512d cix = _mm512_fmsub_pd(wi.b, nz, _mm512_mul_pd(wi.c, ny));
      const __m512d ciy = _mm512_fmsub_pd(wi.c, nx, _mm512_mul_pd(wi.a, nz));
      const __m512d ciz = _mm512_fmsub_pd(wi.a, ny, _mm512_mul_pd(wi.b, nx));
      const __m512d cjx = _mm512_fmsub_pd(wj.b, nz, _mm512_mul_pd(wj.c, ny));
      const __m512d cjy = _mm512_fmsub_pd(wj.c, nx, _mm512_mul_pd(wj.a, nz));
      const __m512d cjz = _mm512_fmsub_pd(wj.a, ny, _mm512_mul_pd(wj.b, nx));
      const __m512d vx = _mm512_sub_pd(_mm512_fnmadd_pd(lever_i, cix, vi.a), _mm512_fmadd_pd(lever_j, cjx, vj.a));
      const __m512d vy = _mm512_sub_pd(_mm512_fnmadd_pd(lever_i, ciy, vi.b), _mm512_fmadd_pd(lever_j, cjy, vj.b));
      const __m512d vz = _mm512_sub_pd(_mm512_fnmadd_pd(lever_i, ciz, vi.c), _mm512_fmadd_pd(lever_j, cjz, vj.c));
      const __m512d vn = dot3(vx, vy, vz, nx, ny, nz);
      q.nx = nx; q.ny = ny; q.nz = nz; q.overlap = overlap; q.lever_i = lever_i; q.lever_j = lever_j; q.vn = vn;
      q.vtx = _mm512_fnmadd_pd(vn, nx, vx); q.vty = _mm512_fnmadd_pd(vn, ny, vy); q.vtz = _mm512_fnmadd_pd(vn, nz, vz);
      q.mobility = _mm512_add_pd(vi.d, vj.d);
    }
    // Pass 2: the law and the wrenches.
    for (int k = 0; k < chunks; ++k) {
      const Geometry& q = g[k];
      const std::size_t e = block + 8 * static_cast<std::size_t>(k);
      const __mmask8 valid = q.valid, touch = q.touch;
      if (!touch) {
        _mm512_mask_storeu_pd(r.sx + e, valid, zero);
        _mm512_mask_storeu_pd(r.sy + e, valid, zero);
        _mm512_mask_storeu_pd(r.sz + e, valid, zero);
        continue;
      }
      const __m512d nx = q.nx, ny = q.ny, nz = q.nz, overlap = q.overlap, vn = q.vn;
      const __m512d vtx = q.vtx, vty = q.vty, vtz = q.vtz;
      const __m512d safe_overlap = _mm512_max_pd(overlap, tiny);
      const __m512d root_d = _mm512_mul_pd(safe_overlap, reciprocalSqrt(safe_overlap));
      const __m512d fn = _mm512_max_pd(zero, _mm512_mul_pd(root_d, _mm512_fmsub_pd(kn, overlap, _mm512_mul_pd(gn, vn))));
      __m512d sx = _mm512_maskz_loadu_pd(valid, r.sx + e), sy = _mm512_maskz_loadu_pd(valid, r.sy + e),
              sz = _mm512_maskz_loadu_pd(valid, r.sz + e);
      const __m512d sn = dot3(sx, sy, sz, nx, ny, nz);
      sx = _mm512_fmadd_pd(dth, vtx, _mm512_fnmadd_pd(sn, nx, sx));
      sy = _mm512_fmadd_pd(dth, vty, _mm512_fnmadd_pd(sn, ny, sy));
      sz = _mm512_fmadd_pd(dth, vtz, _mm512_fnmadd_pd(sn, nz, sz));
      const __m512d friction = _mm512_mul_pd(mu, fn);
      const __m512d s_max = _mm512_mul_pd(friction, inv_kt);
      const __m512d s2 = dot3(sx, sy, sz, sx, sy, sz);
      const __mmask8 clip_s = _mm512_cmp_pd_mask(s2, _mm512_mul_pd(s_max, s_max), _CMP_GT_OQ);
      const __m512d fs = _mm512_mask_mov_pd(one, clip_s, _mm512_mul_pd(s_max, reciprocalSqrt(_mm512_max_pd(s2, tiny))));
      sx = _mm512_mul_pd(sx, fs); sy = _mm512_mul_pd(sy, fs); sz = _mm512_mul_pd(sz, fs);
      const __m512d g_eff = _mm512_mul_pd(gt, reciprocal(_mm512_fmadd_pd(dt_gt, q.mobility, one)));
      __m512d ftx = _mm512_fnmadd_pd(kt, sx, _mm512_mul_pd(_mm512_sub_pd(zero, g_eff), vtx));
      __m512d fty = _mm512_fnmadd_pd(kt, sy, _mm512_mul_pd(_mm512_sub_pd(zero, g_eff), vty));
      __m512d ftz = _mm512_fnmadd_pd(kt, sz, _mm512_mul_pd(_mm512_sub_pd(zero, g_eff), vtz));
      const __m512d ft2 = dot3(ftx, fty, ftz, ftx, fty, ftz);
      const __mmask8 clip_f = _mm512_cmp_pd_mask(ft2, _mm512_mul_pd(friction, friction), _CMP_GT_OQ);
      const __m512d ff = _mm512_mask_mov_pd(one, clip_f, _mm512_mul_pd(friction, reciprocalSqrt(_mm512_max_pd(ft2, tiny))));
      ftx = _mm512_mul_pd(ftx, ff); fty = _mm512_mul_pd(fty, ff); ftz = _mm512_mul_pd(ftz, ff);
      _mm512_mask_storeu_pd(r.sx + e, valid, _mm512_maskz_mov_pd(touch, sx));
      _mm512_mask_storeu_pd(r.sy + e, valid, _mm512_maskz_mov_pd(touch, sy));
      _mm512_mask_storeu_pd(r.sz + e, valid, _mm512_maskz_mov_pd(touch, sz));
      const __m512d fx = _mm512_maskz_mov_pd(touch, _mm512_fmadd_pd(fn, nx, ftx));
      const __m512d fy = _mm512_maskz_mov_pd(touch, _mm512_fmadd_pd(fn, ny, fty));
      const __m512d fz = _mm512_maskz_mov_pd(touch, _mm512_fmadd_pd(fn, nz, ftz));
      const __m512d qx = _mm512_maskz_mov_pd(touch, _mm512_fmsub_pd(ny, ftz, _mm512_mul_pd(nz, fty)));
      const __m512d qy = _mm512_maskz_mov_pd(touch, _mm512_fmsub_pd(nz, ftx, _mm512_mul_pd(nx, ftz)));
      const __m512d qz = _mm512_maskz_mov_pd(touch, _mm512_fmsub_pd(nx, fty, _mm512_mul_pd(ny, ftx)));
      const __m512d count = _mm512_maskz_mov_pd(touch, one);
      const __m512d li = q.lever_i, lj = q.lever_j;
      __m512d wi_rec[8] = {fx, fy, fz, _mm512_sub_pd(zero, _mm512_mul_pd(li, qx)),
                           _mm512_sub_pd(zero, _mm512_mul_pd(li, qy)), _mm512_sub_pd(zero, _mm512_mul_pd(li, qz)),
                           count, zero};
      __m512d wj_rec[8] = {_mm512_sub_pd(zero, fx), _mm512_sub_pd(zero, fy), _mm512_sub_pd(zero, fz),
                           _mm512_sub_pd(zero, _mm512_mul_pd(lj, qx)), _mm512_sub_pd(zero, _mm512_mul_pd(lj, qy)),
                           _mm512_sub_pd(zero, _mm512_mul_pd(lj, qz)), count, zero};
      transpose8x8(wi_rec);
      transpose8x8(wj_rec);
      const std::size_t left = r.end - e;
      const int lanes = left >= 8 ? 8 : static_cast<int>(left);
      for (int l = 0; l < lanes; ++l) {
        double* wi_ptr = &c.wrench[q.ii[l]].force.x;
        _mm512_store_pd(wi_ptr, _mm512_add_pd(_mm512_load_pd(wi_ptr), wi_rec[l]));
        double* wj_ptr = &c.wrench[q.jj[l]].force.x;
        _mm512_store_pd(wj_ptr, _mm512_add_pd(_mm512_load_pd(wj_ptr), wj_rec[l]));
      }
    }
  }
}

}  // namespace triax::detail

#else  // built without AVX-512 support in the compiler

namespace triax::detail {
bool avx512Available() { return false; }
void pairForcesAvx512(const PairContext& c, const PairRange& r) { pairForcesPortable(c, r); }
}  // namespace triax::detail

#endif
