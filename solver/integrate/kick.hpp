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
[[gnu::always_inline]] inline void kick3(double* v, const double* f, const lanes::Rows3& c, R alpha) {
  const R* cs = c.r;
  for (int r = 0; r < 3; ++r) {
    const R vr{_mm512_loadu_pd(v + 8 * r)};
    const R fr{_mm512_loadu_pd(f + 8 * r)};
    _mm512_storeu_pd(v + 8 * r, (vr + cs[r] * damped<kDamp>(fr, vr, alpha)).v);
  }
}

/// v += h/m F and w += h/I T (damped) for the eight particles from i0.
template <bool kDamp, bool kRot>
[[gnu::always_inline]] inline void kick8(Particles& p, std::size_t i0, Real h, Real alpha) {
  const R al = lanes::splat(alpha), hs = lanes::splat(h);
  kick3<kDamp>(p.v[i0].data(), p.f[i0].data(), lanes::spread_rows8(hs * R{_mm512_loadu_pd(&p.inv_m[i0])}), al);
  if constexpr (kRot)
    kick3<kDamp>(p.w[i0].data(), p.t[i0].data(), lanes::spread_rows8(hs * R{_mm512_loadu_pd(&p.inv_I[i0])}),
                 al);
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
      detail::kick8<kDamp, kRot>(p, i0, h, alpha);
      const R dts = lanes::splat(dt);
      const double* v = p.v[i0].data();
      double* x = p.x[i0].data();
      for (int r = 0; r < 3; ++r) {
        const R xr{_mm512_loadu_pd(x + 8 * r)};
        _mm512_storeu_pd(x + 8 * r, (xr + dts * R{_mm512_loadu_pd(v + 8 * r)}).v);
      }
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
      detail::kick8<kDamp, kRot>(p, i0, h, alpha);
      const R dts = lanes::splat(dt);
      const lanes::V3 vv = lanes::load_rows8(&p.v[i0]);
      const R r{_mm512_loadu_pd(&p.r[i0])};
      const R lhs = lanes::squared_norm(vv) * dts * dts;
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
