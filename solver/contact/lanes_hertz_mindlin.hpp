#pragma once
// The lane form (contact/lanes.hpp) of ContactLaw<NormalHertz, TangentialMindlinPaper>: eight
// touching pairs per call, each lane the scalar law's operations in the scalar order
// (sphere_sphere, NormalHertz::eval, rotate_into_plane, TangentialMindlinPaper::eval,
// ContactLaw::eval), branches as selects. tests/cpp/test_lanes.cpp checks the bits against the
// scalar law on every branch. A law without a lane form has LaneKernel<Law>::kAvailable false
// and runs the scalar loop only.
#include <cstdint>
#include <vector>

#include "contact/contact_law.hpp"
#include "contact/lanes.hpp"
#include "core/particles.hpp"
#include "neighbors/verlet_list.hpp"

namespace dem {

template <class Law>
struct LaneKernel {
  static constexpr bool kAvailable = false;
};

#if DEM_HAVE_LANES

template <>
struct LaneKernel<ContactLaw<NormalHertz, TangentialMindlinPaper, RollingOff, BridgeOff>> {
  using Law = ContactLaw<NormalHertz, TangentialMindlinPaper, RollingOff, BridgeOff>;
  static constexpr bool kAvailable = true;

  /// detail::rotate_into_plane, per lane. The root branch (a normal that turned by more than
  /// ~0.2 degrees in a step) is computed only when a lane takes it.
  [[gnu::always_inline]] static lanes::V3 rotate_into_plane(const lanes::V3& s, const lanes::V3& n) {
    using namespace lanes;
    const R len2 = squared_norm(s);
    const R sn = dot(s, n);
    const V3 p = s - sn * n;
    const R x = sn * sn / len2;
    const V3 by_series = p * (splat(1) + x * (splat(0.5) + splat(0.375) * x));
    const M kept = eq(len2, splat(0)), series = lt(x, splat(1e-5));
    V3 rest = zero3();
    if (M(~(kept | series)) != 0) {
      const R p2 = squared_norm(p);
      const V3 by_root = p * sqrt(len2 / p2);
      rest = select(le(p2, splat(1e-30) * len2), zero3(), by_root);
    }
    return select(kept, s, select(series, by_series, rest));
  }

  /// NormalHertz::eval, TangentialMindlinPaper::eval and ContactLaw::eval's composition, per
  /// lane: from the contact geometry and the stored xi to the force on i, its lever arm
  /// n x F_t and the new xi.
  template <class Params>
  [[gnu::always_inline]] static void law8(const lanes::V3& n, lanes::R delta, lanes::R r_star,
                                          lanes::R m_star, lanes::R vn, const lanes::V3& vt,
                                          const lanes::V3& xi_old, const Params& pp, Real dt,
                                          lanes::V3& f, lanes::V3& arm, lanes::V3& xi_new) {
    using namespace lanes;
    // NormalHertz::eval
    const R e_star = splat(pp.n.e_star);
    const R a = sqrt(r_star * delta);
    const R fe = splat(4.0 / 3.0) * e_star * a * delta;
    const R fd = splat(1.8257418583505538) * splat(pp.n.beta) * sqrt(splat(2.0) * e_star * a * m_star) * vn;
    const R fn = max(fe + fd, splat(0));
    // TangentialMindlinPaper::eval
    const V3 xi = rotate_into_plane(xi_old, n) + vt * splat(dt);
    const R fmax = splat(pp.t.mu) * fn;
    const M none = le(fmax, splat(0)) | le(a, splat(0));
    const R len2 = squared_norm(xi);
    const M zero = eq(len2, splat(0));
    const R len = sqrt(len2);
    const R u = len * (splat(16.0) * splat(pp.t.g_star) * a) / (splat(3.0) * fmax);
    const M slide = ge(u, splat(1));
    const M live = M(~(none | zero));
    const R inv_len = splat(1) / len;
    const R c_slide = -fmax * inv_len;
    R c_stick = c_slide;  // each branch's long-latency part only when a lane takes it
    if (M(live & M(~slide)) != 0) {
      const R s = splat(1) - u;
      c_stick = -fmax * (splat(1) - s * sqrt(s)) * inv_len;
    }
    V3 xi_slide = xi;
    if (M(live & slide) != 0) xi_slide = xi * (splat(1) / u);
    const V3 ft_live = select(slide, c_slide, c_stick) * xi;
    const V3 ft = select(none | zero, zero3(), ft_live);
    xi_new = select(none, zero3(), select(M(slide & M(~zero)), xi_slide, xi));
    // ContactLaw::eval
    f = -fn * n + ft;
    arm = cross(n, ft);
  }

  /// Engine::wall_block<kDie> for the eight candidates ci[0..7] (distinct particles) of the die,
  /// the inner surface of the cylinder of radius rc: sphere_inner_cylinder and the law per lane
  /// for those that touch, then, as the scalar loop does, their force and torque added to the
  /// particle, their history and flag set; the history of those apart but in contact before
  /// reset. Returns the touching lanes; wall_f[0..7] gets the forces on the particles (zero
  /// when apart), axial[] and radial[] the wall-load terms of each lane.
  template <class Params, class History>
  [[gnu::always_inline]] static unsigned die8(const Index* ci, Real rc, Particles& pt, const Params& pw,
                                              History* hist, std::uint8_t* act, Vec3* wall_f,
                                              double* axial, double* radial, Real dt) {
    static_assert(sizeof(History) == sizeof(Vec3), "the history must be the Mindlin xi alone");
    using namespace lanes;
    const V3 x = load8(pt.x.data(), ci);
    const R r = load8(pt.r.data(), ci);
    // sphere_inner_cylinder, sphere_wall (wall at rest)
    const R rho = sqrt(x.x * x.x + x.y * x.y);
    const M off_axis = gt(rho, splat(0));
    const V3 n = select(off_axis, V3{x.x / rho, x.y / rho, splat(0)}, V3{splat(1), splat(0), splat(0)});
    const R delta = -((splat(rc) - rho) - r);
    const M touch = M(~le(delta, splat(0)));  // the scalar loop's test: delta <= 0 is apart
    V3 f = zero3();
    if (touch != 0) {
      const R m = splat(1.0) / load8(pt.inv_m.data(), ci);
      const V3 w = load8(pt.w.data(), ci);
      const V3 vc = (load8(pt.v.data(), ci) - zero3()) + cross(r * w, n);
      const R vn = dot(vc, n);
      const V3 vt = vc - vn * n;
      Vec3* const xi_base = reinterpret_cast<Vec3*>(hist);
      V3 fl, arm, xi_new;
      law8(n, delta, r, m, vn, vt, load8(xi_base, ci), pw, dt, fl, arm, xi_new);
      f = select(touch, fl, zero3());
      store8(xi_base, ci, xi_new, touch);
      store8(pt.f.data(), ci, load8(pt.f.data(), ci) + fl, touch);
      store8(pt.t.data(), ci, load8(pt.t.data(), ci) + r * arm, touch);
    }
    const unsigned apart = unsigned(M(~touch));
    for (unsigned b = apart; b != 0; b &= b - 1) {
      const Index k = ci[__builtin_ctz(b)];
      if (act[k]) {
        hist[k] = History{};
        act[k] = 0;
      }
    }
    for (unsigned b = touch; b != 0; b &= b - 1) act[ci[__builtin_ctz(b)]] = 1;
    store8(wall_f, kIota, f);
    _mm512_storeu_pd(axial, f.z.v);
    const R rad = -(f.x * x.x + f.y * x.y) / rho;
    _mm512_storeu_pd(radial, select(off_axis, rad, zero3().x).v);
    return unsigned(touch);
  }

  /// Law::eval for the touching pairs ks[0..7] of the list: their history, pair force, lever
  /// arm and contact flag, as the scalar pair pass writes them.
  /// Params: .n (NormalHertz) and .t (TangentialParams); History: the Mindlin xi alone (any
  /// law type of this physics, e.g. the benchmark's hand-written one).
  template <class Params, class History>
  [[gnu::always_inline]] static void eval8(const Index* ks, const Particles& pt, const PairList& list,
                                           const Params& pp, History* hist, Vec3* fpair, Vec3* arm,
                                           std::uint8_t* active, Real dt) {
    using namespace lanes;
    Index ia[kWidth], ib[kWidth];
    for (int l = 0; l < kWidth; ++l) {
      ia[l] = list.i[std::size_t(ks[l])];
      ib[l] = list.j[std::size_t(ks[l])];
    }
    const V3 d = load8(pt.x.data(), ib) - load8(pt.x.data(), ia);
    eval8(ks, ia, ib, d, pt, list, pp, hist, fpair, arm, active, dt);
  }

  /// The same for the touching pairs t[q..q+7] of the first sweep, which has their particles
  /// and d = x_j - x_i already (the same bits as loaded here).
  template <class Params, class History>
  [[gnu::always_inline]] static void eval8(const lanes::Touching& t, std::size_t q, const Particles& pt,
                                           const PairList& list, const Params& pp, History* hist,
                                           Vec3* fpair, Vec3* arm, std::uint8_t* active, Real dt) {
    using namespace lanes;
    const V3 d{R{_mm512_loadu_pd(t.dx + q)}, R{_mm512_loadu_pd(t.dy + q)}, R{_mm512_loadu_pd(t.dz + q)}};
    eval8(t.k + q, t.i + q, t.j + q, d, pt, list, pp, hist, fpair, arm, active, dt);
  }

  template <class Params, class History>
  [[gnu::always_inline]] static void eval8(const Index* ks, const Index* ia, const Index* ib,
                                           const lanes::V3& d, const Particles& pt,
                                           const PairList& list, const Params& pp, History* hist,
                                           Vec3* fpair, Vec3* arm, std::uint8_t* active, Real dt) {
    static_assert(sizeof(History) == sizeof(Vec3), "the history must be the Mindlin xi alone");
    using namespace lanes;
    // sphere_sphere
    const R ri = load8(pt.r.data(), ia), rj = load8(pt.r.data(), ib);
    const R dist = sqrt(squared_norm(d));
    const V3 n = select(gt(dist, splat(0)), V3{d.x / dist, d.y / dist, d.z / dist},
                        V3{splat(0), splat(0), splat(1)});
    const R delta = ri + rj - dist;
    const R r_star = ri * rj / (ri + rj);
    const R m_star = load8(list.m_star.data(), ks);
    const V3 wa = load8(pt.w.data(), ia), wb = load8(pt.w.data(), ib);
    const V3 vc = (load8(pt.v.data(), ia) - load8(pt.v.data(), ib)) + cross(ri * wa + rj * wb, n);
    const R vn = dot(vc, n);
    const V3 vt = vc - vn * n;
    Vec3* const xi_base = reinterpret_cast<Vec3*>(hist);
    V3 f, arm_k, xi_new;
    law8(n, delta, r_star, m_star, vn, vt, load8(xi_base, ks), pp, dt, f, arm_k, xi_new);
    store8(xi_base, ks, xi_new);
    store8(fpair, ks, f);
    store8(arm, ks, arm_k);
    for (int l = 0; l < kWidth; ++l) active[ks[l]] = 1;
  }
};

#endif  // DEM_HAVE_LANES

}  // namespace dem
