// The lane form of the paper's law between particles — Thornton & Ning normal, Mindlin in the
// paper's form, constant-torque rolling with its spring, pendular bridge — and the first sweep
// of laws with bridges; the same law with the Hertz normal (NormalHertz::eval) or the incremental
// tangential form (TangentialMindlinIncremental::eval) instead, another rolling slot or no bridge; compiled per x86-64 target like simd/kernels.cpp, whose rules it keeps:
// each lane does the scalar law's IEEE operations in the scalar order (NormalThorntonNing::eval,
// TangentialMindlinPaper::eval, RollingConstantTorque::eval, CapillaryPendular::eval and
// ContactLaw::eval's composition), each branch computed on both sides and selected. The cube
// root of a contact that yields is the solver's own (core/cbrt.hpp), in lanes with its bits;
// a bridge that forms (rare) calls the scalar law's function per lane that takes it.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "simd/paper_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cmath>
#include <cstring>

#include "contact/capillary_bridge.hpp"
#include "simd/dispatch.hpp"
#include "simd/lanes-inl.hpp"

HWY_BEFORE_NAMESPACE();
namespace dem::simd::HWY_NAMESPACE {

/// One double per lane to base[stride id[l]] for the lanes in mask.
template <class I>
HWY_INLINE void store_idx(V v, double* base, const I* id, std::ptrdiff_t stride, unsigned mask = 0xFFu) {
  HWY_ALIGN double a[kN];
  hn::Store(v, D(), a);
  for (std::size_t l = 0; l < kN; ++l)
    if ((mask >> l) & 1u) base[stride * std::ptrdiff_t(id[l])] = a[l];
}

// ---- the first sweep of a law with bridges ------------------------------------------------------

/// kMapped: entry k of list is the pair km[k] (SweepBridged's kmap).
template <bool kMapped>
HWY_INLINE std::size_t sweep_bridged(std::size_t k0, std::size_t k1, const double* x, const PairArrays& list,
                                     const std::uint8_t* active, const Touching& out, std::size_t n, Index* apart,
                                     std::size_t& n_apart, const Index* km) {
  std::size_t k = k0, na = n_apart;
  for (; k + kN <= k1; k += kN) {
    const Index* ia = list.i + k;
    const Index* ib = list.j + k;
    const V3 d = load_idx3(x, ib) - load_idx3(x, ia);
    const V rs = hn::LoadU(D(), list.rsum + k);
    const unsigned touch = bits(hn::Lt(squared_norm(d), rs * rs));
    if constexpr (kMapped) {
      const Index* kk = km + k;
      n = put_touching(out, n, k, ia, ib, d, touch, kk);
      unsigned act = 0;
      for (std::size_t l = 0; l < kN; ++l) act |= unsigned(active[kk[l]] != 0) << l;
      for (unsigned am = act & ~touch; am != 0; am &= am - 1) apart[na++] = kk[__builtin_ctz(am)];
    } else {
      n = put_touching(out, n, k, ia, ib, d, touch);
      for (unsigned am = nonzero_bits(active + k) & ~touch; am != 0; am &= am - 1) apart[na++] = Index(k + std::size_t(__builtin_ctz(am)));
    }
  }
  for (; k < k1; ++k) {  // the scalar tail: the same test, the same bits
    const Index kk = kMapped ? km[k] : Index(k);
    if (touching_one(out, n, k, x, list, kk)) {
      ++n;
    } else if (active[kk]) {
      apart[na++] = kk;
    }
  }
  n_apart = na;
  return n;
}

std::size_t SweepBridged(std::size_t k0, std::size_t k1, const double* x, const PairArrays& list,
                         const std::uint8_t* active, const Touching& out, std::size_t n, Index* apart,
                         std::size_t& n_apart, const Index* kmap) {
  return kmap ? sweep_bridged<true>(k0, k1, x, list, active, out, n, apart, n_apart, kmap)
              : sweep_bridged<false>(k0, k1, x, list, active, out, n, apart, n_apart, nullptr);
}

// ---- Thornton-Ning + Mindlin (paper form) + constant-torque rolling spring + pendular bridge -----
// The same law with EPSD rolling (PaperParams::rolling) takes the EPSD moment instead of the
// springs; without rolling no rolling history is read or written and no moments are stored.

/// RollingConstantTorque::eval's one side (spring form), per lane: m <- m - k0 R^2 w, capped at
/// mu_r R F_n.
HWY_INLINE V3 rolling_side(const V3& m, const V3& w, V r, V k0, V mu_r, V fn) {
  V3 mm = m - (k0 * r * r) * w;
  const V cap = mu_r * r * fn;
  const V n2 = squared_norm(mm);
  const M over = hn::Gt(n2, cap * cap);
  if (any(over)) mm = select(over, mm * (cap / sqrt(n2)), mm);
  return mm;
}

/// RollingEpsd::eval, per lane: the stored moment turned into the contact plane, less
/// k_r dt w_rel,t (k_r = kappa (2 E* a) mu_r^2 R*^2), capped at mu_r R* F_n. wj: zero for a wall.
HWY_INLINE V3 epsd_moment(const V3& m_old, const V3& n, const V3& wi, const V3& wj, V r_star, V a, V fn,
                          double e_star, double mu_r_s, double kappa, double dt) {
  const V3 wr = wi - wj;
  const V3 wt = wr - dot(wr, n) * n;
  const V mu_r = splat(mu_r_s);
  const V kr = splat(kappa) * (splat(2.0) * splat(e_star) * a) * mu_r * mu_r * r_star * r_star;
  V3 m = rotate_into_plane(m_old, n) - (kr * splat(dt)) * wt;
  const V cap = mu_r * r_star * fn;
  const V n2 = squared_norm(m);
  const M over = hn::Gt(n2, cap * cap);
  if (any(over)) m = select(over, m * (cap / sqrt(n2)), m);
  return m;
}

HWY_INLINE V3 neg(const V3& a) { return {hn::Neg(a.x), hn::Neg(a.y), hn::Neg(a.z)}; }

/// NormalThorntonNing::eval, per lane, from the overlap, R* and the stored delta_max, R_p and
/// delta_p: F_n, the contact radius, whether the lane loads on its virgin curve and, for those
/// lanes, the new R_p and delta_p. The cube root of the lanes that yield (only lanes in `take`)
/// is dem::cbrt's, in lanes.
struct ThorntonNing {
  V fn, a, r_p, delta_p;
  M virgin;
};
HWY_INLINE ThorntonNing thornton_ning(V delta, V r_star, V dm, V rp_old, V dp_old, const PaperParams& pp, M take) {
  const V e_star = splat(pp.e_star);
  const M virgin = hn::Ge(delta, dm);
  // each curve only where a lane is on it (a dense compaction loads nearly every contact on its
  // virgin curve; an unloaded compact's contacts are on their unloading curves)
  V fn_v = zero(), a_v = zero(), rp_v = zero(), dp_v = zero();
  if (!hn::AllFalse(D(), virgin)) {
    const V dy = splat(pp.c_y) * r_star;
    a_v = sqrt(r_star * delta);
    const M elastic = hn::Lt(delta, dy);
    const V fn_el = splat(4.0 / 3.0) * e_star * a_v * delta;
    fn_v = fn_el;
    const M yields = hn::And(hn::AndNot(elastic, virgin), take);
    if (any(yields)) {
      const V fn_pl = splat(pp.k_fy) * r_star * r_star + splat(kPi) * splat(pp.p_y) * r_star * (delta - dy);
      const V rp_pl = splat(4.0) * e_star * a_v * a_v * a_v / (splat(3.0) * fn_pl);
      const V x = splat(3.0) * fn_pl / (splat(4.0) * e_star * sqrt(rp_pl));
      const V x2 = x * x;
      M odd;
      V root = cbrt(x2, odd);
      if (const unsigned ob = bits(hn::And(odd, yields))) {  // no yielding contact has one
        HWY_ALIGN double r2[kN];
        hn::Store(x2, D(), r2);
        HWY_ALIGN double rr[kN];
        hn::Store(root, D(), rr);
        for (std::size_t l = 0; l < kN; ++l)
          if ((ob >> l) & 1u) rr[l] = dem::cbrt(r2[l]);
        root = hn::Load(D(), rr);
      }
      fn_v = select(elastic, fn_el, fn_pl);
      rp_v = select(elastic, zero(), rp_pl);
      dp_v = select(elastic, zero(), delta - root);
    }
  }
  if (hn::AllTrue(D(), virgin)) return {fn_v, a_v, rp_v, dp_v, virgin};
  // elastic unloading / reloading on the (R_p, delta_p) curve; inside the dent no force
  const V rp_u = select(hn::Gt(rp_old, zero()), rp_old, r_star);
  const V e_u = delta - dp_old;
  const M dent = hn::Le(e_u, zero());
  const V a_u = sqrt(rp_u * e_u);
  const V fn_u = splat(4.0 / 3.0) * e_star * a_u * e_u;
  return {select(virgin, fn_v, select(dent, zero(), fn_u)), select(virgin, a_v, select(dent, zero(), a_u)), rp_v,
          dp_v, virgin};
}

/// The tangential slot, per lane: TangentialMindlinPaper::eval or TangentialMindlinIncremental::eval
/// from the stored vector (xi or F_t) to the force on i and the new stored vector.
HWY_INLINE void tangential(const PaperParams& pp, const V3& n, const V3& vt, const V3& old, V fn, V a, double dt,
                           V3& ft, V3& stored) {
  if (pp.tangential == PaperTangential::kIncremental)
    mindlin_incremental(n, vt, old, fn, a, pp.mu, pp.g_star, dt, ft, stored);
  else
    mindlin_paper(n, vt, old, fn, a, pp.mu, pp.g_star, dt, ft, stored);
}

/// The history of the lanes in mask that loaded on their virgin curve: delta_max, F_max, R_p,
/// delta_p.
template <class I>
HWY_INLINE void store_thornton_ning(const ThorntonNing& tn, V delta, double* hb, const I* id, const PaperLayout& L,
                                    unsigned mask, std::ptrdiff_t stride) {
  if (mask == 0) return;
  store_idx(delta, hb + L.delta_max, id, stride, mask);
  store_idx(tn.fn, hb + L.f_max, id, stride, mask);
  store_idx(tn.r_p, hb + L.r_p, id, stride, mask);
  store_idx(tn.delta_p, hb + L.delta_p, id, stride, mask);
}

std::size_t PaperPairs(const Touching& t, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                       const PaperParams& pp, const PaperLayout& L, const PaperState& st, double dt) {
  const CapillaryPendular::Params bp{pp.gamma_cos, pp.theta, pp.phi, pp.s_min, false, false};
  const std::ptrdiff_t S = L.stride;
  const bool rolling = pp.rolling != PaperRolling::kOff;  // without it no moments are written
  const bool epsd = pp.rolling == PaperRolling::kEpsd;
  const bool hertz = pp.normal == PaperNormal::kHertz;
  double* const hb = st.hist;
  const V e_star = splat(pp.e_star);
  std::size_t q = q0;
  for (; q + kN <= q1; q += kN) {
    const Index* ks = t.k + q;
    // each lane's offsets into the histories and the force slots, once a batch: the stores
    // below may alias the index arrays (vector stores), the local offsets they cannot
    HWY_ALIGN std::ptrdiff_t hk[kN], o3[kN];
    for (std::size_t l = 0; l < kN; ++l) hk[l] = S * std::ptrdiff_t(ks[l]), o3[l] = 3 * std::ptrdiff_t(ks[l]);
    const Index* ia = t.i + q;
    const Index* ib = t.j + q;
    if (q + 3 * kN <= q1) {  // the histories two batches ahead (~2 cache lines a pair)
      for (std::size_t l = 2 * kN; l < 3 * kN; ++l) {
        const char* h = reinterpret_cast<const char*>(hb + S * std::ptrdiff_t(ks[l]));
        __builtin_prefetch(h, 1);
        __builtin_prefetch(h + 64, 1);
        __builtin_prefetch(h + S * sizeof(double) - 1, 1);
      }
    }
    const V3 d{hn::LoadU(D(), t.dx + q), hn::LoadU(D(), t.dy + q), hn::LoadU(D(), t.dz + q)};
    // sphere_sphere
    const V ri = load_idx(p.r, ia), rj = load_idx(p.r, ib);
    const PairGeometry g = sphere_sphere(d, ri, rj);
    const V3& n = g.n;
    const V delta = g.delta;
    const V r_star = ri * rj / (ri + rj);
    const V r_bridge = splat(2) * r_star;
    const V3 wa = load_idx3(p.w, ia), wb = load_idx3(p.w, ib);
    const V3 vc = (load_idx3(p.v, ia) - load_idx3(p.v, ib)) + cross(ri * wa + rj * wb, n);
    const V vn = dot(vc, n);
    const V3 vt = vc - vn * n;

    // NormalThorntonNing::eval, or NormalHertz::eval
    V fn, a;
    if (hertz) {
      hertz_normal(delta, r_star, load_idx(st.m_star, ks), vn, pp.e_star, pp.beta, fn, a);
    } else {
      const ThorntonNing tn = thornton_ning(delta, r_star, load_idx(hb + L.delta_max, hk),
                                            load_idx(hb + L.r_p, hk), load_idx(hb + L.delta_p, hk), pp,
                                            hn::FirstN(D(), kN));
      fn = tn.fn, a = tn.a;
      store_thornton_ning(tn, delta, hb, hk, L, bits(tn.virgin), 1);
    }

    // TangentialMindlinPaper::eval, or TangentialMindlinIncremental::eval
    V3 ft, xi_new;
    tangential(pp, n, vt, load_idx3(hb + L.xi, hk, 1), fn, a, dt, ft, xi_new);
    store_idx3(xi_new, hb + L.xi, hk, 0xFFu, 1);

    // RollingConstantTorque::eval, spring form: k_r,i dt = kappa (2 E* a) mu_r^2 R_i^2 dt
    V3 mi = zero3(), mj = zero3();
    if (epsd) {  // RollingEpsd::eval: +M on i, -M on j
      mi = epsd_moment(load_idx3(hb + L.mi, hk, 1), n, wa, wb, r_star, a, fn, pp.e_star, pp.mu_r, pp.kappa, dt);
      mj = neg(mi);
      store_idx3(mi, hb + L.mi, hk, 0xFFu, 1);
    } else if (rolling) {
      const V mu_r = splat(pp.mu_r);
      const V k0 = splat(pp.kappa) * (splat(2.0) * e_star * a) * mu_r * mu_r * splat(dt);
      mi = rolling_side(load_idx3(hb + L.mi, hk, 1), wa, ri, k0, mu_r, fn);
      mj = rolling_side(load_idx3(hb + L.mj, hk, 1), wb, rj, k0, mu_r, fn);
      store_idx3(mi, hb + L.mi, hk, 0xFFu, 1);
      store_idx3(mj, hb + L.mj, hk, 0xFFu, 1);
    }

    // ContactLaw::eval without a bridge: F = -F_n n + F_t
    if (!pp.bridge) {
      store_idx3(hn::Neg(fn) * n + ft, st.f, o3, 0xFFu, 1);
      store_idx3(cross(n, ft), st.arm, o3, 0xFFu, 1);
      if (rolling) {
        store_idx3(mi, st.mi, o3, 0xFFu, 1);
        store_idx3(mj, st.mj, o3, 0xFFu, 1);
      }
      for (std::size_t l = 0; l < kN; ++l) st.active[ks[l]] = 1;
      continue;
    }
    // CapillaryPendular::eval: a touching pair without a bridge forms one
    const M form = hn::And(hn::Gt(delta, zero()), hn::Eq(load_idx(hb + L.volume, hk), zero()));
    if (any(form)) {
      const unsigned fb = bits(form);
      for (std::size_t l = 0; l < kN; ++l) {
        if (!((fb >> l) & 1u)) continue;
        double* h = hb + S * std::ptrdiff_t(ks[l]);
        h[L.volume] = CapillaryPendular::bridge_volume(bp, p.r[ia[l]], p.r[ib[l]], false);
        h[L.s_rup] = CapillaryPendular::rupture_gap(bp, h[L.volume]);
      }
    }
    const V vol = load_idx(hb + L.volume, hk), s_rup = load_idx(hb + L.s_rup, hk);
    const M live = hn::Ne(vol, zero());
    const V gap = hn::Neg(delta);
    const M rupture = hn::And(live, hn::Ge(gap, s_rup));
    const V s = max(gap, splat(pp.s_min));
    const V fc_live = splat(2 * kPi) * r_bridge * splat(pp.gamma_cos) *
                      (splat(1) - splat(1) / sqrt(splat(1) + splat(2) * vol / (splat(kPi) * r_bridge * s * s)));
    const V fc = select(hn::AndNot(rupture, live), fc_live, zero());
    const unsigned rb = bits(rupture);
    if (rb != 0) {
      store_idx(zero(), hb + L.volume, hk, 1, rb);
      store_idx(zero(), hb + L.s_rup, hk, 1, rb);
    }

    // ContactLaw::eval
    const V3 f = (hn::Neg(fn) * n + ft) + fc * n;
    store_idx3(f, st.f, o3, 0xFFu, 1);
    store_idx3(cross(n, ft), st.arm, o3, 0xFFu, 1);
    if (rolling) {
      store_idx3(mi, st.mi, o3, 0xFFu, 1);
      store_idx3(mj, st.mj, o3, 0xFFu, 1);
    }
    for (std::size_t l = 0; l < kN; ++l) st.active[ks[l]] = 1;
  }
  return q;
}

// ---- pairs apart: the bridge alone ---------------------------------------------------------------

/// ContactLaw::eval_separated and the engine's apart_pair, per lane, on the pairs apart[q0, q1)
/// that were active: a held bridge pulls (f = F_c n) until its rupture gap, the contact's
/// histories are cleared; a pair without a bridge is reset.
std::size_t PaperApart(const Index* apart, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                       const PairArrays& list, const PaperParams& pp, const PaperLayout& L, const PaperState& st) {
  const std::ptrdiff_t S = L.stride;
  double* const hb = st.hist;
  std::size_t q = q0;
  if (!pp.bridge) {  // nothing holds apart: each pair that left contact is reset (apart_pair)
    for (; q + kN <= q1; q += kN) {
      const Index* ks = apart + q;
      for (std::size_t l = 0; l < kN; ++l) {
        std::memset(hb + S * std::ptrdiff_t(ks[l]), 0, std::size_t(S) * sizeof(double));
        st.active[ks[l]] = 0;
      }
      store_idx3(zero3(), st.f, ks);
      store_idx3(zero3(), st.arm, ks);
      if (pp.rolling != PaperRolling::kOff) {
        store_idx3(zero3(), st.mi, ks);
        store_idx3(zero3(), st.mj, ks);
      }
    }
    return q;
  }
  for (; q + kN <= q1; q += kN) {
    const Index* ks = apart + q;
    HWY_ALIGN Index ia[kN], ib[kN];
    for (std::size_t l = 0; l < kN; ++l) ia[l] = list.i[ks[l]], ib[l] = list.j[ks[l]];
    const V3 d = load_idx3(p.x, ib) - load_idx3(p.x, ia);
    const V ri = load_idx(p.r, ia), rj = load_idx(p.r, ib);
    const PairGeometry g = sphere_sphere(d, ri, rj);
    const V3& n = g.n;
    const V delta = g.delta;
    const V r_bridge = splat(2) * (ri * rj / (ri + rj));
    const V vol = load_idx(hb + L.volume, ks, S), s_rup = load_idx(hb + L.s_rup, ks, S);
    const M bridged = hn::Gt(vol, zero());  // ContactLaw::bridged
    const V gap = hn::Neg(delta);
    const M live = hn::Ne(vol, zero());
    const M rupture = hn::And(live, hn::Ge(gap, s_rup));
    const V s = max(gap, splat(pp.s_min));
    const V fc_live = splat(2 * kPi) * r_bridge * splat(pp.gamma_cos) *
                      (splat(1) - splat(1) / sqrt(splat(1) + splat(2) * vol / (splat(kPi) * r_bridge * s * s)));
    const V fc = select(hn::AndNot(rupture, live), fc_live, zero());
    // a bridged pair: f = F_c n (zero once ruptured), the histories but the bridge's cleared;
    // one without: everything zero
    const V3 f = select(bridged, fc * n, zero3());
    const M holds = hn::AndNot(rupture, bridged);
    const V vol_new = select(holds, vol, zero()), s_rup_new = select(holds, s_rup, zero());
    HWY_ALIGN double vn[kN], sn[kN];
    hn::Store(vol_new, D(), vn);
    hn::Store(s_rup_new, D(), sn);
    const unsigned keep = bits(hn::And(holds, hn::Gt(vol_new, zero())));
    for (std::size_t l = 0; l < kN; ++l) {
      double* h = hb + S * std::ptrdiff_t(ks[l]);
      std::memset(h, 0, std::size_t(S) * sizeof(double));
      h[L.volume] = vn[l];
      h[L.s_rup] = sn[l];
      st.active[ks[l]] = std::uint8_t((keep >> l) & 1u);
    }
    store_idx3(f, st.f, ks);
    store_idx3(zero3(), st.arm, ks);
    if (pp.rolling != PaperRolling::kOff) {  // a law with rolling: its moments
      store_idx3(zero3(), st.mi, ks);
      store_idx3(zero3(), st.mj, ks);
    }
  }
  return q;
}

// ---- the die: a particle against the inner surface of the cylinder -------------------------------

/// The die's candidates cand[q0, q1) (distinct particles) in full batches, as the engine's scalar
/// wall loop does them with the paper's law (pw: the wall's parameters, the bridge in its wall
/// form): a touching particle gets the law (TN on R* = R, Mindlin, the rolling spring of its own
/// side, the wall bridge), one apart that holds a bridge its pull until the rupture gap, one that
/// left contact a reset; forces, torques and rolling moments added to the particle, wall_f and
/// wall_touch written, the load terms summed in candidate order.
std::size_t PaperDie(const Index* cand, std::size_t q0, std::size_t q1, double rc, const ParticleArrays& p,
                     const PaperParams& pw, bool exact_wall, const PaperLayout& L, double* hb, std::uint8_t* act,
                     double* roll, double* wall_f, std::uint8_t* wall_touch, WallLoadSums& acc, double dt) {
  const CapillaryPendular::Params bp{pw.gamma_cos, pw.theta, pw.phi, pw.s_min, true, exact_wall};
  const std::ptrdiff_t S = L.stride;
  const bool rolling = pw.rolling != PaperRolling::kOff;  // without it roll is not touched
  const V e_star = splat(pw.e_star);
  std::size_t q = q0;
  for (; q + kN <= q1; q += kN) {
    const Index* ci = cand + q;
    HWY_ALIGN std::ptrdiff_t hk[kN];  // the lanes' history offsets, once a batch (as PaperPairs)
    for (std::size_t l = 0; l < kN; ++l) hk[l] = S * std::ptrdiff_t(ci[l]);
    const V3 x = load_idx3(p.x, ci);
    const V r = load_idx(p.r, ci);
    // sphere_inner_cylinder, sphere_wall (wall at rest)
    const DieGeometry g = inner_cylinder(x, r, rc);
    const V rho = g.rho;
    const M off_axis = g.off_axis;
    const V3& n = g.n;
    const V delta = g.delta;
    const M touch_m = hn::Not(hn::Le(delta, splat(0)));
    const unsigned touch = bits(touch_m);
    const bool bridge = pw.bridge;
    const V vol0 = bridge ? load_idx(hb + L.volume, hk) : zero();
    const unsigned bridged = bridge ? bits(hn::Gt(vol0, zero())) & ~touch : 0u;
    unsigned was = 0;
    for (std::size_t l = 0; l < kN; ++l) was |= unsigned(act[ci[l]] != 0) << l;
    if ((touch | bridged) == 0) {  // all apart, none bridged (most of a falling column's batches)
      // what the lane loop below does for such a lane; the load sums would add +0 to sums that
      // are never -0 (they start at +0, and x + y is -0 only for two negative zeros)
      for (std::size_t l = 0; l < kN; ++l) {
        if ((was >> l) & 1u) {
          std::memset(hb + S * std::ptrdiff_t(ci[l]), 0, std::size_t(S) * sizeof(double));
          act[ci[l]] = 0;
        }
        std::memset(wall_f + 3 * (q + l), 0, 3 * sizeof(double));
        wall_touch[q + l] = 0;
      }
      continue;
    }
    V3 f = zero3(), arm = zero3(), mi = zero3();
    if (touch != 0) {
      const V3 w = load_idx3(p.w, ci);
      const V3 vc = (load_idx3(p.v, ci) - zero3()) + cross(r * w, n);
      const V vn = dot(vc, n);
      const V3 vt = vc - vn * n;
      // NormalThorntonNing::eval on R* = R, or NormalHertz::eval on R* = R, m* = m
      V fn, a;
      if (pw.normal == PaperNormal::kHertz) {
        hertz_normal(delta, r, splat(1.0) / load_idx(p.inv_m, ci), vn, pw.e_star, pw.beta, fn, a);
      } else {
        const ThorntonNing tn = thornton_ning(delta, r, load_idx(hb + L.delta_max, hk),
                                              load_idx(hb + L.r_p, hk), load_idx(hb + L.delta_p, hk), pw, touch_m);
        fn = tn.fn, a = tn.a;
        store_thornton_ning(tn, delta, hb, hk, L, bits(tn.virgin) & touch, 1);
      }
      // TangentialMindlinPaper::eval, or TangentialMindlinIncremental::eval
      V3 ft, xi_new;
      tangential(pw, n, vt, load_idx3(hb + L.xi, hk, 1), fn, a, dt, ft, xi_new);
      store_idx3(xi_new, hb + L.xi, hk, touch, 1);
      // RollingConstantTorque::eval: the particle's side (the wall's, R = 0, carries nothing);
      // RollingEpsd::eval on R* = R with the wall at rest
      if (pw.rolling == PaperRolling::kEpsd) {
        mi = epsd_moment(load_idx3(hb + L.mi, hk, 1), n, w, zero3(), r, a, fn, pw.e_star, pw.mu_r, pw.kappa, dt);
        store_idx3(mi, hb + L.mi, hk, touch, 1);
      } else if (rolling) {
        const V mu_r = splat(pw.mu_r);
        const V k0 = splat(pw.kappa) * (splat(2.0) * e_star * a) * mu_r * mu_r * splat(dt);
        mi = rolling_side(load_idx3(hb + L.mi, hk, 1), w, r, k0, mu_r, fn);
        store_idx3(mi, hb + L.mi, hk, touch, 1);
      }
      // CapillaryPendular::eval, the wall form: a touching particle without a bridge forms one
      const unsigned fb = bridge ? bits(hn::Eq(vol0, zero())) & touch : 0u;
      for (std::size_t l = 0; l < kN; ++l) {
        if (!((fb >> l) & 1u)) continue;
        double* h = hb + S * std::ptrdiff_t(ci[l]);
        h[L.volume] = CapillaryPendular::bridge_volume(bp, p.r[ci[l]], 0.0, true);
        h[L.s_rup] = CapillaryPendular::rupture_gap(bp, h[L.volume]);
      }
      f = hn::Neg(fn) * n + ft;
      arm = cross(n, ft);
    }
    // the bridge, touching or apart (CapillaryPendular::eval; wall form)
    V fc = zero();
    const unsigned with_bridge = bridge ? touch | bridged : 0u;
    M rupture = hn::Not(hn::FirstN(D(), kN));
    if (with_bridge != 0) {
      const V vol = load_idx(hb + L.volume, hk), s_rup = load_idx(hb + L.s_rup, hk);
      const M live = hn::Ne(vol, zero());
      const V gap = hn::Neg(delta);
      rupture = hn::And(live, hn::Ge(gap, s_rup));
      const V sg = max(gap, splat(pw.s_min));
      V fc_live;
      if (exact_wall) {
        const V dd = hn::Neg(sg) + sqrt(sg * sg + vol / (splat(kPi) * r));
        fc_live = splat(4 * kPi) * r * splat(pw.gamma_cos) / (splat(1) + sg / dd);
      } else {
        fc_live = splat(4 * kPi) * r * splat(pw.gamma_cos) / (splat(1) + sg * sqrt(splat(kPi) * r / vol));
      }
      fc = select(hn::AndNot(rupture, live), fc_live, zero());
    }
    const M touch_v = touch_m;
    if (bridge)
      f = select(touch_v, f + fc * n, fc * n);  // touching: ContactLaw::eval; apart: eval_separated
    else
      f = select(touch_v, f, zero3());  // without a bridge: -F_n n + F_t, nothing apart
    const unsigned rup = bits(rupture);
    HWY_ALIGN double fa[3 * kN], ta[3 * kN], ma[3 * kN], axial[kN], radial[kN];
    store_rows(f, fa);
    store_rows(arm, ta);
    store_rows(mi, ma);
    hn::Store(f.z, D(), axial);
    const V rad = hn::Neg(f.x * x.x + f.y * x.y) / rho;
    hn::Store(select(off_axis, rad, zero()), D(), radial);
    for (std::size_t l = 0; l < kN; ++l) {  // the scalar wall loop's order
      const std::size_t i = std::size_t(ci[l]);
      double* h = hb + S * std::ptrdiff_t(i);
      double* fl = fa + 3 * l;
      const unsigned tl = (touch >> l) & 1u;
      if (tl) {
        if ((rup >> l) & 1u) h[L.volume] = h[L.s_rup] = 0;
        act[i] = 1;
        const double ri = p.r[i];
        for (int c = 0; c < 3; ++c) {
          p.f[3 * i + c] += fl[c];
          p.t[3 * i + c] += ri * ta[3 * l + c];
          if (rolling) roll[3 * i + c] += ma[3 * l + c];
        }
      } else if ((bridged >> l) & 1u) {
        const double v = (rup >> l) & 1u ? 0.0 : h[L.volume], sr = (rup >> l) & 1u ? 0.0 : h[L.s_rup];
        std::memset(h, 0, std::size_t(S) * sizeof(double));
        h[L.volume] = v;
        h[L.s_rup] = sr;
        act[i] = std::uint8_t(v > 0);
        for (int c = 0; c < 3; ++c) p.f[3 * i + c] += fl[c];
      } else {
        if ((was >> l) & 1u) {
          std::memset(h, 0, std::size_t(S) * sizeof(double));
          act[i] = 0;
        }
        fl[0] = fl[1] = fl[2] = 0;
        axial[l] = 0;
        radial[l] = 0;
      }
      std::memcpy(wall_f + 3 * (q + l), fl, 3 * sizeof(double));
      wall_touch[q + l] = std::uint8_t(tl);
      acc.n += tl;
      acc.axial += axial[l];
      acc.radial += radial[l];
    }
  }
  return q;
}

// ---- the cube root, a batch at a time (the tests compare it with dem::cbrt) ----------------------

void CbrtLanes(const double* x, double* out, std::size_t n) {
  std::size_t k = 0;
  for (; k + kN <= n; k += kN) {
    M odd;
    hn::StoreU(cbrt(hn::LoadU(D(), x + k), odd), D(), out + k);
    const unsigned ob = bits(odd);
    for (std::size_t l = 0; l < kN; ++l)
      if ((ob >> l) & 1u) out[k + l] = dem::cbrt(x[k + l]);
  }
  for (; k < n; ++k) out[k] = dem::cbrt(x[k]);
}

}  // namespace dem::simd::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace dem::simd {

HWY_EXPORT(SweepBridged);
HWY_EXPORT(PaperPairs);
HWY_EXPORT(PaperApart);
HWY_EXPORT(PaperDie);
HWY_EXPORT(CbrtLanes);

void cbrt_lanes(const double* x, double* out, std::size_t n) { HWY_DYNAMIC_DISPATCH(CbrtLanes)(x, out, n); }

std::size_t sweep_bridged(std::size_t k0, std::size_t k1, const double* x, const PairArrays& list,
                          const std::uint8_t* active, const Touching& out, std::size_t n_touch, Index* apart,
                          std::size_t& n_apart, const Index* kmap) {
  return HWY_DYNAMIC_DISPATCH(SweepBridged)(k0, k1, x, list, active, out, n_touch, apart, n_apart, kmap);
}
std::size_t paper_pairs(const Touching& t, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                        const PaperParams& pp, const PaperLayout& layout, const PaperState& st, double dt) {
  return HWY_DYNAMIC_DISPATCH(PaperPairs)(t, q0, q1, p, pp, layout, st, dt);
}

std::size_t paper_apart(const Index* apart, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                        const PairArrays& list, const PaperParams& pp, const PaperLayout& layout,
                        const PaperState& st) {
  return HWY_DYNAMIC_DISPATCH(PaperApart)(apart, q0, q1, p, list, pp, layout, st);
}

std::size_t paper_die(const Index* cand, std::size_t q0, std::size_t q1, double rc, const ParticleArrays& p,
                      const PaperParams& pw, bool exact_wall, const PaperLayout& layout, double* hist,
                      std::uint8_t* act, double* roll, double* wall_f, std::uint8_t* wall_touch, WallLoadSums& acc,
                      double dt) {
  return HWY_DYNAMIC_DISPATCH(PaperDie)(cand, q0, q1, rc, p, pw, exact_wall, layout, hist, act, roll, wall_f,
                                        wall_touch, acc, dt);
}

}  // namespace dem::simd
#endif  // HWY_ONCE
