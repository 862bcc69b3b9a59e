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
#include "simd/lanes-inl.hpp"

HWY_BEFORE_NAMESPACE();
namespace dem::simd::HWY_NAMESPACE {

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
    n = put_touching(out, n, k, ia, ib, d, touch);
    unsigned reset = nonzero_bits(st.active + k) & ~touch;
    for (; reset != 0; reset &= reset - 1) {  // out of contact since the last step
      const std::size_t kk = k + std::size_t(__builtin_ctz(reset));
      std::memset(st.xi + 3 * kk, 0, 3 * sizeof(double));
      std::memset(st.f + 3 * kk, 0, 3 * sizeof(double));
      std::memset(st.arm + 3 * kk, 0, 3 * sizeof(double));
      st.active[kk] = 0;
    }
  }
  for (; k < k1; ++k) {  // the scalar tail: the same test, the same bits
    if (touching_one(out, n, k, x, list, Index(k))) {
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

/// NormalHertz::eval, TangentialMindlinPaper::eval and ContactLaw::eval's composition, per
/// lane: from the contact geometry and the stored xi to the force on i, its lever arm n x F_t
/// and the new xi.
HWY_INLINE void law(const V3& n, V delta, V r_star, V m_star, V vn, const V3& vt, const V3& xi_old,
                    const HertzMindlinParams& pp, double dt, V3& f, V3& arm, V3& xi_new) {
  V fn, a;
  hertz_normal(delta, r_star, m_star, vn, pp.e_star, pp.beta, fn, a);
  // TangentialMindlinPaper::eval
  V3 ft;
  mindlin_paper(n, vt, xi_old, fn, a, pp.mu, pp.g_star, dt, ft, xi_new);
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
    const PairGeometry g = sphere_sphere(d, ri, rj);
    const V3& n = g.n;
    const V delta = g.delta;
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
    const DieGeometry g = inner_cylinder(x, r, rc);
    const V rho = g.rho;
    const M off_axis = g.off_axis;
    const V3& n = g.n;
    const V delta = g.delta;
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

// The kicks take a batch's Vec3 in the components' memory order: kN particles' v (or x, w, F,
// T) as three registers of consecutive doubles (x0 y0 z0 x1 ...), register k lane l holding
// particle (k kN + l) / 3's component, and a particle's own factor (h / m, h / I) spread to its
// three. A kick is then kick.hpp's operations per component with no shuffle at all (the rows'
// shuffles took most of a kick, and the kicks 40 % of a step of the paper's falling bed). Only the tests that
// need a particle's sum of squares (the list's displacement, the instability check) take the
// rows, and only for a batch where a sufficient componentwise bound fails.

/// Particle (k kN + l) / 3's lane of s in lane l: s spread over register k of the batch.
HWY_INLINE V spread(V s, std::size_t k) {
  HWY_ALIGN std::int64_t idx[kN];
  for (std::size_t l = 0; l < kN; ++l) idx[l] = std::int64_t((k * kN + l) / 3);
  return hn::TableLookupLanes(s, hn::SetTableIndices(D(), idx));
}

/// v += c F (damped) for kN particles (3 doubles each) in place, c one per particle; out: the
/// new v, flat.
template <bool kDamp>
HWY_INLINE void kick_flat(double* v, const double* f, V c, V alpha, V out[3]) {
  for (std::size_t k = 0; k < 3; ++k) {
    const V vk = hn::LoadU(D(), v + k * kN);
    out[k] = vk + spread(c, k) * damped<kDamp>(hn::LoadU(D(), f + k * kN), vk, alpha);
    hn::StoreU(out[k], D(), v + k * kN);
  }
}

/// kMoved: also whether a new position is more than sqrt(lim2) from x_build's (the list's test,
/// (x - x_build).squaredNorm() > lim2, with the same operations). A batch whose every squared
/// component is at most lim2 (1 - 1e-12) / 3 has no particle past the limit (three such terms
/// and two roundings stay below lim2), so only a batch that fails that bound takes the test.
/// kTight: the same test against x_tight and lim2t (the tight list's), into any_t.
template <bool kDamp, bool kRot, bool kMoved, bool kTight = false>
bool first_range(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                 const double* x_build, double lim2, const double* x_tight = nullptr, double lim2t = 0,
                 bool* any_t = nullptr) {
  const V al = splat(alpha), hs = splat(h), dts = splat(dt), lim = splat(lim2);
  const V third = splat(lim2 * ((1 - 1e-12) / 3));
  const V lim_t = splat(lim2t), third_t = splat(lim2t * ((1 - 1e-12) / 3));
  bool any = false, tight = false;
  std::size_t i = i0;
  for (; i + kN <= i1; i += kN) {
    V v[3];
    kick_flat<kDamp>(p.v + 3 * i, p.f + 3 * i, hs * hn::LoadU(D(), p.inv_m + i), al, v);
    M near = hn::FirstN(D(), 0), near_t = hn::FirstN(D(), 0);
    for (std::size_t k = 0; k < 3; ++k) {
      double* x = p.x + 3 * i + k * kN;
      const V xn = hn::LoadU(D(), x) + dts * v[k];
      hn::StoreU(xn, D(), x);
      if constexpr (kMoved) {
        const V d = xn - hn::LoadU(D(), x_build + 3 * i + k * kN);
        near = hn::Or(near, hn::Gt(d * d, third));
      }
      if constexpr (kTight) {
        const V d = xn - hn::LoadU(D(), x_tight + 3 * i + k * kN);
        near_t = hn::Or(near_t, hn::Gt(d * d, third_t));
      }
    }
    if constexpr (kMoved) {
      if (HWY_UNLIKELY(!any && !hn::AllFalse(D(), near)))
        any = !hn::AllFalse(D(), hn::Gt(squared_norm(load_rows(p.x + 3 * i) - load_rows(x_build + 3 * i)), lim));
    }
    if constexpr (kTight) {
      if (HWY_UNLIKELY(!tight && !hn::AllFalse(D(), near_t)))
        tight = !hn::AllFalse(D(), hn::Gt(squared_norm(load_rows(p.x + 3 * i) - load_rows(x_tight + 3 * i)), lim_t));
    }
    if constexpr (kRot) {
      V w[3];
      kick_flat<kDamp>(p.w + 3 * i, p.t + 3 * i, hs * hn::LoadU(D(), p.inv_I + i), al, w);
    }
  }
  for (; i < i1; ++i) {
    first_one<kDamp, kRot>(p, i, h, dt, alpha);
    if constexpr (kMoved)
      any |= (reinterpret_cast<const Vec3*>(p.x)[i] - reinterpret_cast<const Vec3*>(x_build)[i]).squaredNorm() > lim2;
    if constexpr (kTight)
      tight |= (reinterpret_cast<const Vec3*>(p.x)[i] - reinterpret_cast<const Vec3*>(x_tight)[i]).squaredNorm() > lim2t;
  }
  if constexpr (kTight) *any_t = tight;
  return any;
}

template <bool kDamp, bool kRot>
bool first_range(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                 const double* x_build, double lim2, const double* x_tight, double lim2t, bool* any_t) {
  if (x_build && x_tight && any_t)
    return first_range<kDamp, kRot, true, true>(p, i0, i1, h, dt, alpha, x_build, lim2, x_tight, lim2t, any_t);
  return x_build ? first_range<kDamp, kRot, true>(p, i0, i1, h, dt, alpha, x_build, lim2)
                 : first_range<kDamp, kRot, false>(p, i0, i1, h, dt, alpha, nullptr, 0);
}

/// kMom: the rolling moments m added to the torques first (1: as they are, 2: capped at
/// I |w| / dt as AddCappedMoments does), the new torque stored and kicked from registers.
/// The instability check (|v| dt < 0.2 r, false also for NaN) takes the rows only for a batch
/// where some component fails v_k^2 dt^2 <= (0.04 r^2) (1 - 1e-10) / 3, which bounds the sum of
/// three such terms and its roundings below 0.04 r^2.
template <bool kDamp, bool kRot, int kMom = 0>
bool second_range(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                  const double* m = nullptr) {
  const V al = splat(alpha), hs = splat(h), dts = splat(dt), dt2 = splat(dt * dt);
  const V margin = splat((1 - 1e-10) / 3);
  M ok = hn::FirstN(D(), kN);
  std::size_t i = i0;
  for (; i + kN <= i1; i += kN) {
    V v[3];
    kick_flat<kDamp>(p.v + 3 * i, p.f + 3 * i, hs * hn::LoadU(D(), p.inv_m + i), al, v);
    if constexpr (kRot && kMom == 2) {  // a kept moment is multiplied by exactly 1
      const V3 w = load_rows(p.w + 3 * i), mm = load_rows(m + 3 * i);
      const V inv_I = hn::LoadU(D(), p.inv_I + i);
      V3 t = load_rows(p.t + 3 * i);
      const V cap = sqrt(squared_norm(w)) / (inv_I * dts);
      const V n = sqrt(squared_norm(mm));
      t = t + mm * select(hn::Gt(n, cap), cap / n, splat(1.0));
      store_rows(t, p.t + 3 * i);
      const V c = hs * inv_I;
      store_rows(V3{w.x + c * damped<kDamp>(t.x, w.x, al), w.y + c * damped<kDamp>(t.y, w.y, al),
                    w.z + c * damped<kDamp>(t.z, w.z, al)},
                 p.w + 3 * i);
    } else if constexpr (kRot && kMom == 1) {
      const V c = hs * hn::LoadU(D(), p.inv_I + i);
      for (std::size_t k = 0; k < 3; ++k) {
        const std::size_t at = 3 * i + k * kN;
        const V t = hn::LoadU(D(), p.t + at) + hn::LoadU(D(), m + at);
        hn::StoreU(t, D(), p.t + at);
        const V w = hn::LoadU(D(), p.w + at);
        hn::StoreU(w + spread(c, k) * damped<kDamp>(t, w, al), D(), p.w + at);
      }
    } else if constexpr (kRot) {
      V w[3];
      kick_flat<kDamp>(p.w + 3 * i, p.t + 3 * i, hs * hn::LoadU(D(), p.inv_I + i), al, w);
    }
    const V r = hn::LoadU(D(), p.r + i);
    const V r2 = splat(0.04) * r * r;
    const V bound = r2 * margin;
    M fine = hn::FirstN(D(), kN);
    for (std::size_t k = 0; k < 3; ++k) fine = hn::And(fine, hn::Le(v[k] * v[k] * dt2, spread(bound, k)));
    if (HWY_UNLIKELY(!hn::AllTrue(D(), fine)))
      ok = hn::And(ok, hn::Lt(squared_norm(load_rows(p.v + 3 * i)) * dts * dts, r2));
  }
  bool bad = !hn::AllTrue(D(), ok);
  for (; i < i1; ++i) {
    if constexpr (kMom != 0) {
      Vec3& t = reinterpret_cast<Vec3*>(p.t)[i];
      const Vec3& mi = reinterpret_cast<const Vec3*>(m)[i];
      if constexpr (kMom == 2)
        t += RollingConstantTorque::limit(mi, reinterpret_cast<const Vec3*>(p.w)[i], p.inv_I[i], dt);
      else
        t += mi;
    }
    bad |= second_one<kDamp, kRot>(p, i, h, dt, alpha);
  }
  return bad;
}

bool KickFirst(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
               bool damp, bool rot, const double* xb, double lim2, const double* xt, double lim2t, bool* moved_t) {
  if (damp)
    return rot ? first_range<true, true>(p, i0, i1, h, dt, alpha, xb, lim2, xt, lim2t, moved_t)
               : first_range<true, false>(p, i0, i1, h, dt, alpha, xb, lim2, xt, lim2t, moved_t);
  return rot ? first_range<false, true>(p, i0, i1, h, dt, alpha, xb, lim2, xt, lim2t, moved_t)
             : first_range<false, false>(p, i0, i1, h, dt, alpha, xb, lim2, xt, lim2t, moved_t);
}

bool KickSecond(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                bool damp, bool rot, const double* m, bool capped) {
  if (m != nullptr && rot) {
    if (capped)
      return damp ? second_range<true, true, 2>(p, i0, i1, h, dt, alpha, m)
                  : second_range<false, true, 2>(p, i0, i1, h, dt, alpha, m);
    return damp ? second_range<true, true, 1>(p, i0, i1, h, dt, alpha, m)
                : second_range<false, true, 1>(p, i0, i1, h, dt, alpha, m);
  }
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
bool kick_first(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                bool damp, bool rot, const double* x_build, double lim2, const double* x_tight, double lim2t,
                bool* moved_tight) {
  return HWY_DYNAMIC_DISPATCH(KickFirst)(p, i0, i1, h, dt, alpha, damp, rot, x_build, lim2, x_tight, lim2t,
                                         moved_tight);
}
bool kick_second(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt, double alpha,
                 bool damp, bool rot, const double* moments, bool capped) {
  return HWY_DYNAMIC_DISPATCH(KickSecond)(p, i0, i1, h, dt, alpha, damp, rot, moments, capped);
}
void add_capped_moments(const double* m, const double* w, const double* inv_I, double* t, std::size_t i0,
                        std::size_t i1, double dt) {
  HWY_DYNAMIC_DISPATCH(AddCappedMoments)(m, w, inv_I, t, i0, i1, dt);
}

}  // namespace dem::simd
#endif  // HWY_ONCE
