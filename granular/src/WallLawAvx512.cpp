// The wall contacts' law eight at a time (compiled with AVX-512 and FMA flags; called only
// where the CPU has them).
#include "triax/granular/detail/WallContacts.hpp"

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// GCC 12 warns inside its own intrinsics (they start from an undefined vector).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include "Avx512ContactLaw.hpp"

namespace triax::detail {

void wallLawAvx512(const ContactParams& law, double dt, double dt_history, WallContactBatch& b) {
  const avx512::LawConstants constants(law, dt, dt_history);
  for (std::size_t k = 0; k < b.size; k += 8) {
    // Unused lanes of the last vector read the batch's stale (finite or zero) values and are not stored.
    const std::size_t left = b.size - k;
    const __mmask8 used = left >= 8 ? __mmask8(0xff) : __mmask8((1u << left) - 1);
    auto load = [&](const double* p) { return _mm512_maskz_load_pd(used, p + k); };
    const __m512d nx = load(b.nx), ny = load(b.ny), nz = load(b.nz);
    const __m512d vx = load(b.vx), vy = load(b.vy), vz = load(b.vz);
    const __m512d vn = avx512::dot3(vx, vy, vz, nx, ny, nz);
    const avx512::LawInput in{nx, ny, nz, load(b.overlap), vn, _mm512_fnmadd_pd(vn, nx, vx),
                              _mm512_fnmadd_pd(vn, ny, vy), _mm512_fnmadd_pd(vn, nz, vz), load(b.mobility)};
    __m512d sx = load(b.sx), sy = load(b.sy), sz = load(b.sz);
    const avx512::LawOutput f = avx512::contactLaw(constants, in, sx, sy, sz);
    _mm512_mask_store_pd(b.sx + k, used, sx);
    _mm512_mask_store_pd(b.sy + k, used, sy);
    _mm512_mask_store_pd(b.sz + k, used, sz);
    _mm512_mask_store_pd(b.fn + k, used, f.fn);
    _mm512_mask_store_pd(b.ftx + k, used, f.ftx);
    _mm512_mask_store_pd(b.fty + k, used, f.fty);
    _mm512_mask_store_pd(b.ftz + k, used, f.ftz);
  }
}

}  // namespace triax::detail

#else  // built without AVX-512 support in the compiler

namespace triax::detail {
void wallLawAvx512(const ContactParams& law, double dt, double dt_history, WallContactBatch& b) {
  wallLawPortable(law, dt, dt_history, b);
}
}  // namespace triax::detail

#endif
