#pragma once
// The two half kicks and the drift of velocity Verlet, particle by particle. The lane form
// (simd::kick_first, simd::kick_second in simd/kernels.cpp) performs per component exactly
// these operations in this order (-ffp-contract=off keeps products and sums apart): a particle
// gets the same bits in a batch as here.
#include <cmath>
#include <cstddef>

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

/// First half kick and drift of the particles [i0, i1), one by one (the scalar path; the lane
/// form is simd::kick_first).
template <bool kDamp, bool kRot>
inline void first(Particles& p, std::size_t i0, std::size_t i1, Real h, Real dt, Real alpha) {
  for (std::size_t i = i0; i < i1; ++i) first_one<kDamp, kRot>(p, i, h, dt, alpha);
}

/// Second half kick of the particles [i0, i1); true when one of them moves more than 0.2 of
/// its radius in a step (or is not a number).
template <bool kDamp, bool kRot>
inline bool second(Particles& p, std::size_t i0, std::size_t i1, Real h, Real dt, Real alpha) {
  bool bad = false;
  for (std::size_t i = i0; i < i1; ++i) bad |= second_one<kDamp, kRot>(p, i, h, dt, alpha);
  return bad;
}

}  // namespace dem::kick
