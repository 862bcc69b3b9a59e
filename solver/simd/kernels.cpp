// The lane kernels of simd/dispatch.hpp, compiled once per x86-64 target by Google Highway
// (foreach_target.h re-includes this file for AVX-512, AVX2, SSE4 and the baseline) and chosen
// at run time (HWY_DYNAMIC_DISPATCH).
//
// A lane performs, per contact or particle, exactly the IEEE operations of the scalar law in
// the same order (sqrt and division are correctly rounded on every target; -ffp-contract=off
// keeps products and sums apart, also where a target has FMA) and replaces each branch by
// computing both sides and selecting. So an element gets the same bits in any lane of any
// target as in the scalar law — which matters because the split of a thread's block into full
// batches and a scalar tail depends on the thread count and on the target's width.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "simd/kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cmath>
#include <cstring>

#include "contact/rolling_friction.hpp"
#include "integrate/kick.hpp"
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
HWY_INLINE V load_idx(const double* base, const Index* id) {
  const __m128d a0 = _mm_loadh_pd(_mm_load_sd(base + id[0]), base + id[1]);
  const __m128d a1 = _mm_loadh_pd(_mm_load_sd(base + id[2]), base + id[3]);
  const __m128d a2 = _mm_loadh_pd(_mm_load_sd(base + id[4]), base + id[5]);
  const __m128d a3 = _mm_loadh_pd(_mm_load_sd(base + id[6]), base + id[7]);
  const __m256d lo = _mm256_insertf128_pd(_mm256_castpd128_pd256(a0), a1, 1);
  const __m256d hi = _mm256_insertf128_pd(_mm256_castpd128_pd256(a2), a3, 1);
  return V{_mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1)};
}
/// The Vec3 base[id[l]] per lane (3 doubles each): eight masked 256-bit loads (the fourth
/// double is masked off, so the last element of an array is read safely), an 8x4 transpose.
HWY_INLINE V3 load_idx3(const double* b, const Index* id) {
  auto row = [&](int l) { return _mm256_maskz_loadu_pd(0x7, b + 3 * std::ptrdiff_t(id[l])); };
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
/// the last lane's value): the transpose back, eight masked stores of three doubles.
HWY_INLINE void store_idx3(const V3& v, double* b, const Index* id, unsigned mask = 0xFFu) {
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
    _mm256_mask_storeu_pd(b + 3 * std::ptrdiff_t(id[l]), __mmask8(((mask >> l) & 1u) ? 0x7 : 0), r);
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

HWY_INLINE V load_idx(const double* base, const Index* id) {
  const __m128d a0 = _mm_loadh_pd(_mm_load_sd(base + id[0]), base + id[1]);
  const __m128d a1 = _mm_loadh_pd(_mm_load_sd(base + id[2]), base + id[3]);
  return V{_mm256_insertf128_pd(_mm256_castpd128_pd256(a0), a1, 1)};
}
/// Four masked 256-bit loads (the fourth double masked off) and a 4x4 transpose.
HWY_INLINE V3 load_idx3(const double* b, const Index* id) {
  const __m256i m3 = _mm256_setr_epi64x(-1, -1, -1, 0);
  auto row = [&](int l) { return _mm256_maskload_pd(b + 3 * std::ptrdiff_t(id[l]), m3); };
  const __m256d r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);  // x0 x1 z0 z1 | y0 y1 .
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  return {V{_mm256_permute2f128_pd(t0, t2, 0x20)}, V{_mm256_permute2f128_pd(t1, t3, 0x20)},
          V{_mm256_permute2f128_pd(t0, t2, 0x31)}};
}
HWY_INLINE void store_idx3(const V3& v, double* b, const Index* id, unsigned mask = 0xFFu) {
  const __m256d xz0 = _mm256_permute2f128_pd(v.x.raw, v.z.raw, 0x20);  // x0 x1 z0 z1
  const __m256d xz1 = _mm256_permute2f128_pd(v.x.raw, v.z.raw, 0x31);  // x2 x3 z2 z3
  const __m256d yy0 = _mm256_permute2f128_pd(v.y.raw, v.y.raw, 0x00);  // y0 y1 y0 y1
  const __m256d yy1 = _mm256_permute2f128_pd(v.y.raw, v.y.raw, 0x11);  // y2 y3 y2 y3
  // rows: x y z (and a fourth that is not stored)
  const __m256d r0 = _mm256_unpacklo_pd(xz0, yy0), r1 = _mm256_unpackhi_pd(xz0, yy0);
  const __m256d r2 = _mm256_unpacklo_pd(xz1, yy1), r3 = _mm256_unpackhi_pd(xz1, yy1);
  const __m256i m3 = _mm256_setr_epi64x(-1, -1, -1, 0), none = _mm256_setzero_si256();
  auto put = [&](int l, __m256d r) {
    _mm256_maskstore_pd(b + 3 * std::ptrdiff_t(id[l]), ((mask >> l) & 1u) ? m3 : none, r);
  };
  put(0, r0);
  put(1, r1);
  put(2, r2);
  put(3, r3);
}

#else

/// base[id[l]] per lane.
HWY_INLINE V load_idx(const double* base, const Index* id) {
  HWY_ALIGN double a[kN];
  for (std::size_t l = 0; l < kN; ++l) a[l] = base[id[l]];
  return hn::Load(D(), a);
}
/// The Vec3 base[id[l]] per lane (3 doubles each).
HWY_INLINE V3 load_idx3(const double* base, const Index* id) {
  HWY_ALIGN double a[3 * kN];
  for (std::size_t l = 0; l < kN; ++l) std::memcpy(a + 3 * l, base + 3 * std::ptrdiff_t(id[l]), 3 * sizeof(double));
  return load_rows(a);
}
/// Lane l of v to base[id[l]] for the lanes in mask, in lane order (a repeated index keeps
/// the last lane's value).
HWY_INLINE void store_idx3(const V3& v, double* base, const Index* id, unsigned mask = 0xFFu) {
  HWY_ALIGN double a[3 * kN];
  store_rows(v, a);
  for (std::size_t l = 0; l < kN; ++l)
    if ((mask >> l) & 1u) std::memcpy(base + 3 * std::ptrdiff_t(id[l]), a + 3 * l, 3 * sizeof(double));
}

#endif

// ---- the first sweep ---------------------------------------------------------------------------

std::size_t Sweep(std::size_t k0, std::size_t k1, const double* x, const PairArrays& list,
                  const PairState& st, const Touching& out, std::size_t n) {
  std::size_t k = k0;
  for (; k + kN <= k1; k += kN) {
    const Index* ia = list.i + k;
    const Index* ib = list.j + k;
    const V3 d = load_idx3(x, ib) - load_idx3(x, ia);
    const V rs = hn::LoadU(D(), list.rsum + k);
    const unsigned touch = bits(hn::Lt(squared_norm(d), rs * rs));
#if HWY_TARGET == HWY_AVX3
    // compress in registers, store all eight slots: the slots past the touching ones are slack
    const __mmask8 m = __mmask8(touch);
    const __m256i kv = _mm256_add_epi32(_mm256_set1_epi32(int(k)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    auto put_i = [&](Index* to, __m256i v) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(to + n), _mm256_maskz_compress_epi32(m, v));
    };
    put_i(out.k, kv);
    put_i(out.i, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ia)));
    put_i(out.j, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ib)));
    _mm512_storeu_pd(out.dx + n, _mm512_maskz_compress_pd(m, d.x.raw));
    _mm512_storeu_pd(out.dy + n, _mm512_maskz_compress_pd(m, d.y.raw));
    _mm512_storeu_pd(out.dz + n, _mm512_maskz_compress_pd(m, d.z.raw));
    n += std::size_t(__builtin_popcount(touch));
#else
    HWY_ALIGN double dx[kN], dy[kN], dz[kN];
    hn::Store(d.x, D(), dx);
    hn::Store(d.y, D(), dy);
    hn::Store(d.z, D(), dz);
    for (std::size_t l = 0; l < kN; ++l) {  // compress: every slot written, the cursor moves on touch
      out.k[n] = Index(k + l);
      out.i[n] = ia[l];
      out.j[n] = ib[l];
      out.dx[n] = dx[l];
      out.dy[n] = dy[l];
      out.dz[n] = dz[l];
      n += (touch >> l) & 1u;
    }
#endif
    unsigned reset = 0;
    for (std::size_t l = 0; l < kN; ++l) reset |= unsigned(st.active[k + l] != 0) << l;
    reset &= ~touch;
    for (; reset != 0; reset &= reset - 1) {  // out of contact since the last step
      const std::size_t kk = k + std::size_t(__builtin_ctz(reset));
      std::memset(st.xi + 3 * kk, 0, 3 * sizeof(double));
      std::memset(st.f + 3 * kk, 0, 3 * sizeof(double));
      std::memset(st.arm + 3 * kk, 0, 3 * sizeof(double));
      st.active[kk] = 0;
    }
  }
  for (; k < k1; ++k) {  // the scalar tail: the same test, the same bits
    const double* xa = x + 3 * std::ptrdiff_t(list.i[k]);
    const double* xb = x + 3 * std::ptrdiff_t(list.j[k]);
    const double dx = xb[0] - xa[0], dy = xb[1] - xa[1], dz = xb[2] - xa[2];
    if ((dx * dx + dy * dy) + dz * dz < list.rsum[k] * list.rsum[k]) {
      out.k[n] = Index(k);
      out.i[n] = list.i[k];
      out.j[n] = list.j[k];
      out.dx[n] = dx;
      out.dy[n] = dy;
      out.dz[n] = dz;
      ++n;
    } else if (st.active[k]) {
      std::memset(st.xi + 3 * k, 0, 3 * sizeof(double));
      std::memset(st.f + 3 * k, 0, 3 * sizeof(double));
      std::memset(st.arm + 3 * k, 0, 3 * sizeof(double));
      st.active[k] = 0;
    }
  }
  return n;
}

// ---- Hertz + Mindlin (paper form) ----------------------------------------------------------------

/// detail::rotate_into_plane, per lane. The root branch (a normal that turned by more than
/// ~0.2 degrees in a step) is computed only when a lane takes it.
HWY_INLINE V3 rotate_into_plane(const V3& s, const V3& n) {
  const V len2 = squared_norm(s);
  const V sn = dot(s, n);
  const V3 p = s - sn * n;
  const V x = sn * sn / len2;
  const V3 by_series = p * (splat(1) + x * (splat(0.5) + splat(0.375) * x));
  const M kept = hn::Eq(len2, splat(0)), series = hn::Lt(x, splat(1e-5));
  V3 rest = zero3();
  if (!hn::AllTrue(D(), hn::Or(kept, series))) {
    const V p2 = squared_norm(p);
    const V3 by_root = p * sqrt(len2 / p2);
    rest = select(hn::Le(p2, splat(1e-30) * len2), zero3(), by_root);
  }
  return select(kept, s, select(series, by_series, rest));
}

/// NormalHertz::eval, TangentialMindlinPaper::eval and ContactLaw::eval's composition, per
/// lane: from the contact geometry and the stored xi to the force on i, its lever arm n x F_t
/// and the new xi.
HWY_INLINE void law(const V3& n, V delta, V r_star, V m_star, V vn, const V3& vt, const V3& xi_old,
                    const HertzMindlinParams& pp, double dt, V3& f, V3& arm, V3& xi_new) {
  // NormalHertz::eval
  const V e_star = splat(pp.e_star);
  const V a = sqrt(r_star * delta);
  const V fe = splat(4.0 / 3.0) * e_star * a * delta;
  const V fd = splat(1.8257418583505538) * splat(pp.beta) * sqrt(splat(2.0) * e_star * a * m_star) * vn;
  const V fn = max(fe + fd, splat(0));
  // TangentialMindlinPaper::eval
  const V3 xi = rotate_into_plane(xi_old, n) + vt * splat(dt);
  const V fmax = splat(pp.mu) * fn;
  const M none = hn::Or(hn::Le(fmax, splat(0)), hn::Le(a, splat(0)));
  const V len2 = squared_norm(xi);
  const M zero_len = hn::Eq(len2, splat(0));
  const V len = sqrt(len2);
  const V u = len * (splat(16.0) * splat(pp.g_star) * a) / (splat(3.0) * fmax);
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
  const V3 ft = select(hn::Or(none, zero_len), zero3(), ft_live);
  xi_new = select(none, zero3(), select(hn::AndNot(zero_len, slide), xi_slide, xi));
  // ContactLaw::eval
  f = hn::Neg(fn) * n + ft;
  arm = cross(n, ft);
}

std::size_t HertzMindlinPairs(const Touching& t, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                              const PairArrays& list, const HertzMindlinParams& pp, const PairState& st,
                              double dt) {
  std::size_t q = q0;
  for (; q + kN <= q1; q += kN) {
    const Index* ks = t.k + q;
    const Index* ia = t.i + q;
    const Index* ib = t.j + q;
    const V3 d{hn::LoadU(D(), t.dx + q), hn::LoadU(D(), t.dy + q), hn::LoadU(D(), t.dz + q)};
    // sphere_sphere
    const V ri = load_idx(p.r, ia), rj = load_idx(p.r, ib);
    const V dist = sqrt(squared_norm(d));
    const V3 n = select(hn::Gt(dist, splat(0)), V3{d.x / dist, d.y / dist, d.z / dist},
                        V3{splat(0), splat(0), splat(1)});
    const V delta = ri + rj - dist;
    const V r_star = ri * rj / (ri + rj);
    const V m_star = load_idx(list.m_star, ks);
    const V3 wa = load_idx3(p.w, ia), wb = load_idx3(p.w, ib);
    const V3 vc = (load_idx3(p.v, ia) - load_idx3(p.v, ib)) + cross(ri * wa + rj * wb, n);
    const V vn = dot(vc, n);
    const V3 vt = vc - vn * n;
    V3 f, arm, xi_new;
    law(n, delta, r_star, m_star, vn, vt, load_idx3(st.xi, ks), pp, dt, f, arm, xi_new);
    store_idx3(xi_new, st.xi, ks);
    store_idx3(f, st.f, ks);
    store_idx3(arm, st.arm, ks);
    for (std::size_t l = 0; l < kN; ++l) st.active[ks[l]] = 1;
  }
  return q;
}

std::size_t HertzMindlinDie(const Index* cand, std::size_t q0, std::size_t q1, double rc,
                            const ParticleArrays& p, const HertzMindlinParams& pw, double* xi_base,
                            std::uint8_t* act, double* wall_f, std::uint8_t* wall_touch, WallLoadSums& acc,
                            double dt) {
  std::size_t q = q0;
  for (; q + kN <= q1; q += kN) {
    const Index* ci = cand + q;
    const V3 x = load_idx3(p.x, ci);
    const V r = load_idx(p.r, ci);
    // sphere_inner_cylinder, sphere_wall (wall at rest)
    const V rho = sqrt(x.x * x.x + x.y * x.y);
    const M off_axis = hn::Gt(rho, splat(0));
    const V3 n = select(off_axis, V3{x.x / rho, x.y / rho, splat(0)}, V3{splat(1), splat(0), splat(0)});
    const V delta = hn::Neg((splat(rc) - rho) - r);
    const M touch_m = hn::Not(hn::Le(delta, splat(0)));  // the scalar loop's test: delta <= 0 is apart
    const unsigned touch = bits(touch_m);
    V3 f = zero3();
    if (touch != 0) {
      const V m = splat(1.0) / load_idx(p.inv_m, ci);
      const V3 w = load_idx3(p.w, ci);
      const V3 vc = (load_idx3(p.v, ci) - zero3()) + cross(r * w, n);
      const V vn = dot(vc, n);
      const V3 vt = vc - vn * n;
      V3 fl, arm, xi_new;
      law(n, delta, r, m, vn, vt, load_idx3(xi_base, ci), pw, dt, fl, arm, xi_new);
      f = select(touch_m, fl, zero3());
      store_idx3(xi_new, xi_base, ci, touch);
      store_idx3(load_idx3(p.f, ci) + fl, p.f, ci, touch);
      store_idx3(load_idx3(p.t, ci) + r * arm, p.t, ci, touch);
    }
    for (std::size_t l = 0; l < kN; ++l) {
      const Index k = ci[l];
      if ((touch >> l) & 1u) {
        act[k] = 1;
      } else if (act[k]) {
        std::memset(xi_base + 3 * std::ptrdiff_t(k), 0, 3 * sizeof(double));
        act[k] = 0;
      }
    }
    store_rows(f, wall_f + 3 * q);
    HWY_ALIGN double axial[kN], radial[kN];
    hn::Store(f.z, D(), axial);
    const V rad = hn::Neg(f.x * x.x + f.y * x.y) / rho;
    hn::Store(select(off_axis, rad, zero()), D(), radial);
    for (std::size_t l = 0; l < kN; ++l) {  // the loads in the scalar loop's order
      const std::uint8_t tl = (touch >> l) & 1u;
      wall_touch[q + l] = tl;
      acc.n += tl;
      acc.axial += axial[l];
      acc.radial += radial[l];
    }
  }
  return q;
}

// ---- velocity Verlet ---------------------------------------------------------------------------

template <bool kDamp>
HWY_INLINE V damped(V f, V v, V alpha) {
  if constexpr (!kDamp) {
    return f;
  } else {
    const V sgn = select(hn::Gt(v, zero()), splat(1.0), select(hn::Lt(v, zero()), splat(-1.0), zero()));
    return f - alpha * hn::Abs(f) * sgn;
  }
}

/// v += c F (damped) for kN particles (3 doubles each), in place.
template <bool kDamp>
HWY_INLINE void kick_rows(double* v, const double* f, V c, V alpha) {
  V3 vv = load_rows(v);
  const V3 ff = load_rows(f);
  vv = {vv.x + c * damped<kDamp>(ff.x, vv.x, alpha), vv.y + c * damped<kDamp>(ff.y, vv.y, alpha),
        vv.z + c * damped<kDamp>(ff.z, vv.z, alpha)};
  store_rows(vv, v);
}

/// The scalar kicks on raw arrays: kick.hpp's first_one / second_one.
template <bool kDamp, bool kRot>
HWY_INLINE void first_one(const ParticleArrays& p, std::size_t i, double h, double dt, double alpha) {
  Vec3* v = reinterpret_cast<Vec3*>(p.v) + i;
  *v += h * p.inv_m[i] * kick::damped<kDamp>(reinterpret_cast<const Vec3*>(p.f)[i], *v, alpha);
  reinterpret_cast<Vec3*>(p.x)[i] += dt * *v;
  if constexpr (kRot) {
    Vec3* w = reinterpret_cast<Vec3*>(p.w) + i;
    *w += h * p.inv_I[i] * kick::damped<kDamp>(reinterpret_cast<const Vec3*>(p.t)[i], *w, alpha);
  }
}
template <bool kDamp, bool kRot>
HWY_INLINE bool second_one(const ParticleArrays& p, std::size_t i, double h, double dt, double alpha) {
  Vec3* v = reinterpret_cast<Vec3*>(p.v) + i;
  *v += h * p.inv_m[i] * kick::damped<kDamp>(reinterpret_cast<const Vec3*>(p.f)[i], *v, alpha);
  if constexpr (kRot) {
    Vec3* w = reinterpret_cast<Vec3*>(p.w) + i;
    *w += h * p.inv_I[i] * kick::damped<kDamp>(reinterpret_cast<const Vec3*>(p.t)[i], *w, alpha);
  }
  return !(v->squaredNorm() * dt * dt < 0.04 * p.r[i] * p.r[i]);  // also catches NaN
}

template <bool kDamp, bool kRot>
void first_range(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha) {
  const V al = splat(alpha), hs = splat(h), dts = splat(dt);
  std::size_t i = i0;
  for (; i + kN <= i1; i += kN) {
    kick_rows<kDamp>(p.v + 3 * i, p.f + 3 * i, hs * hn::LoadU(D(), p.inv_m + i), al);
    const V3 x = load_rows(p.x + 3 * i), v = load_rows(p.v + 3 * i);
    store_rows(x + dts * v, p.x + 3 * i);
    if constexpr (kRot) kick_rows<kDamp>(p.w + 3 * i, p.t + 3 * i, hs * hn::LoadU(D(), p.inv_I + i), al);
  }
  for (; i < i1; ++i) first_one<kDamp, kRot>(p, i, h, dt, alpha);
}

template <bool kDamp, bool kRot>
bool second_range(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha) {
  const V al = splat(alpha), hs = splat(h), dts = splat(dt);
  M ok = hn::FirstN(D(), kN);
  std::size_t i = i0;
  for (; i + kN <= i1; i += kN) {
    kick_rows<kDamp>(p.v + 3 * i, p.f + 3 * i, hs * hn::LoadU(D(), p.inv_m + i), al);
    if constexpr (kRot) kick_rows<kDamp>(p.w + 3 * i, p.t + 3 * i, hs * hn::LoadU(D(), p.inv_I + i), al);
    const V3 v = load_rows(p.v + 3 * i);
    const V r = hn::LoadU(D(), p.r + i);
    ok = hn::And(ok, hn::Lt(squared_norm(v) * dts * dts, splat(0.04) * r * r));
  }
  bool bad = !hn::AllTrue(D(), ok);
  for (; i < i1; ++i) bad |= second_one<kDamp, kRot>(p, i, h, dt, alpha);
  return bad;
}

void KickFirst(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
               bool damp, bool rot) {
  if (damp)
    rot ? first_range<true, true>(p, i0, i1, h, dt, alpha) : first_range<true, false>(p, i0, i1, h, dt, alpha);
  else
    rot ? first_range<false, true>(p, i0, i1, h, dt, alpha) : first_range<false, false>(p, i0, i1, h, dt, alpha);
}

bool KickSecond(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                bool damp, bool rot) {
  if (damp)
    return rot ? second_range<true, true>(p, i0, i1, h, dt, alpha) : second_range<true, false>(p, i0, i1, h, dt, alpha);
  return rot ? second_range<false, true>(p, i0, i1, h, dt, alpha) : second_range<false, false>(p, i0, i1, h, dt, alpha);
}

std::size_t Width() { return kN; }

// ---- the rolling moment's per-particle cap --------------------------------------------------------

void AddCappedMoments(const double* m, const double* w, const double* inv_I, double* t, std::size_t i0,
                      std::size_t i1, double dt) {
  std::size_t i = i0;
  for (; i + kN <= i1; i += kN) {  // a kept moment is multiplied by exactly 1
    const V cap = sqrt(squared_norm(load_rows(w + 3 * i))) / (hn::LoadU(D(), inv_I + i) * splat(dt));
    const V3 mm = load_rows(m + 3 * i);
    const V n = sqrt(squared_norm(mm));
    const V s = select(hn::Gt(n, cap), cap / n, splat(1.0));
    store_rows(load_rows(t + 3 * i) + mm * s, t + 3 * i);
  }
  for (; i < i1; ++i)
    reinterpret_cast<Vec3*>(t)[i] += RollingConstantTorque::limit(
        reinterpret_cast<const Vec3*>(m)[i], reinterpret_cast<const Vec3*>(w)[i], inv_I[i], dt);
}

}  // namespace dem::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace dem::simd {

HWY_EXPORT(Sweep);
HWY_EXPORT(HertzMindlinPairs);
HWY_EXPORT(HertzMindlinDie);
HWY_EXPORT(KickFirst);
HWY_EXPORT(KickSecond);
HWY_EXPORT(AddCappedMoments);
HWY_EXPORT(Width);

namespace {

std::int64_t hwy_target(Target t) {
  switch (t) {
    case Target::kAvx512: return HWY_AVX3;
    case Target::kAvx2: return HWY_AVX2;
    case Target::kSse4: return HWY_SSE4;
    case Target::kScalar: break;
  }
  return 0;
}

/// The targets the CPU runs of those compiled, read once before any is forced.
std::int64_t cpu_targets() {
  static const std::int64_t have = [] {
    hwy::SetSupportedTargetsForTest(0);
    return hwy::SupportedTargets() & HWY_TARGETS;
  }();
  return have;
}

/// The dispatch tables' target from now on.
void choose(Target t) {
  hwy::SetSupportedTargetsForTest(hwy_target(t));
  hwy::GetChosenTarget().Update(hwy::SupportedTargets());
}

/// The widest target the CPU runs (of those compiled), or scalar.
Target widest() {
  const std::int64_t have = cpu_targets();
  for (Target t : {Target::kAvx512, Target::kAvx2, Target::kSse4})
    if (have & hwy_target(t)) return t;
  return Target::kScalar;
}

/// The active target; set once before any run (DEM_SIMD, --simd) or by the tests between runs.
Target& current() {
  static Target t = [] {
    const char* env = std::getenv("DEM_SIMD");
    Target w = widest();
    if (env != nullptr && *env != '\0') {
      const std::string s(env);
      bool found = s == "auto";
      for (Target c : supported())
        if (s == name(c)) w = c, found = true;
      if (!found) {
        std::string allowed = "auto";
        for (Target c : supported()) allowed += std::string(", ") + name(c);
        throw std::invalid_argument("DEM_SIMD = '" + s + "': this CPU runs " + allowed);
      }
    }
    if (w != Target::kScalar) choose(w);
    return w;
  }();
  return t;
}

}  // namespace

const char* name(Target t) {
  switch (t) {
    case Target::kAvx512: return "avx512";
    case Target::kAvx2: return "avx2";
    case Target::kSse4: return "sse4";
    case Target::kScalar: break;
  }
  return "scalar";
}

std::vector<Target> supported() {
  const std::int64_t have = cpu_targets();
  std::vector<Target> out;
  for (Target t : {Target::kAvx512, Target::kAvx2, Target::kSse4})
    if (have & hwy_target(t)) out.push_back(t);
  out.push_back(Target::kScalar);
  return out;
}

Target active() { return current(); }

std::size_t width() { return current() == Target::kScalar ? 1 : HWY_DYNAMIC_DISPATCH(Width)(); }

void force(Target t) {
  Target& cur = current();
  const std::vector<Target> have = supported();
  if (std::find(have.begin(), have.end(), t) == have.end()) {
    std::string allowed = "auto";
    for (Target c : have) allowed += std::string(", ") + name(c);
    throw std::invalid_argument(std::string("SIMD target '") + name(t) + "' is not supported by this CPU: it runs " +
                                allowed);
  }
  cur = t;
  if (t != Target::kScalar) choose(t);
}

void force(const std::string& s) {
  if (s == "auto") return force(widest());
  for (Target t : {Target::kAvx512, Target::kAvx2, Target::kSse4, Target::kScalar})
    if (s == name(t)) return force(t);
  std::string allowed = "auto";
  for (Target c : supported()) allowed += std::string(", ") + name(c);
  throw std::invalid_argument("simd = '" + s + "': allowed are auto, avx512, avx2, sse4, scalar; this CPU runs " +
                              allowed);
}

std::size_t sweep(std::size_t k0, std::size_t k1, const double* x, const PairArrays& list, const PairState& st,
                  const Touching& out, std::size_t n_touch) {
  return HWY_DYNAMIC_DISPATCH(Sweep)(k0, k1, x, list, st, out, n_touch);
}
std::size_t hertz_mindlin_pairs(const Touching& t, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                                const PairArrays& list, const HertzMindlinParams& pp, const PairState& st,
                                double dt) {
  return HWY_DYNAMIC_DISPATCH(HertzMindlinPairs)(t, q0, q1, p, list, pp, st, dt);
}
std::size_t hertz_mindlin_die(const Index* cand, std::size_t q0, std::size_t q1, double rc,
                              const ParticleArrays& p, const HertzMindlinParams& pw, double* xi,
                              std::uint8_t* act, double* wall_f, std::uint8_t* wall_touch, WallLoadSums& acc,
                              double dt) {
  return HWY_DYNAMIC_DISPATCH(HertzMindlinDie)(cand, q0, q1, rc, p, pw, xi, act, wall_f, wall_touch, acc, dt);
}
void kick_first(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                bool damp, bool rot) {
  HWY_DYNAMIC_DISPATCH(KickFirst)(p, i0, i1, h, dt, alpha, damp, rot);
}
bool kick_second(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                 bool damp, bool rot) {
  return HWY_DYNAMIC_DISPATCH(KickSecond)(p, i0, i1, h, dt, alpha, damp, rot);
}
void add_capped_moments(const double* m, const double* w, const double* inv_I, double* t, std::size_t i0,
                        std::size_t i1, double dt) {
  HWY_DYNAMIC_DISPATCH(AddCappedMoments)(m, w, inv_I, t, i0, i1, dt);
}

}  // namespace dem::simd
#endif  // HWY_ONCE
