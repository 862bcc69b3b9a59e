// The lane primitives every kernel file shares (simd/kernels.cpp, simd/paper_kernels.cpp): the
// register types, selects, Vec3 in three registers, and the indexed loads and stores of a batch.
// A Highway "-inl" header: each kernel file re-includes it once per target (foreach_target.h),
// so it has a toggled guard instead of #pragma once.
#if defined(DEM_SIMD_LANES_INL_HPP_) == defined(HWY_TARGET_TOGGLE)
#ifdef DEM_SIMD_LANES_INL_HPP_
#undef DEM_SIMD_LANES_INL_HPP_
#else
#define DEM_SIMD_LANES_INL_HPP_
#endif

#include <hwy/highway.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "core/cbrt.hpp"
#include "simd/dispatch.hpp"

HWY_BEFORE_NAMESPACE();
namespace dem::simd::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using D = hn::ScalableTag<double>;
using V = hn::Vec<D>;
using M = hn::Mask<D>;
constexpr std::size_t kN = hn::MaxLanes(D());
static_assert(kN <= std::size_t(kMaxWidth), "a batch is at most kMaxWidth lanes");

HWY_INLINE V splat(double x) { return hn::Set(D(), x); }
HWY_INLINE V zero() { return hn::Zero(D()); }
HWY_INLINE V sqrt(V a) { return hn::Sqrt(a); }
/// max(a, b) as std::max(a, b) does it: a unless a < b.
HWY_INLINE V max(V a, V b) { return hn::IfThenElse(hn::Lt(a, b), b, a); }
/// m ? a : b per lane.
HWY_INLINE V select(M m, V a, V b) { return hn::IfThenElse(m, a, b); }
HWY_INLINE bool any(M m) { return !hn::AllFalse(D(), m); }
HWY_INLINE unsigned bits(M m) {
#if HWY_TARGET == HWY_AVX3
  return unsigned(m.raw);
#else
  std::uint8_t b[8] = {};
  hn::StoreMaskBits(D(), m, b);
  return unsigned(b[0]);
#endif
}

/// dem::cbrt (core/cbrt.hpp) per lane, the same bits, for the lanes holding a positive normal
/// double; `other` gets the lanes that do not (zero, subnormal, negative, infinite, NaN), whose
/// result here is meaningless: the caller takes dem::cbrt for those. frexp and ldexp are exact
/// bit moves for such lanes (the root's exponent third q is within -341..341, 2^q normal); the
/// exponent, its third and its remainder are exact in doubles (|xe| <= 1024, so trunc(xe / 3) is
/// C's xe / 3). Integers go to and from doubles through 2^52 (k + 2^52 has k in its low bits):
/// only logical shifts and double compares, which AVX2 has for 64-bit lanes.
HWY_INLINE V cbrt(V x, M& other) {
  const hn::RebindToUnsigned<D> du;
  using VU = hn::Vec<decltype(du)>;
  const V two52 = splat(4503599627370496.0);  // 2^52
  const VU xb = hn::BitCast(du, x);
  // the biased exponent with the sign bit above it (0..4095), as a double
  const V eb = hn::BitCast(D(), hn::Or(hn::ShiftRight<52>(xb), hn::BitCast(du, two52))) - two52;
  other = hn::Or(hn::Eq(eb, zero()), hn::Gt(eb, splat(2046.0)));
  const V xm = hn::BitCast(D(), hn::Or(hn::And(xb, hn::Set(du, 0x000FFFFFFFFFFFFFull)), hn::Set(du, 1022ull << 52)));
  const V xe = eb - splat(1022.0);
  const V q = hn::Trunc(xe / splat(3.0));
  const V r = xe - splat(3.0) * q;  // xe % 3, in -2..2
  const V factor = select(hn::Eq(r, splat(-2.0)), splat(1.0 / kSqrCbrt2),
                          select(hn::Eq(r, splat(-1.0)), splat(1.0 / kCbrt2),
                                 select(hn::Eq(r, zero()), splat(1.0),
                                        select(hn::Eq(r, splat(1.0)), splat(kCbrt2), splat(kSqrCbrt2)))));
  V ym;
  DEM_CBRT_CORE(V, splat, xm, factor, ym);
  // ldexp(ym, q): 2^q from its biased exponent q + 1023 (0 in the lanes of `other`)
  const VU qb = hn::BitCast(du, select(other, zero(), q) + splat(1023.0) + two52);
  return ym * hn::BitCast(D(), hn::ShiftLeft<52>(qb));
}

struct V3 {
  V x, y, z;
};
HWY_INLINE V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
HWY_INLINE V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
HWY_INLINE V3 operator*(V s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
HWY_INLINE V3 operator*(const V3& a, V s) { return {a.x * s, a.y * s, a.z * s}; }
/// Eigen's order for a 3-vector: (x0 y0 + x1 y1) + x2 y2.
HWY_INLINE V dot(const V3& a, const V3& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
HWY_INLINE V squared_norm(const V3& a) { return dot(a, a); }
HWY_INLINE V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
HWY_INLINE V3 select(M m, const V3& a, const V3& b) {
  return {select(m, a.x, b.x), select(m, a.y, b.y), select(m, a.z, b.z)};
}
HWY_INLINE V3 zero3() { return {zero(), zero(), zero()}; }

/// kN consecutive Vec3 (3 doubles each) from base, split into their components.
HWY_INLINE V3 load_rows(const double* base) {
  V3 r;
  hn::LoadInterleaved3(D(), base, r.x, r.y, r.z);
  return r;
}
HWY_INLINE void store_rows(const V3& v, double* base) { hn::StoreInterleaved3(v.x, v.y, v.z, D(), base); }

// Per-lane access to indexed elements. The indices of a batch are in memory (the touching
// list, the pair list, the die's candidates), so each lane is one load and the registers are
// assembled by shuffles: on Zen 5 that is ~2.6x faster than the hardware gather (vgatherdpd:
// 11.3 vs 4.3 ns for eight Vec3, 4.8 vs 1.7 ns for eight doubles; vscatterdpd 12.4 vs 3.9 ns),
// and a pass through a stack array (the portable form below) cost the pair pass 40 % of its
// speed against these shuffles (bench_dense, one thread). Highway 1.0.3 has no shuffle-based
// indexed load, so AVX-512 and AVX2 have their own; the others take the portable form. The
// bits are the elements', whichever way they are moved.
#if HWY_TARGET == HWY_AVX3

/// base[id[l]] per lane.
template <class I>
HWY_INLINE V load_idx(const double* base, const I* id, std::ptrdiff_t stride = 1) {
  const __m128d a0 = _mm_loadh_pd(_mm_load_sd(base + stride * id[0]), base + stride * id[1]);
  const __m128d a1 = _mm_loadh_pd(_mm_load_sd(base + stride * id[2]), base + stride * id[3]);
  const __m128d a2 = _mm_loadh_pd(_mm_load_sd(base + stride * id[4]), base + stride * id[5]);
  const __m128d a3 = _mm_loadh_pd(_mm_load_sd(base + stride * id[6]), base + stride * id[7]);
  const __m256d lo = _mm256_insertf128_pd(_mm256_castpd128_pd256(a0), a1, 1);
  const __m256d hi = _mm256_insertf128_pd(_mm256_castpd128_pd256(a2), a3, 1);
  return V{_mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1)};
}
/// The Vec3 base[id[l]] per lane (3 doubles each): eight masked 256-bit loads (the fourth
/// double is masked off, so the last element of an array is read safely), an 8x4 transpose.
template <class I>
HWY_INLINE V3 load_idx3(const double* b, const I* id, std::ptrdiff_t stride = 3) {
  auto row = [&](int l) { return _mm256_maskz_loadu_pd(0x7, b + stride * std::ptrdiff_t(id[l])); };
  // t0 = rows 0|2, t1 = 1|3, t2 = 4|6, t3 = 5|7
  const __m512d t0 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(0)), row(2), 1);
  const __m512d t1 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(1)), row(3), 1);
  const __m512d t2 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(4)), row(6), 1);
  const __m512d t3 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(5)), row(7), 1);
  // u0 = x0 x1 z0 z1 x2 x3 z2 z3, u1 = the y (and the masked fourth), u2, u3 the same for 4..7
  const __m512d u0 = _mm512_unpacklo_pd(t0, t1), u1 = _mm512_unpackhi_pd(t0, t1);
  const __m512d u2 = _mm512_unpacklo_pd(t2, t3), u3 = _mm512_unpackhi_pd(t2, t3);
  return {V{_mm512_shuffle_f64x2(u0, u2, 0x88)}, V{_mm512_shuffle_f64x2(u1, u3, 0x88)},
          V{_mm512_shuffle_f64x2(u0, u2, 0xDD)}};
}
/// Lane l of v to base[id[l]] for the lanes in mask, in lane order (a repeated index keeps
/// the last lane's value): the transpose back, per lane in the mask two plain stores (x y, z).
template <class I>
HWY_INLINE void store_idx3(const V3& v, double* b, const I* id, unsigned mask = 0xFFu,
                            std::ptrdiff_t stride = 3) {
  const __m512i pairs = _mm512_setr_epi64(0, 1, 4, 5, 2, 3, 6, 7);
  // u0 = x0 x1 z0 z1 x2 x3 z2 z3 (u2 for lanes 4..7), u1 = y0 y1 y0 y1 y2 y3 y2 y3 (u3)
  const __m512d u0 = _mm512_permutexvar_pd(pairs, _mm512_shuffle_f64x2(v.x.raw, v.z.raw, 0x44));
  const __m512d u2 = _mm512_permutexvar_pd(pairs, _mm512_shuffle_f64x2(v.x.raw, v.z.raw, 0xEE));
  const __m512d u1 = _mm512_permutexvar_pd(_mm512_setr_epi64(0, 1, 0, 1, 2, 3, 2, 3), v.y.raw);
  const __m512d u3 = _mm512_permutexvar_pd(_mm512_setr_epi64(4, 5, 4, 5, 6, 7, 6, 7), v.y.raw);
  // t0 = rows 0|2, t1 = 1|3, t2 = 4|6, t3 = 5|7 (x y z and a fourth that is not stored)
  const __m512d t0 = _mm512_unpacklo_pd(u0, u1), t1 = _mm512_unpackhi_pd(u0, u1);
  const __m512d t2 = _mm512_unpacklo_pd(u2, u3), t3 = _mm512_unpackhi_pd(u2, u3);
  auto put = [&](int l, __m256d r) {
    if (!((mask >> l) & 1u)) return;
    double* at = b + stride * std::ptrdiff_t(id[l]);
    _mm_storeu_pd(at, _mm256_castpd256_pd128(r));
    _mm_store_sd(at + 2, _mm256_extractf128_pd(r, 1));
  };
  put(0, _mm512_extractf64x4_pd(t0, 0));
  put(1, _mm512_extractf64x4_pd(t1, 0));
  put(2, _mm512_extractf64x4_pd(t0, 1));
  put(3, _mm512_extractf64x4_pd(t1, 1));
  put(4, _mm512_extractf64x4_pd(t2, 0));
  put(5, _mm512_extractf64x4_pd(t3, 0));
  put(6, _mm512_extractf64x4_pd(t2, 1));
  put(7, _mm512_extractf64x4_pd(t3, 1));
}

#elif HWY_TARGET == HWY_AVX2

template <class I>
HWY_INLINE V load_idx(const double* base, const I* id, std::ptrdiff_t stride = 1) {
  const __m128d a0 = _mm_loadh_pd(_mm_load_sd(base + stride * id[0]), base + stride * id[1]);
  const __m128d a1 = _mm_loadh_pd(_mm_load_sd(base + stride * id[2]), base + stride * id[3]);
  return V{_mm256_insertf128_pd(_mm256_castpd128_pd256(a0), a1, 1)};
}
/// Four masked 256-bit loads (the fourth double masked off) and a 4x4 transpose.
template <class I>
HWY_INLINE V3 load_idx3(const double* b, const I* id, std::ptrdiff_t stride = 3) {
  const __m256i m3 = _mm256_setr_epi64x(-1, -1, -1, 0);
  auto row = [&](int l) { return _mm256_maskload_pd(b + stride * std::ptrdiff_t(id[l]), m3); };
  const __m256d r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);  // x0 x1 z0 z1 | y0 y1 .
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  return {V{_mm256_permute2f128_pd(t0, t2, 0x20)}, V{_mm256_permute2f128_pd(t1, t3, 0x20)},
          V{_mm256_permute2f128_pd(t0, t2, 0x31)}};
}
template <class I>
HWY_INLINE void store_idx3(const V3& v, double* b, const I* id, unsigned mask = 0xFFu,
                            std::ptrdiff_t stride = 3) {
  const __m256d xz0 = _mm256_permute2f128_pd(v.x.raw, v.z.raw, 0x20);  // x0 x1 z0 z1
  const __m256d xz1 = _mm256_permute2f128_pd(v.x.raw, v.z.raw, 0x31);  // x2 x3 z2 z3
  const __m256d yy0 = _mm256_permute2f128_pd(v.y.raw, v.y.raw, 0x00);  // y0 y1 y0 y1
  const __m256d yy1 = _mm256_permute2f128_pd(v.y.raw, v.y.raw, 0x11);  // y2 y3 y2 y3
  // rows: x y z (and a fourth that is not stored)
  const __m256d r0 = _mm256_unpacklo_pd(xz0, yy0), r1 = _mm256_unpackhi_pd(xz0, yy0);
  const __m256d r2 = _mm256_unpacklo_pd(xz1, yy1), r3 = _mm256_unpackhi_pd(xz1, yy1);
  // per lane in the mask: x y as one 128-bit store, z as one double (plain stores: a masked
  // 256-bit store, vmaskmovpd, costs several times more on AMD's cores)
  auto put = [&](int l, __m256d r) {
    if (!((mask >> l) & 1u)) return;
    double* at = b + stride * std::ptrdiff_t(id[l]);
    _mm_storeu_pd(at, _mm256_castpd256_pd128(r));
    _mm_store_sd(at + 2, _mm256_extractf128_pd(r, 1));
  };
  put(0, r0);
  put(1, r1);
  put(2, r2);
  put(3, r3);
}

#else

/// base[id[l]] per lane.
template <class I>
HWY_INLINE V load_idx(const double* base, const I* id, std::ptrdiff_t stride = 1) {
  HWY_ALIGN double a[kN];
  for (std::size_t l = 0; l < kN; ++l) a[l] = base[stride * std::ptrdiff_t(id[l])];
  return hn::Load(D(), a);
}
/// The Vec3 base[id[l]] per lane (3 doubles each).
template <class I>
HWY_INLINE V3 load_idx3(const double* base, const I* id, std::ptrdiff_t stride = 3) {
  HWY_ALIGN double a[3 * kN];
  for (std::size_t l = 0; l < kN; ++l) std::memcpy(a + 3 * l, base + stride * std::ptrdiff_t(id[l]), 3 * sizeof(double));
  return load_rows(a);
}
/// Lane l of v to base[id[l]] for the lanes in mask, in lane order (a repeated index keeps
/// the last lane's value).
template <class I>
HWY_INLINE void store_idx3(const V3& v, double* base, const I* id, unsigned mask = 0xFFu,
                            std::ptrdiff_t stride = 3) {
  HWY_ALIGN double a[3 * kN];
  store_rows(v, a);
  for (std::size_t l = 0; l < kN; ++l)
    if ((mask >> l) & 1u) std::memcpy(base + stride * std::ptrdiff_t(id[l]), a + 3 * l, 3 * sizeof(double));
}

#endif

/// Bit l set where flags[l] is not zero, l < kN: one load of the kN bytes, each byte's "not
/// zero" folded into its low bit, the low bits gathered into the top byte by a multiplication
/// (the byte l's bit lands at bit 56 + l: no two products overlap, nothing carries).
HWY_INLINE unsigned nonzero_bits(const std::uint8_t* flags) {
  std::uint64_t w = 0;
  std::memcpy(&w, flags, kN);
  w |= w >> 4;
  w |= w >> 2;
  w |= w >> 1;
  return unsigned(((w & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56);
}

// ---- the first sweep's pieces -------------------------------------------------------------------

/// The touching pairs of the batch k..k+kN-1 (bits of touch), with their particles and d, stored
/// to out from slot n on, compressed; every slot of the batch is written (those past the
/// touching ones are slack). Returns the new count. kk: the batch's pair indices where they
/// are not k..k+kN-1 (a sweep of the tight list).
HWY_INLINE std::size_t put_touching(const Touching& out, std::size_t n, std::size_t k, const Index* ia,
                                    const Index* ib, const V3& d, unsigned touch, const Index* kk = nullptr) {
#if HWY_TARGET == HWY_AVX3
  const __mmask8 m = __mmask8(touch);
  const __m256i kv = kk ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kk))
                        : _mm256_add_epi32(_mm256_set1_epi32(int(k)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  auto put_i = [&](Index* to, __m256i v) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + n), _mm256_maskz_compress_epi32(m, v));
  };
  put_i(out.k, kv);
  put_i(out.i, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ia)));
  put_i(out.j, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ib)));
  _mm512_storeu_pd(out.dx + n, _mm512_maskz_compress_pd(m, d.x.raw));
  _mm512_storeu_pd(out.dy + n, _mm512_maskz_compress_pd(m, d.y.raw));
  _mm512_storeu_pd(out.dz + n, _mm512_maskz_compress_pd(m, d.z.raw));
  return n + std::size_t(__builtin_popcount(touch));
#elif HWY_TARGET == HWY_AVX2
  // a left-pack by table: per 4-bit mask, the source lane of each packed slot (as 32-bit lanes
  // for the doubles, two a lane; slots past the touching ones repeat lane 0: slack)
  struct PackTables {
    alignas(32) std::int32_t d[16][8];
    alignas(32) std::int32_t i[16][8];
  };
  static constexpr PackTables kPack = [] {
    PackTables t{};
    for (int m = 0; m < 16; ++m) {
      int slot = 0;
      for (int l = 0; l < 4; ++l) {
        if (!((m >> l) & 1)) continue;
        t.d[m][2 * slot] = 2 * l;
        t.d[m][2 * slot + 1] = 2 * l + 1;
        t.i[m][slot] = l;
        ++slot;
      }
      for (int q = slot; q < 4; ++q) t.d[m][2 * q + 1] = 1;  // lane 0's two halves
    }
    return t;
  }();
  const __m256i pd = _mm256_load_si256(reinterpret_cast<const __m256i*>(kPack.d[touch & 0xFu]));
  const __m256i pi = _mm256_load_si256(reinterpret_cast<const __m256i*>(kPack.i[touch & 0xFu]));
  auto put_d = [&](double* to, __m256d v) {
    _mm256_storeu_pd(to + n, _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), pd)));
  };
  auto put_i = [&](Index* to, __m128i v) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(to + n),
                     _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(_mm256_castsi128_si256(v), pi)));
  };
  put_i(out.k, kk ? _mm_loadu_si128(reinterpret_cast<const __m128i*>(kk))
                  : _mm_add_epi32(_mm_set1_epi32(int(k)), _mm_setr_epi32(0, 1, 2, 3)));
  put_i(out.i, _mm_loadu_si128(reinterpret_cast<const __m128i*>(ia)));
  put_i(out.j, _mm_loadu_si128(reinterpret_cast<const __m128i*>(ib)));
  put_d(out.dx, d.x.raw);
  put_d(out.dy, d.y.raw);
  put_d(out.dz, d.z.raw);
  return n + std::size_t(__builtin_popcount(touch & 0xFu));
#else
  HWY_ALIGN double dx[kN], dy[kN], dz[kN];
  hn::Store(d.x, D(), dx);
  hn::Store(d.y, D(), dy);
  hn::Store(d.z, D(), dz);
  for (std::size_t l = 0; l < kN; ++l) {  // every slot written, the cursor moves on touch
    out.k[n] = kk ? kk[l] : Index(k + l);
    out.i[n] = ia[l];
    out.j[n] = ib[l];
    out.dx[n] = dx[l];
    out.dy[n] = dy[l];
    out.dz[n] = dz[l];
    n += (touch >> l) & 1u;
  }
  return n;
#endif
}

/// The scalar tail's test of pair k, the same bits: appended to out at slot n, as pair kk,
/// when it touches.
HWY_INLINE bool touching_one(const Touching& out, std::size_t n, std::size_t k, const double* x,
                             const PairArrays& list, Index kk) {
  const double* xa = x + 3 * std::ptrdiff_t(list.i[k]);
  const double* xb = x + 3 * std::ptrdiff_t(list.j[k]);
  const double dx = xb[0] - xa[0], dy = xb[1] - xa[1], dz = xb[2] - xa[2];
  if (!((dx * dx + dy * dy) + dz * dz < list.rsum[k] * list.rsum[k])) return false;
  out.k[n] = kk;
  out.i[n] = list.i[k];
  out.j[n] = list.j[k];
  out.dx[n] = dx;
  out.dy[n] = dy;
  out.dz[n] = dz;
  return true;
}

// ---- pieces of the contact laws ----------------------------------------------------------------

/// sphere_sphere's normal and overlap from d = x_j - x_i: n = d/|d| (+z for coincident centres).
struct PairGeometry {
  V3 n;
  V delta;
};
HWY_INLINE PairGeometry sphere_sphere(const V3& d, V ri, V rj) {
  const V dist = sqrt(squared_norm(d));
  const V3 n = select(hn::Gt(dist, splat(0)), V3{d.x / dist, d.y / dist, d.z / dist},
                      V3{splat(0), splat(0), splat(1)});
  return {n, ri + rj - dist};
}

/// sphere_inner_cylinder (the die at rest): the distance from the axis, the normal (+x on the
/// axis) and the overlap with the cylinder of radius rc.
struct DieGeometry {
  V rho;
  M off_axis;
  V3 n;
  V delta;
};
HWY_INLINE DieGeometry inner_cylinder(const V3& x, V r, double rc) {
  const V rho = sqrt(x.x * x.x + x.y * x.y);
  const M off_axis = hn::Gt(rho, splat(0));
  const V3 n = select(off_axis, V3{x.x / rho, x.y / rho, splat(0)}, V3{splat(1), splat(0), splat(0)});
  return {rho, off_axis, n, hn::Neg((splat(rc) - rho) - r)};
}

/// detail::rotate_into_plane, per lane. The root branch (a normal that turned by more than
/// ~0.2 degrees in a step) is computed only when a lane takes it.
HWY_INLINE V3 rotate_into_plane(const V3& s, const V3& n) {
  const V len2 = squared_norm(s);
  const V sn = dot(s, n);
  const V3 p = s - sn * n;
  const V x = sn * sn / len2;
  const V3 by_series = p * (splat(1) + x * (splat(0.5) + splat(0.375) * x));
  const M series = hn::Lt(x, splat(1e-5));  // false where len2 = 0 (x is NaN)
  if (hn::AllTrue(D(), series)) return by_series;
  const M kept = hn::Eq(len2, splat(0));
  V3 rest = zero3();
  if (!hn::AllTrue(D(), hn::Or(kept, series))) {
    const V p2 = squared_norm(p);
    const V3 by_root = p * sqrt(len2 / p2);
    rest = select(hn::Le(p2, splat(1e-30) * len2), zero3(), by_root);
  }
  return select(kept, s, select(series, by_series, rest));
}

/// NormalHertz::eval, per lane: the contact radius a and F_n = max(F_e + F_d, 0), Tsuji's
/// dashpot on the pair's m*.
HWY_INLINE void hertz_normal(V delta, V r_star, V m_star, V vn, double e_star_s, double beta, V& fn, V& a) {
  const V e_star = splat(e_star_s);
  a = sqrt(r_star * delta);
  const V fe = splat(4.0 / 3.0) * e_star * a * delta;
  const V fd = splat(1.8257418583505538) * splat(beta) * sqrt(splat(2.0) * e_star * a * m_star) * vn;
  fn = max(fe + fd, splat(0));
}

/// TangentialMindlinPaper::eval, per lane: from the stored xi, the sliding velocity and the
/// normal law's F_n and contact radius a to the tangential force on i and the new xi.
HWY_INLINE void mindlin_paper(const V3& n, const V3& vt, const V3& xi_old, V fn, V a, double mu, double g_star,
                              double dt, V3& ft, V3& xi_new) {
  const V3 xi = rotate_into_plane(xi_old, n) + vt * splat(dt);
  const V fmax = splat(mu) * fn;
  const M none = hn::Or(hn::Le(fmax, splat(0)), hn::Le(a, splat(0)));
  const V len2 = squared_norm(xi);
  const M zero_len = hn::Eq(len2, splat(0));
  const V len = sqrt(len2);
  const V u = len * (splat(16.0) * splat(g_star) * a) / (splat(3.0) * fmax);
  const M slide = hn::Ge(u, splat(1));
  const M live = hn::Not(hn::Or(none, zero_len));
  const V inv_len = splat(1) / len;
  const V c_slide = hn::Neg(fmax) * inv_len;
  V c_stick = c_slide;  // each branch's long-latency part only when a lane takes it
  if (any(hn::AndNot(slide, live))) {
    const V s = splat(1) - u;
    c_stick = hn::Neg(fmax) * (splat(1) - s * sqrt(s)) * inv_len;
  }
  V3 xi_slide = xi;
  if (any(hn::And(live, slide))) xi_slide = xi * (splat(1) / u);
  const V3 ft_live = select(slide, c_slide, c_stick) * xi;
  ft = select(hn::Or(none, zero_len), zero3(), ft_live);
  xi_new = select(none, zero3(), select(hn::AndNot(zero_len, slide), xi_slide, xi));
}

/// TangentialMindlinIncremental::eval, per lane: the stored force turned into the contact plane,
/// less 8 G* a dt v_t, capped at mu F_n; the new force is the history.
HWY_INLINE void mindlin_incremental(const V3& n, const V3& vt, const V3& ft_old, V fn, V a, double mu, double g_star,
                                    double dt, V3& ft, V3& ft_new) {
  ft = rotate_into_plane(ft_old, n) - (splat(8.0) * splat(g_star) * a * splat(dt)) * vt;
  const V fmax = splat(mu) * fn;
  const V len2 = squared_norm(ft);
  const M over = hn::Gt(len2, fmax * fmax);  // then len2 > 0
  if (any(over)) ft = select(over, ft * (fmax / sqrt(len2)), ft);
  ft_new = ft;
}

}  // namespace dem::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#endif  // the toggled guard
