// The wall contacts' collection eight candidates at a time (WallContacts.hpp; compiled with
// AVX-512 flags and -ffp-contract=off: each lane does the operations of touchPlane and
// touchCylinder in their order, so the portable collection gives the same bits). The contacts
// found are packed into the batch with compress operations, not one branch per body.
#include "triax/granular/detail/Integration.hpp"
#include "triax/granular/detail/WallContacts.hpp"

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// GCC 12 warns inside its own intrinsics (they start from an undefined vector).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <immintrin.h>

#include <algorithm>

#include "Avx512Registers.hpp"

namespace triax::detail {
namespace {

using avx512::load4;
using avx512::Quad;
using avx512::V3;

V3 operator-(const V3& a, const V3& b) {
  return {_mm512_sub_pd(a.x, b.x), _mm512_sub_pd(a.y, b.y), _mm512_sub_pd(a.z, b.z)};
}
V3 operator+(const V3& a, const V3& b) {
  return {_mm512_add_pd(a.x, b.x), _mm512_add_pd(a.y, b.y), _mm512_add_pd(a.z, b.z)};
}
V3 operator*(__m512d s, const V3& a) { return {_mm512_mul_pd(s, a.x), _mm512_mul_pd(s, a.y), _mm512_mul_pd(s, a.z)}; }
V3 broadcast(const Vec3& a) { return {_mm512_set1_pd(a.x), _mm512_set1_pd(a.y), _mm512_set1_pd(a.z)}; }
// Vec3.hpp's dot and cross, in their order.
__m512d dot(const V3& a, const V3& b) {
  return _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(a.x, b.x), _mm512_mul_pd(a.y, b.y)), _mm512_mul_pd(a.z, b.z));
}
V3 cross(const V3& a, const V3& b) {
  return {_mm512_sub_pd(_mm512_mul_pd(a.y, b.z), _mm512_mul_pd(a.z, b.y)),
          _mm512_sub_pd(_mm512_mul_pd(a.z, b.x), _mm512_mul_pd(a.x, b.z)),
          _mm512_sub_pd(_mm512_mul_pd(a.x, b.y), _mm512_mul_pd(a.y, b.x))};
}

// Eight candidates' state: lane l is candidate first + l (unused lanes repeat a used one).
struct Bodies {
  alignas(32) std::uint32_t idx[8];
  __mmask8 screened;  // used lanes whose screen bit is set
  V3 position, velocity, spin;
  __m512d radius, mobility;
};

bool loadBodies(const WallCandidates& c, std::size_t first, std::uint32_t bit, Bodies& b) {
  const std::size_t left = c.count - first;
  const __mmask8 used = left >= 8 ? __mmask8(0xff) : __mmask8((1u << left) - 1);
  const __m256i near = _mm256_maskz_loadu_epi32(used, c.near + first);
  b.screened = _mm256_mask_test_epi32_mask(used, near, _mm256_set1_epi32(static_cast<int>(bit)));
  if (!b.screened) return false;
  const __m256i idx = _mm256_mask_loadu_epi32(_mm256_set1_epi32(static_cast<int>(c.body[first])), used, c.body + first);
  _mm256_store_si256(reinterpret_cast<__m256i*>(b.idx), idx);
  const Quad p = load4(&c.kin[0].x, 8, 0, b.idx), v = load4(&c.kin[0].x, 8, 4, b.idx), w = load4(&c.spin[0].wx, 4, 0, b.idx);
  b.position = {p.a, p.b, p.c};
  b.radius = p.d;
  b.velocity = {v.a, v.b, v.c};
  b.mobility = v.d;
  b.spin = {w.a, w.b, w.c};
  return true;
}

// contactPointVelocity: v - lever (w x n).
V3 contactPointVelocity(const Bodies& b, const V3& n, __m512d lever) { return b.velocity - lever * cross(b.spin, n); }

// The touching lanes' contacts appended to the batch, packed.
void append(const Bodies& b, __mmask8 touch, const V3& n, __m512d overlap, __m512d lever, const V3& velocity,
            WallContactBatch& batch) {
  const std::size_t k = batch.size;
  auto put = [&](double* to, __m512d v) { _mm512_storeu_pd(to + k, _mm512_maskz_compress_pd(touch, v)); };
  put(batch.nx, n.x), put(batch.ny, n.y), put(batch.nz, n.z), put(batch.overlap, overlap);
  put(batch.vx, velocity.x), put(batch.vy, velocity.y), put(batch.vz, velocity.z);
  put(batch.mobility, b.mobility), put(batch.lever, lever);
  const __m256i idx = _mm256_load_si256(reinterpret_cast<const __m256i*>(b.idx));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(batch.body + k), _mm256_maskz_compress_epi32(touch, idx));
  batch.size = k + static_cast<std::size_t>(__builtin_popcount(touch));
}

std::size_t findCandidates(const std::uint16_t* near, const std::uint8_t* touches_walls, std::size_t begin,
                           std::size_t end, std::uint32_t* body, std::uint32_t* bits) {
  std::size_t count = 0;
  std::size_t i = begin;
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (; i + 8 <= end; i += 8) {
    const __m256i n = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(near + i)));
    const __m256i t = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(touches_walls + i)));
    const __mmask8 m = _mm256_mask_test_epi32_mask(_mm256_test_epi32_mask(n, n), t, t);
    const __m256i index = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(i)), lane);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(body + count), _mm256_maskz_compress_epi32(m, index));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(bits + count), _mm256_maskz_compress_epi32(m, n));
    count += static_cast<std::size_t>(__builtin_popcount(m));
  }
  for (; i < end; ++i)
    if (near[i] != 0 && touches_walls[i]) body[count] = static_cast<std::uint32_t>(i), bits[count++] = near[i];
  return count;
}

// touchPlane in every lane.
std::size_t collectPlane(const WallCandidates& c, std::size_t first, const PlaneWall& wall, std::uint32_t bit,
                         WallContactBatch& batch) {
  const V3 point = broadcast(wall.point), normal = broadcast(wall.normal);
  const V3 wall_velocity = broadcast(wall.velocity), wall_spin = broadcast(wall.angular_velocity);
  const __m512d half = _mm512_set1_pd(0.5);
  Bodies b;
  for (; first < c.count && batch.hasRoomForEight(); first += 8) {
    if (!loadBodies(c, first, bit, b)) continue;
    const __m512d dist = dot(b.position - point, normal);
    const __m512d overlap = _mm512_sub_pd(b.radius, dist);
    // Not (overlap <= 0), as touchPlane tests it.
    const __mmask8 touch = _mm512_mask_cmp_pd_mask(b.screened, overlap, _mm512_setzero_pd(), _CMP_NLE_UQ);
    if (!touch) continue;
    const __m512d lever = _mm512_sub_pd(b.radius, _mm512_mul_pd(half, overlap));
    const V3 contact_point = b.position - lever * normal;
    const V3 at_wall = wall_velocity + cross(wall_spin, contact_point - point);
    append(b, touch, normal, overlap, lever, contactPointVelocity(b, normal, lever) - at_wall, batch);
  }
  return first < c.count ? first : c.count;
}

// touchCylinder in every lane.
std::size_t collectCylinder(const WallCandidates& c, std::size_t first, const CylinderWall& wall,
                            WallContactBatch& batch) {
  const V3 center = broadcast(wall.center), axis = broadcast(wall.axis);
  const __m512d wall_radius = _mm512_set1_pd(wall.radius), half = _mm512_set1_pd(0.5), zero = _mm512_setzero_pd();
  Bodies b;
  for (; first < c.count && batch.hasRoomForEight(); first += 8) {
    if (!loadBodies(c, first, kCylinderBit, b)) continue;
    const V3 rel = b.position - center;
    const V3 radial = rel - dot(rel, axis) * axis;
    const __m512d rho = _mm512_sqrt_pd(dot(radial, radial));
    const __m512d overlap = _mm512_sub_pd(_mm512_add_pd(rho, b.radius), wall_radius);
    // Not (overlap <= 0 or rho == 0), as touchCylinder tests it.
    const __mmask8 touch = _mm512_mask_cmp_pd_mask(b.screened, overlap, zero, _CMP_NLE_UQ) &
                           _mm512_cmp_pd_mask(rho, zero, _CMP_NEQ_UQ);
    if (!touch) continue;
    const V3 n = _mm512_div_pd(_mm512_set1_pd(-1.0), rho) * radial;
    const __m512d lever = _mm512_sub_pd(b.radius, _mm512_mul_pd(half, overlap));
    append(b, touch, n, overlap, lever, contactPointVelocity(b, n, lever), batch);
  }
  return first < c.count ? first : c.count;
}

// The forces and torques eight contacts at a time; the sums into the wrenches and the wall's load
// one contact at a time, in order (the wrenches' as one record update, each field's own sum).
void applyForces(const WallContactBatch& b, const KinematicRecord* kin, Wrench* wrench, const Vec3& reference,
                 WallLoad& load) {
  const V3 ref = broadcast(reference);
  const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
  for (std::size_t k = 0; k < b.size; k += 8) {
    // Lanes past the batch's end read stale (finite or zero) values, and are not summed.
    const std::size_t lanes = std::min<std::size_t>(8, b.size - k);
    const __mmask8 used = static_cast<__mmask8>((1u << lanes) - 1);
    alignas(32) std::uint32_t idx[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(idx),
                       _mm256_mask_loadu_epi32(_mm256_set1_epi32(static_cast<int>(b.body[k])), used, b.body + k));
    const V3 n{_mm512_load_pd(b.nx + k), _mm512_load_pd(b.ny + k), _mm512_load_pd(b.nz + k)};
    const V3 ft{_mm512_load_pd(b.ftx + k), _mm512_load_pd(b.fty + k), _mm512_load_pd(b.ftz + k)};
    const __m512d lever = _mm512_load_pd(b.lever + k);
    const V3 force = _mm512_load_pd(b.fn + k) * n + ft;
    const V3 torque = lever * cross(n, ft);
    const Quad p = load4(&kin[0].x, 8, 0, idx);
    const V3 contact_point = V3{p.a, p.b, p.c} - lever * n;
    const V3 load_torque = cross(contact_point - ref, force);
    // Each body's wrench record gets (force, -torque, 1): w.torque -= t is w.torque + (-t).
    __m512d rec[8] = {force.x, force.y, force.z, _mm512_sub_pd(zero, torque.x), _mm512_sub_pd(zero, torque.y),
                      _mm512_sub_pd(zero, torque.z), one, zero};
    avx512::transpose8x8(rec);
    alignas(64) double f[3][8], t[3][8];
    _mm512_store_pd(f[0], force.x), _mm512_store_pd(f[1], force.y), _mm512_store_pd(f[2], force.z);
    _mm512_store_pd(t[0], load_torque.x), _mm512_store_pd(t[1], load_torque.y), _mm512_store_pd(t[2], load_torque.z);
    for (std::size_t l = 0; l < lanes; ++l) {
      double* w = &wrench[idx[l]].force.x;
      const __m512d old = _mm512_load_pd(w);
      _mm512_store_pd(w, _mm512_mask_add_pd(old, 0x7f, old, rec[l]));
      load.force.x -= f[0][l], load.force.y -= f[1][l], load.force.z -= f[2][l];
      load.torque.x -= t[0][l], load.torque.y -= t[1][l], load.torque.z -= t[2][l];
    }
    load.contacts += static_cast<int>(lanes);
  }
}

}  // namespace

const WallCollector& avx512WallCollector() {
  static const WallCollector collector{findCandidates, collectPlane, collectCylinder, applyForces};
  return collector;
}

}  // namespace triax::detail

#else  // built without AVX-512 support in the compiler

namespace triax::detail {
const WallCollector& avx512WallCollector() { return portableWallCollector(); }
}  // namespace triax::detail

#endif
