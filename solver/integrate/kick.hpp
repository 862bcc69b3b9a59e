#pragma once
// The two half kicks and the drift of velocity Verlet, per batch of eight particles.
//
// Particles are arrays of Vec3 (three doubles each, no padding), so eight particles' velocities
// are 24 consecutive doubles: three AVX-512 registers. A batch loads them whole, expands the
// eight per-particle factors (h / m, h / I) to the three registers' component order with one
// permute each, and performs per component exactly the scalar loop's operations in its order
// (-ffp-contract=off keeps products and sums apart): a particle gets the same bits in a batch
// as in the scalar form, which a batch that is not full (the last one) still uses.
#include <cmath>
#include <cstddef>

#include "contact/lanes.hpp"  // DEM_HAVE_LANES and the register type
#include "core/particles.hpp"

namespace dem::kick {

/// Cundall's local damping: -alpha |F_k| sign(v_k), componentwise.
template <bool kDamp>
[[gnu::always_inline]] inline Vec3 damped(const Vec3& f, const Vec3& v, Real alpha) {
  if constexpr (!kDamp) {
    return f;
  } else {
    Vec3 out;
    for (int k = 0; k < 3; ++k)
      out[k] = f[k] - alpha * std::abs(f[k]) * (v[k] > 0 ? 1.0 : (v[k] < 0 ? -1.0 : 0.0));
    return out;
  }
}

/// First half kick and drift of particle i: v += h/m F, x += dt v, w += h/I T.
template <bool kDamp, bool kRot>
[[gnu::always_inline]] inline void first_one(Particles& p, std::size_t i, Real h, Real dt, Real alpha) {
  p.v[i] += h * p.inv_m[i] * damped<kDamp>(p.f[i], p.v[i], alpha);
  p.x[i] += dt * p.v[i];
  if constexpr (kRot) p.w[i] += h * p.inv_I[i] * damped<kDamp>(p.t[i], p.w[i], alpha);
}

/// Second half kick of particle i; true when it moves more than 0.2 of its radius in a step
/// (or its velocity is not a number).
template <bool kDamp, bool kRot>
[[gnu::always_inline]] inline bool second_one(Particles& p, std::size_t i, Real h, Real dt, Real alpha) {
  p.v[i] += h * p.inv_m[i] * damped<kDamp>(p.f[i], p.v[i], alpha);
  if constexpr (kRot) p.w[i] += h * p.inv_I[i] * damped<kDamp>(p.t[i], p.w[i], alpha);
  return !(p.v[i].squaredNorm() * dt * dt < 0.04 * p.r[i] * p.r[i]);  // also catches NaN
}

#if DEM_HAVE_LANES
namespace detail {
using lanes::R;

/// The eight factors c of a batch in the order of its three component registers:
/// c0 c0 c0 c1 c1 c1 c2 c2 | c2 c3 c3 c3 c4 c4 c4 c5 | c5 c5 c6 c6 c6 c7 c7 c7.
struct Spread {
  R a, b, c;
};
[[gnu::always_inline]] inline Spread spread(R c8) {
  const __m512i ia = _mm512_set_epi64(2, 2, 1, 1, 1, 0, 0, 0);
  const __m512i ib = _mm512_set_epi64(5, 4, 4, 4, 3, 3, 3, 2);
  const __m512i ic = _mm512_set_epi64(7, 7, 7, 6, 6, 6, 5, 5);
  return {{_mm512_maskz_permutexvar_pd(0xFF, ia, c8.v)}, {_mm512_maskz_permutexvar_pd(0xFF, ib, c8.v)},
          {_mm512_maskz_permutexvar_pd(0xFF, ic, c8.v)}};
}

template <bool kDamp>
[[gnu::always_inline]] inline R damped(R f, R v, R alpha) {
  if constexpr (!kDamp) {
    return f;
  } else {
    const R one = lanes::splat(1.0), minus_one = lanes::splat(-1.0), zero = lanes::splat(0.0);
    const R sgn = lanes::select(lanes::gt(v, zero), one, lanes::select(lanes::lt(v, zero), minus_one, zero));
    const R af{_mm512_abs_pd(f.v)};
    return f - alpha * af * sgn;
  }
}

/// v += c F (damped) over the three registers of a batch, in place.
template <bool kDamp>
[[gnu::always_inline]] inline void kick3(double* v, const double* f, const Spread& c, R alpha) {
  const R cs[3] = {c.a, c.b, c.c};
  for (int r = 0; r < 3; ++r) {
    const R vr{_mm512_loadu_pd(v + 8 * r)};
    const R fr{_mm512_loadu_pd(f + 8 * r)};
    _mm512_storeu_pd(v + 8 * r, (vr + cs[r] * damped<kDamp>(fr, vr, alpha)).v);
  }
}

/// The x, y and z components of the batch's eight vectors (registers a, b, c).
[[gnu::always_inline]] inline void split(R a, R b, R c, R& x, R& y, R& z) {
  // from a|b: indices 0..15; the rest from c (its own indices 0..7)
  x.v = _mm512_permutex2var_pd(a.v, _mm512_set_epi64(0, 0, 15, 12, 9, 6, 3, 0), b.v);
  x.v = _mm512_mask_permutexvar_pd(x.v, 0xC0, _mm512_set_epi64(5, 2, 0, 0, 0, 0, 0, 0), c.v);
  y.v = _mm512_permutex2var_pd(a.v, _mm512_set_epi64(0, 0, 0, 13, 10, 7, 4, 1), b.v);
  y.v = _mm512_mask_permutexvar_pd(y.v, 0xE0, _mm512_set_epi64(6, 3, 0, 0, 0, 0, 0, 0), c.v);
  z.v = _mm512_permutex2var_pd(a.v, _mm512_set_epi64(0, 0, 0, 14, 11, 8, 5, 2), b.v);
  z.v = _mm512_mask_permutexvar_pd(z.v, 0xE0, _mm512_set_epi64(7, 4, 1, 0, 0, 0, 0, 0), c.v);
}
}  // namespace detail
#endif

/// First half kick and drift of the particles [i0, i1), at most eight: in registers when the
/// batch is full, else one by one (same bits).
template <bool kDamp, bool kRot, bool kLanes = DEM_HAVE_LANES>
[[gnu::always_inline]] inline void first(Particles& p, std::size_t i0, std::size_t i1, Real h, Real dt,
                                         Real alpha) {
#if DEM_HAVE_LANES
  if constexpr (kLanes) {
    if (i1 - i0 == std::size_t(lanes::kWidth)) {
      using detail::R;
      const R al = lanes::splat(alpha), dts = lanes::splat(dt), hs = lanes::splat(h);
      double* v = p.v[i0].data();
      double* x = p.x[i0].data();
      const double* f = p.f[i0].data();
      detail::kick3<kDamp>(v, f, detail::spread(hs * R{_mm512_loadu_pd(&p.inv_m[i0])}), al);
      for (int r = 0; r < 3; ++r) {
        const R xr{_mm512_loadu_pd(x + 8 * r)};
        _mm512_storeu_pd(x + 8 * r, (xr + dts * R{_mm512_loadu_pd(v + 8 * r)}).v);
      }
      if constexpr (kRot)
        detail::kick3<kDamp>(p.w[i0].data(), p.t[i0].data(),
                             detail::spread(hs * R{_mm512_loadu_pd(&p.inv_I[i0])}), al);
      return;
    }
  }
#endif
  for (std::size_t i = i0; i < i1; ++i) first_one<kDamp, kRot>(p, i, h, dt, alpha);
}

/// Second half kick of the particles [i0, i1), at most eight; true when one of them moves more
/// than 0.2 of its radius in a step (or is not a number).
template <bool kDamp, bool kRot, bool kLanes = DEM_HAVE_LANES>
[[gnu::always_inline]] inline bool second(Particles& p, std::size_t i0, std::size_t i1, Real h, Real dt,
                                          Real alpha) {
#if DEM_HAVE_LANES
  if constexpr (kLanes) {
    if (i1 - i0 == std::size_t(lanes::kWidth)) {
      using detail::R;
      const R al = lanes::splat(alpha), hs = lanes::splat(h), dts = lanes::splat(dt);
      double* v = p.v[i0].data();
      detail::kick3<kDamp>(v, p.f[i0].data(), detail::spread(hs * R{_mm512_loadu_pd(&p.inv_m[i0])}), al);
      if constexpr (kRot)
        detail::kick3<kDamp>(p.w[i0].data(), p.t[i0].data(),
                             detail::spread(hs * R{_mm512_loadu_pd(&p.inv_I[i0])}), al);
      R vx, vy, vz;
      detail::split(R{_mm512_loadu_pd(v)}, R{_mm512_loadu_pd(v + 8)}, R{_mm512_loadu_pd(v + 16)}, vx, vy,
                    vz);
      const R r{_mm512_loadu_pd(&p.r[i0])};
      const R lhs = (vx * vx + vy * vy + vz * vz) * dts * dts;
      const R rhs = lanes::splat(0.04) * r * r;
      return lanes::lt(lhs, rhs) != 0xFF;
    }
  }
#endif
  bool bad = false;
  for (std::size_t i = i0; i < i1; ++i) bad |= second_one<kDamp, kRot>(p, i, h, dt, alpha);
  return bad;
}

}  // namespace dem::kick
