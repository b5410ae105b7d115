// Per-body records (KinematicRecord, SpinRecord, Wrench: rows of doubles) to and from vectors of
// lanes: four consecutive fields of the records idx[0], idx[1], ... as four vectors, one field
// each, and back (added or stored). A register transpose where the lane count allows (2, 4 and
// 8 lanes), lane by lane through memory elsewhere (SVE's scalable vectors). Included once per
// Highway target by Kernels.cpp.
#if defined(TRIAX_RECORD_LANES_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TRIAX_RECORD_LANES_INL_H_
#undef TRIAX_RECORD_LANES_INL_H_
#else
#define TRIAX_RECORD_LANES_INL_H_
#endif

#include <hwy/highway.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "triax/granular/detail/WallContacts.hpp"

HWY_BEFORE_NAMESPACE();
namespace triax::detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

#if HWY_TARGET != HWY_SCALAR  // the one target with no shuffles: its vectors have one lane
// The transpose of four vectors of four lanes: afterwards v[k] holds what was lane k of each.
template <class D4, class V = hn::Vec<D4>>
HWY_INLINE void transpose4x4(D4 d, V& a, V& b, V& c, V& e) {
  const V t0 = hn::InterleaveLower(d, a, b), t1 = hn::InterleaveUpper(d, a, b);  // within 128-bit halves
  const V t2 = hn::InterleaveLower(d, c, e), t3 = hn::InterleaveUpper(d, c, e);
  a = hn::ConcatLowerLower(d, t2, t0);
  b = hn::ConcatLowerLower(d, t3, t1);
  c = hn::ConcatUpperUpper(d, t2, t0);
  e = hn::ConcatUpperUpper(d, t3, t1);
}

// Four fields of eight records (at(l): record l's first) as four vectors of eight lanes: each
// vector loaded with two records, then two rounds of taking the even and the odd lanes sort the
// lanes by field: 4 joins and 8 two-vector permutes, where two 4x4 transposes and their joins
// take 20 shuffles. For vectors of 8 lanes.
template <class D, class At, class V = hn::Vec<D>>
HWY_INLINE void loadEightRecords4(D d, const At& at, V& f0, V& f1, V& f2, V& f3) {
  const hn::Half<D> dh;
  const auto two = [&](std::size_t l) { return hn::Combine(d, hn::LoadU(dh, at(l + 1)), hn::LoadU(dh, at(l))); };
  const V r01 = two(0), r23 = two(2), r45 = two(4), r67 = two(6);  // f0 f1 f2 f3 of record l, then of l + 1
  const V even03 = hn::ConcatEven(d, r23, r01), odd03 = hn::ConcatOdd(d, r23, r01);  // f0 f2 / f1 f3, records 0-3
  const V even47 = hn::ConcatEven(d, r67, r45), odd47 = hn::ConcatOdd(d, r67, r45);
  f0 = hn::ConcatEven(d, even47, even03), f2 = hn::ConcatOdd(d, even47, even03);
  f1 = hn::ConcatEven(d, odd47, odd03), f3 = hn::ConcatOdd(d, odd47, odd03);
}
#endif

// Fields offset..offset+3 of the records idx[l] (records of `stride` doubles) as f0..f3.
template <class D, class V = hn::Vec<D>>
HWY_INLINE void loadFields4(D d, const double* records, std::size_t stride, std::size_t offset,
                            const std::uint32_t* idx, V& f0, V& f1, V& f2, V& f3) {
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  auto at = [&](std::size_t l) { return records + idx[l] * stride + offset; };
  if constexpr (!HWY_HAVE_SCALABLE && kLanes == 1) {
    const double* p = at(0);
    f0 = hn::Set(d, p[0]), f1 = hn::Set(d, p[1]), f2 = hn::Set(d, p[2]), f3 = hn::Set(d, p[3]);
#if HWY_TARGET != HWY_SCALAR
  } else if constexpr (!HWY_HAVE_SCALABLE && kLanes == 2) {
    const V a0 = hn::LoadU(d, at(0)), a1 = hn::LoadU(d, at(1)), b0 = hn::LoadU(d, at(0) + 2), b1 = hn::LoadU(d, at(1) + 2);
    f0 = hn::InterleaveLower(d, a0, a1), f1 = hn::InterleaveUpper(d, a0, a1);
    f2 = hn::InterleaveLower(d, b0, b1), f3 = hn::InterleaveUpper(d, b0, b1);
  } else if constexpr (!HWY_HAVE_SCALABLE && kLanes == 4) {
    f0 = hn::LoadU(d, at(0)), f1 = hn::LoadU(d, at(1)), f2 = hn::LoadU(d, at(2)), f3 = hn::LoadU(d, at(3));
    transpose4x4(d, f0, f1, f2, f3);
  } else if constexpr (!HWY_HAVE_SCALABLE && kLanes == 8) {
    loadEightRecords4(d, at, f0, f1, f2, f3);
#endif
  } else {
#if HWY_HAVE_SCALABLE
    if (hn::Lanes(d) == 8) return loadEightRecords4(d, at, f0, f1, f2, f3);  // SVE at 512 bits
#endif
    HWY_ALIGN double buf[4][kLanes];
    for (std::size_t l = 0; l < hn::Lanes(d); ++l)
      for (std::size_t k = 0; k < 4; ++k) buf[k][l] = at(l)[k];
    f0 = hn::Load(d, buf[0]), f1 = hn::Load(d, buf[1]), f2 = hn::Load(d, buf[2]), f3 = hn::Load(d, buf[3]);
  }
}

// The same for records idx = first, first + 1, ...
template <class D, class V = hn::Vec<D>>
HWY_INLINE void loadConsecutive4(D d, const double* records, std::size_t stride, std::size_t offset, std::size_t first,
                                 V& f0, V& f1, V& f2, V& f3) {
  HWY_ALIGN std::uint32_t idx[hn::MaxLanes(D())];
  for (std::size_t l = 0; l < hn::Lanes(d); ++l) idx[l] = static_cast<std::uint32_t>(first + l);
  loadFields4(d, records, stride, offset, idx, f0, f1, f2, f3);
}

// Lane l of f0..f3 to fields offset..offset+3 of record idx[l], for lanes [0, lanes), in lane
// order (a record met twice gets both): each record's four fields go to put(p, record), with
// `record` a vector of four lanes, or to put_scalar(p, values) where the lanes go through memory.
template <class D, class Put, class V = hn::Vec<D>>
HWY_INLINE void toRecords4(D d, double* records, std::size_t stride, std::size_t offset, const std::uint32_t* idx,
                           std::size_t lanes, V f0, V f1, V f2, V f3, const Put& put) {
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  auto at = [&](std::size_t l) { return records + idx[l] * stride + offset; };
  if constexpr (!HWY_HAVE_SCALABLE && kLanes == 1) {
    put(d, at(0), f0), put(d, at(0) + 1, f1), put(d, at(0) + 2, f2), put(d, at(0) + 3, f3);
#if HWY_TARGET != HWY_SCALAR
  } else if constexpr (!HWY_HAVE_SCALABLE && kLanes == 4) {
    transpose4x4(d, f0, f1, f2, f3);
    put(d, at(0), f0);
    if (lanes > 1) put(d, at(1), f1);
    if (lanes > 2) put(d, at(2), f2);
    if (lanes > 3) put(d, at(3), f3);
  } else if constexpr (!HWY_HAVE_SCALABLE && kLanes == 8) {
    const hn::Half<D> dh;
    toRecords4(dh, records, stride, offset, idx, lanes < 4 ? lanes : 4, hn::LowerHalf(dh, f0), hn::LowerHalf(dh, f1),
               hn::LowerHalf(dh, f2), hn::LowerHalf(dh, f3), put);
    if (lanes > 4)
      toRecords4(dh, records, stride, offset, idx + 4, lanes - 4, hn::UpperHalf(dh, f0), hn::UpperHalf(dh, f1),
                 hn::UpperHalf(dh, f2), hn::UpperHalf(dh, f3), put);
  } else if constexpr (!HWY_HAVE_SCALABLE && kLanes == 2) {
    put(d, at(0), hn::InterleaveLower(d, f0, f1));
    put(d, at(0) + 2, hn::InterleaveLower(d, f2, f3));
    if (lanes > 1) {
      put(d, at(1), hn::InterleaveUpper(d, f0, f1));
      put(d, at(1) + 2, hn::InterleaveUpper(d, f2, f3));
    }
#endif
  } else {
    HWY_ALIGN double buf[4][kLanes];
    hn::Store(f0, d, buf[0]), hn::Store(f1, d, buf[1]), hn::Store(f2, d, buf[2]), hn::Store(f3, d, buf[3]);
    const hn::CappedTag<double, 1> d1;
    for (std::size_t l = 0; l < lanes; ++l)
      for (std::size_t k = 0; k < 4; ++k) put(d1, at(l) + k, hn::Set(d1, buf[k][l]));
  }
}

// toRecords4 adding to the records' fields.
template <class D, class V = hn::Vec<D>>
HWY_INLINE void addToRecords4(D d, double* records, std::size_t stride, std::size_t offset, const std::uint32_t* idx,
                              std::size_t lanes, V f0, V f1, V f2, V f3) {
  toRecords4(d, records, stride, offset, idx, lanes, f0, f1, f2, f3,
             [](auto dr, double* p, auto v) { hn::StoreU(hn::Add(hn::LoadU(dr, p), v), dr, p); });
}

// toRecords4 overwriting the records' fields, for the records first, first + 1, ...
template <class D, class V = hn::Vec<D>>
HWY_INLINE void storeConsecutive4(D d, double* records, std::size_t stride, std::size_t offset, std::size_t first,
                                  V f0, V f1, V f2, V f3) {
  HWY_ALIGN std::uint32_t idx[hn::MaxLanes(D())];
  for (std::size_t l = 0; l < hn::Lanes(d); ++l) idx[l] = static_cast<std::uint32_t>(first + l);
  toRecords4(d, records, stride, offset, idx, hn::Lanes(d), f0, f1, f2, f3,
             [](auto dr, double* p, auto v) { hn::StoreU(v, dr, p); });
}

// Packing the chosen lanes of vectors to the front, in lane order, for many vectors with one
// choice, the choice worked out once. SVE compresses natively (COMPACT). The fixed-width targets
// permute by a table of lane indices per mask, one permute a vector: AVX-512's compress, as
// Highway 1.0's CompressStore issues it, is the memory form, microcoded on AMD's Zen 4 (its
// optimisation guide: avoid it), and Highway 1.0's table-based CompressStore rebuilds its table
// at every call. A vector of one lane is stored whole: kept if chosen, else overwritten next.
// Every form stores one whole vector (ContactBatch's arrays have room for it past the last contact).

// Row b: the lanes whose bit is set in b, in order, then zeros. Two lanes' rows hold the indices
// as IndicesFromVec takes them (4 rows, 64 B; NEON then needs no widening); wider rows are bytes,
// widened where used (AVX2 64 B, AVX-512 2 KiB, where 64-bit rows take 512 B and 16 KiB of the
// first-level cache: cachegrind counts AVX2's misses 1.4 % up with them).
template <std::size_t kLanes>
using CompressIndex = std::conditional_t<(kLanes <= 2), std::int64_t, std::uint8_t>;

template <std::size_t kLanes>
constexpr auto compressTable() {
  std::array<std::array<CompressIndex<kLanes>, kLanes>, (std::size_t{1} << kLanes)> table{};
  for (std::size_t b = 0; b < table.size(); ++b)
    for (std::size_t l = 0, j = 0; l < kLanes; ++l)
      if (b >> l & 1u) table[b][j++] = static_cast<CompressIndex<kLanes>>(l);
  return table;
}

// What packLanes needs for the lanes of `keep`.
template <class D, class M>
HWY_INLINE auto packing(D d, M keep) {
  constexpr std::size_t kLanes = hn::MaxLanes(D());
  if constexpr (kLanes == 1 || HWY_HAVE_SCALABLE) {
    (void)d;
    return keep;
  } else {
    static constexpr auto kTable = compressTable<kLanes>();
    std::uint8_t bits[8] = {};
    hn::StoreMaskBits(d, keep, bits);
    const hn::RebindToSigned<D> d64;
    if constexpr (kLanes <= 2) {
      return hn::IndicesFromVec(d, hn::LoadU(d64, kTable[bits[0]].data()));
    } else {
      const hn::Rebind<std::uint8_t, D> d8;
      const hn::Rebind<std::int32_t, D> d32;
      return hn::IndicesFromVec(d, hn::PromoteTo(d64, hn::PromoteTo(d32, hn::LoadU(d8, kTable[bits[0]].data()))));
    }
  }
}

// The lanes of v that `how` (packing) keeps, to to[0], to[1], ...; stores a whole vector.
template <class D, class P, class V>
HWY_INLINE void packLanes(D d, const P& how, double* to, V v) {
  static_assert(hn::MaxLanes(D()) <= kMaxLanes, "a batch array has room for a vector of kMaxLanes past its contacts");
  if constexpr (hn::MaxLanes(D()) == 1) {
    (void)how;
    hn::StoreU(v, d, to);
  } else if constexpr (HWY_HAVE_SCALABLE) {
    hn::CompressStore(v, how, d, to);
  } else {
    hn::StoreU(hn::TableLookupLanes(v, how), d, to);
  }
}

}  // namespace triax::detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // TRIAX_RECORD_LANES_INL_H_
