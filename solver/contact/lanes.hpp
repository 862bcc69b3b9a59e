#pragma once
// Eight contacts at once in AVX-512 registers, for contact laws that provide a lane form.
//
// The scalar pair kernel is bound by the latency of each contact's chain of square roots and
// divisions: one contact's chain is ~10 dependent long-latency operations, and the core keeps
// only two or three contacts in flight. Eight lanes run eight chains side by side.
//
// A lane form performs, per lane, exactly the IEEE operations of the scalar law in the same
// order (sqrt and division are correctly rounded in both; -ffp-contract=off keeps products and
// sums apart) and replaces each branch by computing both sides and selecting. So a contact gives
// the same bits whether it goes through the lanes or the scalar law — which matters because the
// split of a thread's block into full batches and a scalar tail depends on the thread count.
#include <cstdint>

#include "core/types.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__)
#include <immintrin.h>
#define DEM_HAVE_LANES 1
#else
#define DEM_HAVE_LANES 0
#endif

namespace dem::lanes {

inline constexpr int kWidth = 8;  // doubles per register

/// The touching pairs the first sweep found, with what the contact sweep reuses of them: the
/// pair, its two particles and d = x_j - x_i. Each array has kWidth slots of slack at its end.
struct Touching {
  Index* k;
  Index* i;
  Index* j;
  double* dx;
  double* dy;
  double* dz;
};


#if DEM_HAVE_LANES

struct R {  // eight doubles
  __m512d v;
};
using M = __mmask8;  // eight lane flags

[[gnu::always_inline]] inline R splat(double x) { return {_mm512_set1_pd(x)}; }
[[gnu::always_inline]] inline R operator+(R a, R b) { return {_mm512_add_pd(a.v, b.v)}; }
[[gnu::always_inline]] inline R operator-(R a, R b) { return {_mm512_sub_pd(a.v, b.v)}; }
[[gnu::always_inline]] inline R operator*(R a, R b) { return {_mm512_mul_pd(a.v, b.v)}; }
[[gnu::always_inline]] inline R operator/(R a, R b) { return {_mm512_div_pd(a.v, b.v)}; }
/// -a by the sign bit, as the scalar unary minus (0 - a would turn -0 into +0).
[[gnu::always_inline]] inline R operator-(R a) {
  return {_mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a.v),
                                                _mm512_set1_epi64(std::int64_t(1) << 63)))};
}
// the masked forms: the plain ones start from an undefined register, which GCC 12 warns about
[[gnu::always_inline]] inline R sqrt(R a) { return {_mm512_maskz_sqrt_pd(0xFF, a.v)}; }
/// max(a, b) as std::max(a, b) does it: a unless a < b.
[[gnu::always_inline]] inline R max(R a, R b) {
  return {_mm512_mask_blend_pd(_mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ), a.v, b.v)};
}
[[gnu::always_inline]] inline M lt(R a, R b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ); }
[[gnu::always_inline]] inline M le(R a, R b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_LE_OQ); }
[[gnu::always_inline]] inline M ge(R a, R b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_GE_OQ); }
[[gnu::always_inline]] inline M gt(R a, R b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ); }
[[gnu::always_inline]] inline M eq(R a, R b) { return _mm512_cmp_pd_mask(a.v, b.v, _CMP_EQ_OQ); }
/// m ? a : b per lane.
[[gnu::always_inline]] inline R select(M m, R a, R b) { return {_mm512_mask_blend_pd(m, b.v, a.v)}; }

struct V3 {
  R x, y, z;
};
[[gnu::always_inline]] inline V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
[[gnu::always_inline]] inline V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
[[gnu::always_inline]] inline V3 operator*(R s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
[[gnu::always_inline]] inline V3 operator*(const V3& a, R s) { return {a.x * s, a.y * s, a.z * s}; }
/// Eigen's order for a 3-vector: (x0 y0 + x1 y1) + x2 y2.
[[gnu::always_inline]] inline R dot(const V3& a, const V3& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
[[gnu::always_inline]] inline R squared_norm(const V3& a) { return dot(a, a); }
[[gnu::always_inline]] inline V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
[[gnu::always_inline]] inline V3 select(M m, const V3& a, const V3& b) {
  return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}
[[gnu::always_inline]] inline V3 zero3() {
  const R z{_mm512_setzero_pd()};
  return {z, z, z};
}

/// Eight Vec3 in a row are 24 doubles, three registers (x0 y0 z0 x1 ... z7): their x, y and z
/// components, one register each.
[[gnu::always_inline]] inline V3 load_rows8(const Vec3* base) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  const double* b = base->data();
  const __m512d a = _mm512_loadu_pd(b), c = _mm512_loadu_pd(b + 8), e = _mm512_loadu_pd(b + 16);
  // from a|c: indices 0..15; the rest from e (its own indices 0..7)
  __m512d x = _mm512_permutex2var_pd(a, _mm512_set_epi64(0, 0, 15, 12, 9, 6, 3, 0), c);
  x = _mm512_mask_permutexvar_pd(x, 0xC0, _mm512_set_epi64(5, 2, 0, 0, 0, 0, 0, 0), e);
  __m512d y = _mm512_permutex2var_pd(a, _mm512_set_epi64(0, 0, 0, 13, 10, 7, 4, 1), c);
  y = _mm512_mask_permutexvar_pd(y, 0xE0, _mm512_set_epi64(6, 3, 0, 0, 0, 0, 0, 0), e);
  __m512d z = _mm512_permutex2var_pd(a, _mm512_set_epi64(0, 0, 0, 14, 11, 8, 5, 2), c);
  z = _mm512_mask_permutexvar_pd(z, 0xE0, _mm512_set_epi64(7, 4, 1, 0, 0, 0, 0, 0), e);
  return {{x}, {y}, {z}};
}
/// Eight per-particle values c in the order of the three registers of eight Vec3 in a row:
/// c0 c0 c0 c1 c1 c1 c2 c2 | c2 c3 c3 c3 c4 c4 c4 c5 | c5 c5 c6 c6 c6 c7 c7 c7.
struct Rows3 {
  R r[3];
};
[[gnu::always_inline]] inline Rows3 spread_rows8(R c8) {
  const __m512i ia = _mm512_set_epi64(2, 2, 1, 1, 1, 0, 0, 0);
  const __m512i ib = _mm512_set_epi64(5, 4, 4, 4, 3, 3, 3, 2);
  const __m512i ic = _mm512_set_epi64(7, 7, 7, 6, 6, 6, 5, 5);
  return {{{_mm512_maskz_permutexvar_pd(0xFF, ia, c8.v)}, {_mm512_maskz_permutexvar_pd(0xFF, ib, c8.v)},
           {_mm512_maskz_permutexvar_pd(0xFF, ic, c8.v)}}};
}

/// Element idx[l] of a double array, per lane.
[[gnu::always_inline]] inline R gather(const double* base, __m256i idx) {
  return {_mm512_mask_i32gather_pd(_mm512_setzero_pd(), 0xFF, idx, base, 8)};
}
/// The Vec3 at idx[l] of a Vec3 array (three doubles each), per lane.
[[gnu::always_inline]] inline V3 gather3(const Vec3* base, __m256i idx) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  const double* b = base->data();
  const __m256i i3 = _mm256_mullo_epi32(idx, _mm256_set1_epi32(3));
  return {gather(b, i3), gather(b + 1, i3), gather(b + 2, i3)};
}
/// Store lane l of v at base[idx[l]] (the indices of one batch are distinct).
[[gnu::always_inline]] inline void scatter3(Vec3* base, __m256i idx, const V3& v) {
  double* b = base->data();
  const __m256i i3 = _mm256_mullo_epi32(idx, _mm256_set1_epi32(3));
  _mm512_i32scatter_pd(b, i3, v.x.v, 8);
  _mm512_i32scatter_pd(b + 1, i3, v.y.v, 8);
  _mm512_i32scatter_pd(b + 2, i3, v.z.v, 8);
}
/// The same for the lanes in m only.
[[gnu::always_inline]] inline void scatter3(Vec3* base, __m256i idx, const V3& v, M m) {
  double* b = base->data();
  const __m256i i3 = _mm256_mullo_epi32(idx, _mm256_set1_epi32(3));
  _mm512_mask_i32scatter_pd(b, m, i3, v.x.v, 8);
  _mm512_mask_i32scatter_pd(b + 1, m, i3, v.y.v, 8);
  _mm512_mask_i32scatter_pd(b + 2, m, i3, v.z.v, 8);
}
[[gnu::always_inline]] inline __m256i gather_index(const Index* base, __m256i idx) {
  static_assert(sizeof(Index) == 4, "pair indices are 32-bit");
  return _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), reinterpret_cast<const int*>(base), idx,
                                     _mm256_set1_epi32(-1), 4);
}

/// The first sweep over the eight consecutive listed pairs k..k+7: appends the touching ones
/// (|x_j - x_i|^2 < (R_i + R_j)^2, the scalar test) to out[n_touch..] and returns the mask of
/// the pairs that are apart but were in contact: their histories are to be reset, and their
/// forces and lever arms are zeroed here (all eight: the contact sweep rewrites the touching
/// ones). A pair out of contact before has a zero force and arm already, so when no pair of
/// the eight left contact nothing is stored (the engine keeps that invariant from each build).
[[gnu::always_inline]] inline unsigned sweep8(std::size_t k, const Vec3* x, const Index* i,
                                              const Index* j, const double* rsum, Vec3* f, Vec3* arm,
                                              const std::uint8_t* active, const Touching& out,
                                              std::size_t& n_touch) {
  const __m256i ia = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(i + k));
  const __m256i ib = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(j + k));
  const V3 d = gather3(x, ib) - gather3(x, ia);
  const R rs{_mm512_loadu_pd(rsum + k)};
  const M m = lt(squared_norm(d), rs * rs);
  const __m256i kv = _mm256_add_epi32(_mm256_set1_epi32(int(k)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  // compress in registers, store all eight slots: the slots past the touching ones are slack
  const std::size_t n = n_touch;
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.k + n), _mm256_maskz_compress_epi32(m, kv));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.i + n), _mm256_maskz_compress_epi32(m, ia));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out.j + n), _mm256_maskz_compress_epi32(m, ib));
  _mm512_storeu_pd(out.dx + n, _mm512_maskz_compress_pd(m, d.x.v));
  _mm512_storeu_pd(out.dy + n, _mm512_maskz_compress_pd(m, d.y.v));
  _mm512_storeu_pd(out.dz + n, _mm512_maskz_compress_pd(m, d.z.v));
  n_touch = n + std::size_t(__builtin_popcount(m));
  const __m128i act = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(active + k));
  const unsigned reset = unsigned(_mm_test_epi8_mask(act, act) & 0xFF) & unsigned(M(~m));
  if (reset != 0) {  // a pair out of contact since the last step: zero its force and arm
    const __m512d z = _mm512_setzero_pd();
    double* fk = f[k].data();
    double* ak = arm[k].data();
    for (int c = 0; c < 3; ++c) {
      _mm512_storeu_pd(fk + 8 * c, z);
      _mm512_storeu_pd(ak + 8 * c, z);
    }
  }
  return reset;
}

#endif  // DEM_HAVE_LANES

}  // namespace dem::lanes
