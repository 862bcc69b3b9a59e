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
#include <cstddef>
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

// Per-lane access to indexed elements. The indices of a batch are in memory (the touching
// list, the pair list, the wall candidates), so each lane is one scalar or 256-bit load and the
// registers are assembled by shuffles: on this core (Zen 5) that is ~2.6x faster than the
// hardware gather (vgatherdpd: 11.3 vs 4.3 ns for eight Vec3, 4.8 vs 1.7 ns for eight doubles;
// vscatterdpd: 12.4 vs 3.9 ns for eight Vec3, measured in isolation). The bits are the
// elements', whichever way they are moved.

/// base[id[l]] per lane.
[[gnu::always_inline]] inline R load8(const double* base, const Index* id) {
  const __m128d a0 = _mm_loadh_pd(_mm_load_sd(base + id[0]), base + id[1]);
  const __m128d a1 = _mm_loadh_pd(_mm_load_sd(base + id[2]), base + id[3]);
  const __m128d a2 = _mm_loadh_pd(_mm_load_sd(base + id[4]), base + id[5]);
  const __m128d a3 = _mm_loadh_pd(_mm_load_sd(base + id[6]), base + id[7]);
  const __m256d lo = _mm256_insertf128_pd(_mm256_zextpd128_pd256(a0), a1, 1);
  const __m256d hi = _mm256_insertf128_pd(_mm256_zextpd128_pd256(a2), a3, 1);
  return {_mm512_maskz_insertf64x4(0xFF, _mm512_castpd256_pd512(lo), hi, 1)};
}
/// The Vec3 base[id[l]] per lane (three packed doubles each): eight masked 256-bit loads
/// (the fourth double is masked off, so the last element of an array is read safely) and an
/// 8x4 transpose.
[[gnu::always_inline]] inline V3 load8(const Vec3* base, const Index* id) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  const double* b = base->data();
  auto row = [&](int l) { return _mm256_maskz_loadu_pd(0x7, b + 3 * std::ptrdiff_t(id[l])); };
  // t0 = rows 0|2, t1 = 1|3, t2 = 4|6, t3 = 5|7
  const __m512d t0 = _mm512_maskz_insertf64x4(0xFF, _mm512_castpd256_pd512(row(0)), row(2), 1);
  const __m512d t1 = _mm512_maskz_insertf64x4(0xFF, _mm512_castpd256_pd512(row(1)), row(3), 1);
  const __m512d t2 = _mm512_maskz_insertf64x4(0xFF, _mm512_castpd256_pd512(row(4)), row(6), 1);
  const __m512d t3 = _mm512_maskz_insertf64x4(0xFF, _mm512_castpd256_pd512(row(5)), row(7), 1);
  // u0 = x0 x1 z0 z1 x2 x3 z2 z3, u1 = the y (and the masked fourth), u2, u3 the same for 4..7
  const __m512d u0 = _mm512_maskz_unpacklo_pd(0xFF, t0, t1), u1 = _mm512_maskz_unpackhi_pd(0xFF, t0, t1);
  const __m512d u2 = _mm512_maskz_unpacklo_pd(0xFF, t2, t3), u3 = _mm512_maskz_unpackhi_pd(0xFF, t2, t3);
  return {{_mm512_maskz_shuffle_f64x2(0xFF, u0, u2, 0x88)}, {_mm512_maskz_shuffle_f64x2(0xFF, u1, u3, 0x88)},
          {_mm512_maskz_shuffle_f64x2(0xFF, u0, u2, 0xDD)}};
}
/// Store lane l of v at base[id[l]] for the lanes in m, in lane order (a repeated index keeps
/// the last lane's value, as a scatter does): the transpose back and eight masked 256-bit
/// stores of three doubles each.
[[gnu::always_inline]] inline void store8(Vec3* base, const Index* id, const V3& v, M m = 0xFF) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  double* b = base->data();
  const __m512i pairs = _mm512_setr_epi64(0, 1, 4, 5, 2, 3, 6, 7);
  // u0 = x0 x1 z0 z1 x2 x3 z2 z3 (u2 for lanes 4..7), u1 = y0 y1 y0 y1 y2 y3 y2 y3 (u3)
  const __m512d u0 = _mm512_maskz_permutexvar_pd(0xFF, pairs, _mm512_maskz_shuffle_f64x2(0xFF, v.x.v, v.z.v, 0x44));
  const __m512d u2 = _mm512_maskz_permutexvar_pd(0xFF, pairs, _mm512_maskz_shuffle_f64x2(0xFF, v.x.v, v.z.v, 0xEE));
  const __m512d u1 = _mm512_maskz_permutexvar_pd(0xFF, _mm512_setr_epi64(0, 1, 0, 1, 2, 3, 2, 3), v.y.v);
  const __m512d u3 = _mm512_maskz_permutexvar_pd(0xFF, _mm512_setr_epi64(4, 5, 4, 5, 6, 7, 6, 7), v.y.v);
  // t0 = rows 0|2, t1 = 1|3, t2 = 4|6, t3 = 5|7 (x y z and a fourth that is not stored)
  const __m512d t0 = _mm512_maskz_unpacklo_pd(0xFF, u0, u1), t1 = _mm512_maskz_unpackhi_pd(0xFF, u0, u1);
  const __m512d t2 = _mm512_maskz_unpacklo_pd(0xFF, u2, u3), t3 = _mm512_maskz_unpackhi_pd(0xFF, u2, u3);
  auto put = [&](int l, __m256d r) {
    _mm256_mask_storeu_pd(b + 3 * std::ptrdiff_t(id[l]), __mmask8(((m >> l) & 1u) ? 0x7 : 0), r);
  };
  put(0, _mm512_maskz_extractf64x4_pd(0xF, t0, 0));
  put(1, _mm512_maskz_extractf64x4_pd(0xF, t1, 0));
  put(2, _mm512_maskz_extractf64x4_pd(0xF, t0, 1));
  put(3, _mm512_maskz_extractf64x4_pd(0xF, t1, 1));
  put(4, _mm512_maskz_extractf64x4_pd(0xF, t2, 0));
  put(5, _mm512_maskz_extractf64x4_pd(0xF, t3, 0));
  put(6, _mm512_maskz_extractf64x4_pd(0xF, t2, 1));
  put(7, _mm512_maskz_extractf64x4_pd(0xF, t3, 1));
}
/// The lane indices 0..7, for a batch of eight consecutive elements.
inline constexpr Index kIota[kWidth] = {0, 1, 2, 3, 4, 5, 6, 7};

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
  const V3 d = load8(x, j + k) - load8(x, i + k);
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
