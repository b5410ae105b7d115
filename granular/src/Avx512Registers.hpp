#pragma once
// Register transposes shared by the AVX-512 loops. Include only from files compiled for AVX-512.
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

namespace triax::detail::avx512 {

// r[k] holds row k; afterwards r[k] holds column k.
inline void transpose8x8(__m512d r[8]) {
  const __m512d t0 = _mm512_unpacklo_pd(r[0], r[1]), t1 = _mm512_unpackhi_pd(r[0], r[1]);
  const __m512d t2 = _mm512_unpacklo_pd(r[2], r[3]), t3 = _mm512_unpackhi_pd(r[2], r[3]);
  const __m512d t4 = _mm512_unpacklo_pd(r[4], r[5]), t5 = _mm512_unpackhi_pd(r[4], r[5]);
  const __m512d t6 = _mm512_unpacklo_pd(r[6], r[7]), t7 = _mm512_unpackhi_pd(r[6], r[7]);
  const __m512d u0 = _mm512_shuffle_f64x2(t0, t2, 0x88), u1 = _mm512_shuffle_f64x2(t0, t2, 0xdd);
  const __m512d u2 = _mm512_shuffle_f64x2(t1, t3, 0x88), u3 = _mm512_shuffle_f64x2(t1, t3, 0xdd);
  const __m512d u4 = _mm512_shuffle_f64x2(t4, t6, 0x88), u5 = _mm512_shuffle_f64x2(t4, t6, 0xdd);
  const __m512d u6 = _mm512_shuffle_f64x2(t5, t7, 0x88), u7 = _mm512_shuffle_f64x2(t5, t7, 0xdd);
  r[0] = _mm512_shuffle_f64x2(u0, u4, 0x88);
  r[4] = _mm512_shuffle_f64x2(u0, u4, 0xdd);
  r[2] = _mm512_shuffle_f64x2(u1, u5, 0x88);
  r[6] = _mm512_shuffle_f64x2(u1, u5, 0xdd);
  r[1] = _mm512_shuffle_f64x2(u2, u6, 0x88);
  r[5] = _mm512_shuffle_f64x2(u2, u6, 0xdd);
  r[3] = _mm512_shuffle_f64x2(u3, u7, 0x88);
  r[7] = _mm512_shuffle_f64x2(u3, u7, 0xdd);
}

struct V3 {
  __m512d x, y, z;  // one 3-vector per lane
};

struct Quad {
  __m512d a, b, c, d;  // the four fields, one vector each, lane l from record idx[l]
};

// Four consecutive doubles at `offset` in each of eight records (records of `stride` doubles,
// any alignment),
// transposed into four vectors: an 8x4 transpose with a fraction of the registers of an 8x8 one.
inline Quad load4(const double* records, std::size_t stride, std::size_t offset, const std::uint32_t idx[8]) {
  auto pairOf = [&](int l, int m) {
    return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_loadu_pd(records + idx[l] * stride + offset)),
                              _mm256_loadu_pd(records + idx[m] * stride + offset), 1);
  };
  const __m512d z0 = pairOf(0, 1), z1 = pairOf(2, 3), z2 = pairOf(4, 5), z3 = pairOf(6, 7);
  const __m512i ab = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13);
  const __m512i cd = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);
  const __m512d p = _mm512_permutex2var_pd(z0, ab, z1), q = _mm512_permutex2var_pd(z2, ab, z3);
  const __m512d r = _mm512_permutex2var_pd(z0, cd, z1), t = _mm512_permutex2var_pd(z2, cd, z3);
  return {_mm512_shuffle_f64x2(p, q, 0x44), _mm512_shuffle_f64x2(p, q, 0xee), _mm512_shuffle_f64x2(r, t, 0x44),
          _mm512_shuffle_f64x2(r, t, 0xee)};
}

// The inverse of load4 for eight consecutive records of four doubles (32 doubles from p).
inline void store4(double* p, const Quad& q) {
  const __m512i pair = _mm512_setr_epi64(0, 8, 0, 0, 1, 9, 0, 0);
  for (int k = 0; k < 4; ++k) {
    const __m512i lo = _mm512_add_epi64(pair, _mm512_set1_epi64(2 * k));
    const __m512d ab = _mm512_permutex2var_pd(q.a, lo, q.b), cd = _mm512_permutex2var_pd(q.c, lo, q.d);
    _mm512_storeu_pd(p + 8 * k, _mm512_permutex2var_pd(ab, _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), cd));
  }
}

}  // namespace triax::detail::avx512
