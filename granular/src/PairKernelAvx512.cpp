// The contact loop 8 pairs at a time with AVX-512 (compiled with -mavx512f/dq/vl and -mfma;
// called only where the CPU has them). Same law as ContactLaw.hpp, same entry order as the
// portable loop; the law is Avx512ContactLaw.hpp's, so results agree with the portable loop to
// round-off, not bit for bit.
#include "triax/granular/detail/PairKernels.hpp"

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// GCC 12 warns inside its own unpack intrinsics (they start from an undefined vector).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <cstdlib>

#include "Avx512ContactLaw.hpp"
#include "Avx512Registers.hpp"

namespace triax::detail {

using avx512::contactLaw;
using avx512::dot3;
using avx512::LawConstants;
using avx512::LawOutput;
using avx512::load4;
using avx512::Quad;
using avx512::reciprocalSqrt;
using avx512::transpose8x8;

bool avx512Available() {
  // TRIAX_NO_AVX512 set: behave as on a CPU without it (to test the portable paths anywhere).
  static const bool available = std::getenv("TRIAX_NO_AVX512") == nullptr && __builtin_cpu_supports("avx512f") &&
                                __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
  return available;
}

void pairForcesAvx512(const PairContext& c, const PairRange& r) {
  const LawConstants law(c.law, c.dt, c.dt_history);
  const __m512d one = _mm512_set1_pd(1.0), half = _mm512_set1_pd(0.5), zero = _mm512_setzero_pd();
  const __m512d tiny = _mm512_set1_pd(1e-300);
  const __m256i dummy = _mm256_set1_epi32(static_cast<int>(c.dummy));
  const double* kin = &c.kin[0].x;
  const double* spin = &c.spin[0].wx;

  // Three passes over blocks of four vectors: the geometry of all of them, then the law of all,
  // then the wrenches. The loop is bound by the latency of its dependent chains, so independent
  // vectors in flight are what shortens it (docs/performance.md, "What limits the speed").
  constexpr int kChunks = 4;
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
    // Pass 2: the law.
    alignas(64) LawOutput out[kChunks];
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
      __m512d sx = _mm512_maskz_loadu_pd(valid, r.sx + e), sy = _mm512_maskz_loadu_pd(valid, r.sy + e),
              sz = _mm512_maskz_loadu_pd(valid, r.sz + e);
      out[k] = contactLaw(law, {q.nx, q.ny, q.nz, q.overlap, q.vn, q.vtx, q.vty, q.vtz, q.mobility}, sx, sy, sz);
      _mm512_mask_storeu_pd(r.sx + e, valid, _mm512_maskz_mov_pd(touch, sx));
      _mm512_mask_storeu_pd(r.sy + e, valid, _mm512_maskz_mov_pd(touch, sy));
      _mm512_mask_storeu_pd(r.sz + e, valid, _mm512_maskz_mov_pd(touch, sz));
    }
    // Pass 3: the wrenches.
    for (int k = 0; k < chunks; ++k) {
      const Geometry& q = g[k];
      const std::size_t e = block + 8 * static_cast<std::size_t>(k);
      const __mmask8 touch = q.touch;
      if (!touch) continue;
      const __m512d nx = q.nx, ny = q.ny, nz = q.nz;
      const __m512d fn = out[k].fn, ftx = out[k].ftx, fty = out[k].fty, ftz = out[k].ftz;
      const __m512d fx = _mm512_maskz_mov_pd(touch, _mm512_fmadd_pd(fn, nx, ftx));
      const __m512d fy = _mm512_maskz_mov_pd(touch, _mm512_fmadd_pd(fn, ny, fty));
      const __m512d fz = _mm512_maskz_mov_pd(touch, _mm512_fmadd_pd(fn, nz, ftz));
      const __m512d qx = _mm512_maskz_mov_pd(touch, _mm512_fmsub_pd(ny, ftz, _mm512_mul_pd(nz, fty)));
      const __m512d qy = _mm512_maskz_mov_pd(touch, _mm512_fmsub_pd(nz, ftx, _mm512_mul_pd(nx, ftz)));
      const __m512d qz = _mm512_maskz_mov_pd(touch, _mm512_fmsub_pd(nx, fty, _mm512_mul_pd(ny, ftx)));
      const __m512d count = _mm512_maskz_mov_pd(touch, one);
      // One transpose for both bodies: j's record is i's with the force negated and the torque
      // scaled by lever_j / lever_i (carried in the spare eighth field).
      const __m512d li = q.lever_i;
      const __m512d lever_ratio = _mm512_mul_pd(q.lever_j, avx512::reciprocal(li));
      __m512d rec[8] = {fx, fy, fz, _mm512_sub_pd(zero, _mm512_mul_pd(li, qx)),
                        _mm512_sub_pd(zero, _mm512_mul_pd(li, qy)), _mm512_sub_pd(zero, _mm512_mul_pd(li, qz)),
                        count, lever_ratio};
      transpose8x8(rec);
      const __m512d j_signs = _mm512_setr_pd(-1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
      const __m512i ratio_field = _mm512_set1_epi64(7);
      const std::size_t left = r.end - e;
      const int lanes = left >= 8 ? 8 : static_cast<int>(left);
      for (int l = 0; l < lanes; ++l) {
        double* wi_ptr = &c.wrench[q.ii[l]].force.x;
        const __m512d wi_old = _mm512_load_pd(wi_ptr);
        _mm512_store_pd(wi_ptr, _mm512_mask_add_pd(wi_old, 0x7f, wi_old, rec[l]));
        const __m512d j_scale = _mm512_mask_permutexvar_pd(j_signs, 0x38, ratio_field, rec[l]);
        double* wj_ptr = &c.wrench[q.jj[l]].force.x;
        _mm512_store_pd(wj_ptr, _mm512_fmadd_pd(rec[l], j_scale, _mm512_load_pd(wj_ptr)));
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
