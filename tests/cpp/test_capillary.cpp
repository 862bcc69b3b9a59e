// Pendular liquid bridges (PHYSICS.md "Capillary force"; physics-notes section 3).
//
// Closed forms, written here independently of solver/contact/capillary_bridge.hpp:
//   pair (Rabinovich 2005 / Lambert 2008 eq 65):  F = 2 pi R gc / (1 + S/(2 d_sp)),
//     d_sp = S/2 (-1 + sqrt(1 + 2V/(pi R S^2))),  R = 2 R_i R_j/(R_i + R_j)
//     (= 2 pi R gc [1 - 1/sqrt(1 + 2V/(pi R S^2))], the spec's form)
//   wall, short (the paper's):  F = 4 pi R gc / (1 + S sqrt(pi R / V))
//   wall, exact:                F = 4 pi R gc / (1 + S/d),  d = -S + sqrt(S^2 + V/(pi R))
//   gc = gamma cos(theta); S <- max(S, S_min).
//   Volume (Shi & McCarthy 2008): V = 1/2 phi V_pi [1 - sqrt(1 - R_j^2/(R_i+R_j)^2)]
//     + 1/2 phi V_pj [1 - sqrt(1 - R_i^2/(R_i+R_j)^2)]; wall: 1/2 phi V_pi.
//   Rupture (Lian et al. 1993): S_rup = (1 + theta/2) V^{1/3}.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "contact/law_select.hpp"
#include "core/system.hpp"
#include "neighbors/verlet_list.hpp"

namespace {

using dem::Real;
using dem::Vec3;
using Cap = dem::CapillaryPendular;
constexpr Real kPi = dem::kPi;

struct SingleThread {
  int saved = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(saved); }
};

constexpr Real kGamma = 0.073, kPhi = 0.05;
const dem::Material kMat{2500, 1.0e9, 0.30};

Real vp(Real r) { return 4.0 / 3.0 * kPi * r * r * r; }

// ---- independent closed forms
Real ref_volume(Real ri, Real rj) {
  const Real s = ri + rj;
  return 0.5 * kPhi * vp(ri) * (1 - std::sqrt(1 - (rj / s) * (rj / s))) +
         0.5 * kPhi * vp(rj) * (1 - std::sqrt(1 - (ri / s) * (ri / s)));
}
Real ref_wall_volume(Real r) { return 0.5 * kPhi * vp(r); }
Real ref_srup(Real theta, Real v) { return (1 + theta / 2) * std::cbrt(v); }
Real ref_pair(Real gc, Real rb, Real s, Real v, Real s_min) {
  s = std::max(s, s_min);
  const Real dsp = 0.5 * s * (-1 + std::sqrt(1 + 2 * v / (kPi * rb * s * s)));
  return 2 * kPi * rb * gc / (1 + s / (2 * dsp));
}
Real ref_pair_spec_form(Real gc, Real rb, Real s, Real v, Real s_min) {
  s = std::max(s, s_min);
  return 2 * kPi * rb * gc * (1 - 1 / std::sqrt(1 + 2 * v / (kPi * rb * s * s)));
}
Real ref_wall_short(Real gc, Real r, Real s, Real v, Real s_min) {
  s = std::max(s, s_min);
  return 4 * kPi * r * gc / (1 + s * std::sqrt(kPi * r / v));
}
Real ref_wall_exact(Real gc, Real r, Real s, Real v, Real s_min) {
  s = std::max(s, s_min);
  const Real d = -s + std::sqrt(s * s + v / (kPi * r));
  return 4 * kPi * r * gc / (1 + s / d);
}

dem::InteractionSpec spec(bool wall, Real theta, Real s_min, bool exact = false) {
  dem::InteractionSpec s = wall ? dem::mix_rigid(kMat, 0.3, 1.0) : dem::mix(kMat, kMat, 0.3, 1.0);
  s.gamma_cos = kGamma * std::cos(theta);
  s.contact_angle = theta;
  s.liquid_fraction = kPhi;
  s.s_min = s_min;
  s.wall = wall;
  s.exact_wall_bridge = exact;
  return s;
}

Real rel(Real a, Real b) { return std::abs(a - b) / std::abs(b); }

// ---------------------------------------------------------------- force law
// The law through CapillaryPendular::eval on the solver's own geometry (so R =
// 2 R_i R_j/(R_i+R_j) comes from sphere_sphere), bridge formed at a touching
// geometry first. 1e-12: the same closed form evaluated two ways; only rounding.
TEST(CapillaryForceLaw, PairMatchesClosedFormAtSeveralGaps) {
  const Real theta = 0.3, s_min = 1e-6;
  const Cap::Params p = Cap::Params::make(spec(false, theta, s_min));
  for (auto [ri, rj] : {std::pair{1e-3, 1e-3}, std::pair{1e-3, 0.5e-3}, std::pair{0.4e-3, 1.2e-3}}) {
    SCOPED_TRACE(::testing::Message() << "R_i = " << ri << ", R_j = " << rj);
    const Real rb = 2 * ri * rj / (ri + rj), v = ref_volume(ri, rj);
    Cap::History h;
    const auto geo = [&](Real s) {
      return dem::sphere_sphere(Vec3::Zero(), (ri + rj + s) * Vec3(0.6, 0, 0.8), ri, rj,
                                Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1.0);
    };
    EXPECT_GT(Cap::eval(geo(-1e-8), p, h), 0.0);  // touching: forms
    EXPECT_LE(rel(h.volume, v), 1e-13);
    EXPECT_LE(rel(h.s_rup, ref_srup(theta, v)), 1e-13);
    for (Real sr : {0.0, 0.01, 0.05, 0.1, 0.2}) {
      const Real s = sr * ri;
      ASSERT_LT(s, h.s_rup);
      // the solver's gap from the positions (rounding ~1e-19 m); the references use it
      const dem::ContactGeometry g = geo(s);
      const Real sg = -g.delta;
      ASSERT_NEAR(sg, s, 1e-15);
      const Real f = Cap::eval(g, p, h);
      const Real f_ref = ref_pair(kGamma * std::cos(theta), rb, sg, v, s_min);
      EXPECT_LE(rel(f, f_ref), 1e-12) << "S/R = " << sr << ": " << f << " vs " << f_ref;
      EXPECT_LE(rel(f, ref_pair_spec_form(kGamma * std::cos(theta), rb, sg, v, s_min)), 1e-12);
      EXPECT_LE(rel(Cap::force(p, rb, sg, v), f_ref), 1e-12);
    }
  }
}

TEST(CapillaryForceLaw, WallShortAndExactFormsMatchClosedForm) {
  const Real theta = 0.3, s_min = 1e-6, r = 1e-3;
  const Real gc = kGamma * std::cos(theta), v = ref_wall_volume(r);
  for (bool exact : {false, true}) {
    SCOPED_TRACE(exact ? "exact" : "short");
    const Cap::Params p = Cap::Params::make(spec(true, theta, s_min, exact));
    Cap::History h;
    const auto geo = [&](Real s) {
      return dem::sphere_plane(0.0, true, Vec3(0, 0, r + s), r, Vec3::Zero(), Vec3::Zero(), 0.0, 1.0);
    };
    EXPECT_GT(Cap::eval(geo(-1e-8), p, h), 0.0);
    EXPECT_LE(rel(h.volume, v), 1e-13);
    EXPECT_LE(rel(h.s_rup, ref_srup(theta, v)), 1e-13);
    for (Real sr : {0.0, 0.01, 0.05, 0.1, 0.2}) {
      const Real s = sr * r;
      const dem::ContactGeometry g = geo(s);
      const Real sg = -g.delta;
      ASSERT_NEAR(sg, s, 1e-15);
      const Real f = Cap::eval(g, p, h);
      const Real f_ref = exact ? ref_wall_exact(gc, r, sg, v, s_min) : ref_wall_short(gc, r, sg, v, s_min);
      EXPECT_LE(rel(f, f_ref), 1e-12) << "S/R = " << sr << ": " << f << " vs " << f_ref;
    }
  }
}

// physics-notes section 3 tabulates F/(4 pi R gc) for a wall bridge with V = 0.0067 V_p:
// S/R = 0.05: exact 0.53, short 0.65; 0.1: 0.27 / 0.49; 0.30: exact 0.045 (our
// evaluation gives 0.0462, the notes' last digit is off by one), short 0.24. Two
// printed digits: +-0.005 (+-0.0015 for the 0.045 entry).
TEST(CapillaryForceLaw, WallFormsReproduceTheNotesTable) {
  const Real r = 1e-3, v = 0.0067 * vp(r);
  const Cap::Params ps = Cap::Params::make(spec(true, 0.0, 1e-9, false));
  const Cap::Params pe = Cap::Params::make(spec(true, 0.0, 1e-9, true));
  const Real f0 = 4 * kPi * r * kGamma;
  EXPECT_NEAR(Cap::force(pe, r, 0.05 * r, v) / f0, 0.53, 0.005);
  EXPECT_NEAR(Cap::force(ps, r, 0.05 * r, v) / f0, 0.65, 0.005);
  EXPECT_NEAR(Cap::force(pe, r, 0.10 * r, v) / f0, 0.27, 0.005);
  EXPECT_NEAR(Cap::force(ps, r, 0.10 * r, v) / f0, 0.49, 0.005);
  EXPECT_NEAR(Cap::force(pe, r, 0.30 * r, v) / f0, 0.045, 0.0015);
  EXPECT_NEAR(Cap::force(ps, r, 0.30 * r, v) / f0, 0.24, 0.005);
}

// S -> 0: the pair force tends to 2 pi R gc, the wall force to 4 pi R gc; at and below
// S_min (touching or overlapping surfaces) the force is F(S_min), bit for bit.
// Bounds of the limit: 1 - F/F0 = 1/sqrt(1 + c/S^2) <= S/sqrt(c), c = 2V/(pi R) (pair);
// x/(1+x) <= x, x = S sqrt(pi R/V) (short wall); S/d <= S/(sqrt(V/(pi R)) - S) (exact).
TEST(CapillaryForceLaw, ContactLimitsAndSminClamp) {
  const Real r = 1e-3, theta = 0.0;
  for (Real s_min : {1e-6, 1e-12}) {
    SCOPED_TRACE(::testing::Message() << "S_min = " << s_min);
    const Cap::Params pp = Cap::Params::make(spec(false, theta, s_min));
    const Real v = ref_volume(r, r), f0 = 2 * kPi * r * kGamma;
    const Real fmin = Cap::force(pp, r, s_min, v);
    EXPECT_EQ(Cap::force(pp, r, 0.0, v), fmin);
    EXPECT_EQ(Cap::force(pp, r, -1e-5, v), fmin);
    EXPECT_EQ(Cap::force(pp, r, 0.5 * s_min, v), fmin);
    EXPECT_LT(Cap::force(pp, r, 2 * s_min, v), fmin);  // clamps below S_min only
    EXPECT_LT(fmin, f0);
    EXPECT_LE(1 - fmin / f0, s_min / std::sqrt(2 * v / (kPi * r)) * (1 + 1e-6) + 1e-15);
    const Real vw = ref_wall_volume(r), fw0 = 4 * kPi * r * kGamma;
    for (bool exact : {false, true}) {
      const Cap::Params pw = Cap::Params::make(spec(true, theta, s_min, exact));
      const Real fwmin = Cap::force(pw, r, s_min, vw);
      EXPECT_EQ(Cap::force(pw, r, 0.0, vw), fwmin);
      EXPECT_EQ(Cap::force(pw, r, -1e-5, vw), fwmin);
      EXPECT_LT(fwmin, fw0);
      const Real dw = std::sqrt(vw / (kPi * r));
      const Real lim = exact ? s_min / (dw - s_min) : s_min / dw;
      EXPECT_LE(1 - fwmin / fw0, lim * (1 + 1e-6) + 1e-15) << exact;
    }
  }
  // the geometry path: an overlapping pair (delta > 0) gets F(S_min) too
  const Cap::Params pp = Cap::Params::make(spec(false, 0.0, 1e-6));
  Cap::History h;
  const auto g = dem::sphere_sphere(Vec3::Zero(), Vec3(2e-3 - 5e-6, 0, 0), 1e-3, 1e-3, Vec3::Zero(),
                                    Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1.0);
  EXPECT_EQ(Cap::eval(g, pp, h), Cap::force(pp, 1e-3, 1e-6, ref_volume(1e-3, 1e-3)));
}

// Volume split and rupture distance.
TEST(CapillaryForceLaw, ShiMcCarthyVolumeAndRuptureDistance) {
  const Real r = 1e-3;
  const Cap::Params p0 = Cap::Params::make(spec(false, 0.0, 1e-6));
  // equal spheres: V = (1 - sqrt(3)/2) phi V_p = 0.134 phi V_p
  const Real v = Cap::bridge_volume(p0, r, r, false);
  EXPECT_LE(rel(v, (1 - std::sqrt(3.0) / 2) * kPhi * vp(r)), 1e-14);
  EXPECT_NEAR(v / (kPhi * vp(r)), 0.134, 0.0005);
  // S_rup = V^{1/3} = 0.304 R at theta = 0, phi = 5 %
  EXPECT_LE(rel(Cap::rupture_gap(p0, v), std::cbrt(v)), 1e-15);
  EXPECT_NEAR(Cap::rupture_gap(p0, v) / r, 0.304, 0.0005);
  // theta = 0.5 rad: (1 + 0.25) x
  const Cap::Params p5 = Cap::Params::make(spec(false, 0.5, 1e-6));
  EXPECT_LE(rel(Cap::rupture_gap(p5, v), 1.25 * std::cbrt(v)), 1e-15);
  // unequal sizes, either order (the split is symmetric)
  for (auto [ri, rj] : {std::pair{1e-3, 0.5e-3}, std::pair{0.5e-3, 1e-3}, std::pair{0.3e-3, 1.7e-3}}) {
    EXPECT_LE(rel(Cap::bridge_volume(p0, ri, rj, false), ref_volume(ri, rj)), 1e-14) << ri << " " << rj;
    EXPECT_EQ(Cap::bridge_volume(p0, ri, rj, false), Cap::bridge_volume(p0, rj, ri, false));
  }
  const Cap::Params pw = Cap::Params::make(spec(true, 0.0, 1e-6));
  EXPECT_LE(rel(Cap::bridge_volume(pw, r, 0.0, true), ref_wall_volume(r)), 1e-15);
  // the search reach is the larger rupture gap, here the wall's (1/2 phi V_p > 0.134 phi V_p)
  EXPECT_LE(rel(Cap::reach(p0, pw, r), std::cbrt(ref_wall_volume(r))), 1e-15);
}

// The bridge's life cycle in the law itself, at the rupture gap to the last bit: a
// bridge acts at the largest double below S_rup and not at S_rup (which also drops it);
// it does not come back at S_rup/2 or at S = 0 exactly (not touching); it forms again
// when the surfaces overlap (delta > 0).
TEST(CapillaryForceLaw, LifeCycleAtTheRuptureGap) {
  for (bool wall : {false, true}) {
    SCOPED_TRACE(wall ? "wall" : "pair");
    const Cap::Params p = Cap::Params::make(spec(wall, 0.2, 1e-6));
    dem::ContactGeometry g =
        wall ? dem::sphere_plane(0.0, true, Vec3(0, 0, 1e-3 - 1e-8), 1e-3, Vec3::Zero(), Vec3::Zero(), 0.0, 1.0)
             : dem::sphere_sphere(Vec3::Zero(), Vec3(1.6e-3 - 1e-8, 0, 0), 1e-3, 0.6e-3, Vec3::Zero(),
                                  Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1.0);
    Cap::History h;
    ASSERT_GT(Cap::eval(g, p, h), 0.0);
    const Real srup = h.s_rup;
    ASSERT_GT(srup, 0.0);
    g.delta = -std::nextafter(srup, 0.0);
    EXPECT_GT(Cap::eval(g, p, h), 0.0);
    EXPECT_GT(h.volume, 0.0);
    g.delta = -srup;
    EXPECT_EQ(Cap::eval(g, p, h), 0.0);
    EXPECT_EQ(h.volume, 0.0);  // ruptured: the bridge is gone
    for (Real s : {0.5 * srup, 0.0}) {
      g.delta = -s;
      EXPECT_EQ(Cap::eval(g, p, h), 0.0) << s;
      EXPECT_EQ(h.volume, 0.0) << s;
    }
    g.delta = 1e-12;
    EXPECT_GT(Cap::eval(g, p, h), 0.0);
    EXPECT_EQ(h.s_rup, srup);
  }
}

// ---------------------------------------------------------------- engine runs
// Prescribed kinematics: the particles get inverse masses of 1e-12 1/kg, so the
// bridge and contact forces (< 1e-3 N) change their velocities by < 1e-19 m/s per
// step, and they move at the velocities the test sets (|err| in S ~ 1e-16 m).
// Gravity and walls are off unless a test turns the bottom wall on.
constexpr Real kInvM = 1e-12;

struct PairRig {
  dem::System sys;
  std::unique_ptr<dem::EngineBase> eng;
  Real dt = 1e-6;
  Real gap() const {
    const std::size_t a = sys.p.id[0] == 0 ? 0 : 1, b = 1 - a;
    return (sys.p.x[b] - sys.p.x[a]).norm() - sys.p.r[a] - sys.p.r[b];
  }
  std::size_t idx(int id) const { return sys.p.id[0] == id ? 0 : 1; }
  /// Attractive force on particle 0 along the line of centres (> 0 pulls it to 1).
  Real attraction() const {
    const std::size_t a = idx(0), b = idx(1);
    const Vec3 n = (sys.p.x[b] - sys.p.x[a]).normalized();
    return sys.p.f[a].dot(n);
  }
  void set_speed(Real u) {  // separation speed dS/dt, along x
    sys.p.v[idx(0)] = Vec3(-0.5 * u, 0, 0);
    sys.p.v[idx(1)] = Vec3(0.5 * u, 0, 0);
  }
};

PairRig make_pair(Real ri, Real rj, Real s0, Real theta, Real skin, const std::string& bridge = "pendular",
                  Real reach_override = -1) {
  PairRig rig;
  dem::System& s = rig.sys;
  s.particle = kMat;
  s.p.resize(2);
  s.p.id = {0, 1};
  s.p.r = {ri, rj};
  s.p.x[0] = Vec3(0, 0, 0);
  s.p.x[1] = Vec3(ri + rj + s0, 0, 0);
  s.p.set_mass(kMat.density, 1.0);
  s.p.inv_m = {kInvM, kInvM};
  for (bool& a : s.walls.active) a = false;
  const dem::InteractionSpec pp = spec(false, theta, 1e-3 * ri), pw = spec(true, theta, 1e-3 * ri);
  const Real reach = reach_override >= 0
                         ? reach_override
                         : Cap::reach(Cap::Params::make(pp), Cap::Params::make(pw), std::max(ri, rj));
  rig.eng = dem::make_engine({"hertz", "off", "off", bridge}, pp, pw, skin, reach);
  return rig;
}

/// Moves the pair at separation speed u until pred(gap) holds (or max steps),
/// calling check(rig) after every step.
template <class Pred, class Check>
long drive(PairRig& rig, Real u, Pred until, Check check, long max_steps = 100000) {
  rig.set_speed(u);
  for (long k = 0; k < max_steps; ++k) {
    rig.eng->step(rig.sys, rig.dt);
    check(rig);
    if (until(rig.gap())) return k + 1;
  }
  ADD_FAILURE() << "drive did not reach its target";
  return max_steps;
}

// Two wetted particles (R_i = 1 mm, R_j = 0.6 mm, theta = 0.2 rad) touching, pulled
// apart at dS/dt = u with dS = S_rup/2000 per step: every step below S_rup the pair
// force is the closed form at the current gap (1e-10: the solver recomputes the gap
// from the same positions, rounding ~1e-16 m), it is exactly 0 at and beyond S_rup;
// samples exist within 2 dS on both sides of S_rup. Coming back to S_rup/2 without
// touching: no force (hysteresis). Touching again re-forms the bridge. The skin is
// 0.1 S_rup so the pull crosses several list rebuilds with the bridge alive.
TEST(CapillaryRupture, RupturesExactlyAtSrupAndReformsOnlyAfterContact) {
  SingleThread one;
  const Real ri = 1e-3, rj = 0.6e-3, theta = 0.2;
  const Real v = ref_volume(ri, rj), srup = ref_srup(theta, v), rb = 2 * ri * rj / (ri + rj);
  const Real gc = kGamma * std::cos(theta), s_min = 1e-3 * ri;
  PairRig rig = make_pair(ri, rj, -1e-7, theta, 0.1 * srup);
  const Real ds = srup / 2000, u = ds / rig.dt;
  rig.eng->prime(rig.sys, rig.dt);
  EXPECT_EQ(rig.eng->observe(rig.sys).n_bridges, 1);
  long n_checked = 0, n_zero = 0;
  Real s_last_force = -1, s_first_zero = -1;
  Real max_err = 0;
  auto check = [&](const PairRig& r) {
    const Real s = r.gap(), f = r.attraction();
    if (s <= 0) return;  // Hertz acts too
    if (s < srup) {
      max_err = std::max(max_err, rel(f, ref_pair(gc, rb, s, v, s_min)));
      ++n_checked;
      if (f > 0) s_last_force = s;
    } else {
      if (s_first_zero < 0) s_first_zero = s;
      if (f != 0) ADD_FAILURE() << "force " << f << " at S = " << s << " >= S_rup = " << srup;
      ++n_zero;
    }
  };
  const long builds0 = rig.eng->list_builds();
  drive(rig, u, [&](Real s) { return s > 1.2 * srup; }, check);
  std::printf("[capillary] %ld samples below S_rup, max rel err %.3g, last force at S/S_rup = "
              "%.7f, first zero at %.7f, list builds %ld\n",
              n_checked, max_err, s_last_force / srup, s_first_zero / srup,
              rig.eng->list_builds() - builds0);
  EXPECT_GT(n_checked, 1500);
  EXPECT_LE(max_err, 1e-10);
  EXPECT_GT(s_last_force, srup - 2 * ds);
  EXPECT_LT(s_last_force, srup);
  EXPECT_GE(s_first_zero, srup);
  EXPECT_LT(s_first_zero, srup + 2 * ds);
  EXPECT_GT(n_zero, 100);
  EXPECT_GE(rig.eng->list_builds() - builds0, 5);
  EXPECT_EQ(rig.eng->observe(rig.sys).n_bridges, 0);
  // back to S_rup/2 without touching: nothing
  drive(rig, -u, [&](Real s) { return s < 0.5 * srup; }, [&](const PairRig& r) {
    if (r.attraction() != 0) ADD_FAILURE() << "re-formed without contact at S = " << r.gap();
  });
  EXPECT_EQ(rig.eng->observe(rig.sys).n_bridges, 0);
  // on to contact (a few steps of overlap), then apart again: the bridge is back
  drive(rig, -u, [&](Real s) { return s < -2 * ds; }, [](const PairRig&) {});
  EXPECT_EQ(rig.eng->observe(rig.sys).n_bridges, 1);
  n_checked = n_zero = 0;
  s_last_force = s_first_zero = -1;
  max_err = 0;
  drive(rig, u, [&](Real s) { return s > 1.2 * srup; }, check);
  EXPECT_GT(n_checked, 1500);
  EXPECT_LE(max_err, 1e-10);
  EXPECT_GT(s_last_force, srup - 2 * ds);
  EXPECT_GE(s_first_zero, srup);
  EXPECT_LT(s_first_zero, srup + 2 * ds);
}

// Energy: two equal wetted spheres (R = 1 mm, glass-like density 2500, theta = 0,
// S_min = 1e-3 R) start at an overlap of 1e-8 m moving apart at v_rel chosen so that
// the kinetic energy is ~3x the bridge's work; free dynamics (real masses). Work
// against the bridge from contact to rupture:
//   W = F(S_min) (S_min + delta0) + int_{S_min}^{S_rup} F dS,
// quadrature: composite Simpson with 2e5 intervals (checked against the antiderivative
// 2 pi R gc [S - sqrt(S^2 + c)], c = 2V/(pi R), to 1e-9). From the run: (a) the work of
// the applied pair force along the separation, trapezoid over the steps, and (b) the
// loss of kinetic energy (+ the Hertz energy stored at the start, ~1e-21 J). Both within
// 1 % of W (the brief's); the errors expected are the trapezoid's O(dS^2) and the
// rupture step's F(S_rup) dS/2 ~ 5e-5 W.
TEST(CapillaryEnergy, WorkToRuptureMatchesIntegralOfClosedForm) {
  SingleThread one;
  const Real r = 1e-3, theta = 0.0, s_min = 1e-3 * r, delta0 = 1e-8;
  const Real v = ref_volume(r, r), srup = ref_srup(theta, v), gc = kGamma;
  // quadrature
  auto f = [&](Real s) { return ref_pair(gc, r, s, v, s_min); };
  const long nq = 200000;
  const Real hq = (srup - s_min) / nq;
  Real simpson = f(s_min) + f(srup);
  for (long k = 1; k < nq; ++k) simpson += (k % 2 ? 4 : 2) * f(s_min + k * hq);
  simpson *= hq / 3;
  const Real c = 2 * v / (kPi * r);
  const Real anti = 2 * kPi * r * gc *
                    ((srup - std::sqrt(srup * srup + c)) - (s_min - std::sqrt(s_min * s_min + c)));
  ASSERT_LE(rel(simpson, anti), 1e-9);
  const Real w_ref = f(s_min) * (s_min + delta0) + simpson;

  PairRig rig = make_pair(r, r, -delta0, theta, 0.1 * srup);
  rig.sys.p.set_mass(kMat.density, 1.0);  // real masses
  const Real m_star = 0.5 * rig.sys.p.m[0];
  const Real u = std::sqrt(2 * 3 * w_ref / m_star);
  rig.set_speed(u);
  rig.dt = 2e-7;  // dS per step ~ u dt ~ 4.7e-8 m = 1.5e-4 S_rup
  rig.eng->prime(rig.sys, rig.dt);
  const dem::Observables o0 = rig.eng->observe(rig.sys);
  Real w_force = 0, s_prev = rig.gap(), f_prev = rig.attraction();
  long steps = 0;
  while (rig.gap() < 1.1 * srup && steps < 200000) {
    rig.eng->step(rig.sys, rig.dt);
    ++steps;
    const Real s = rig.gap(), fa = rig.attraction();
    w_force += 0.5 * (fa + f_prev) * (s - s_prev);
    s_prev = s;
    f_prev = fa;
  }
  const dem::Observables o1 = rig.eng->observe(rig.sys);
  const Real w_energy = o0.kinetic_energy + o0.elastic_energy - o1.kinetic_energy;
  std::printf("[capillary] W_ref = %.6e J, W_force/W_ref = %.6f, W_energy/W_ref = %.6f, %ld steps\n",
              w_ref, w_force / w_ref, w_energy / w_ref, steps);
  ASSERT_LT(steps, 200000);
  EXPECT_EQ(o1.n_bridges, 0);
  EXPECT_EQ(o1.elastic_energy, 0.0);
  EXPECT_NEAR(w_force / w_ref, 1.0, 0.01);
  EXPECT_NEAR(w_energy / w_ref, 1.0, 0.01);
  // still separating after the rupture, at the speed the energy balance gives
  EXPECT_GT(rig.sys.p.v[rig.idx(1)].x() - rig.sys.p.v[rig.idx(0)].x(), 0.0);
}

// Neighbour reach. (a) With bridges on, the list reaches S_rup beyond contact: a bridge
// pulled out to 0.9 S_rup, far beyond the skin (0.02 S_rup), still acts with the
// closed-form force, across many list rebuilds. (b) With bridges off, passing a reach
// to make_engine changes nothing: the list holds the same pairs as with reach 0, i.e.
// the brute-force pairs within R_i + R_j + skin; with bridges on it holds those within
// R_i + R_j + skin + reach.
TEST(CapillaryNeighbourReach, BridgeBeyondSkinActsAndReachOnlyWithBridges) {
  SingleThread one;
  const Real r = 1e-3, theta = 0.0;
  const Real v = ref_volume(r, r), srup = ref_srup(theta, v), skin = 0.02 * srup;
  {
    PairRig rig = make_pair(r, r, -1e-7, theta, skin);
    rig.eng->prime(rig.sys, rig.dt);
    const long b0 = rig.eng->list_builds();
    drive(rig, srup / 2000 / rig.dt, [&](Real s) { return s > 0.9 * srup; }, [](const PairRig&) {});
    const Real s = rig.gap();
    EXPECT_GT(s, 40 * skin);
    EXPECT_EQ(rig.eng->list_pairs(), 1u);
    EXPECT_GE(rig.eng->list_builds() - b0, 20);
    EXPECT_LE(rel(rig.attraction(), ref_pair(kGamma, r, s, v, 1e-3 * r)), 1e-10);
    EXPECT_EQ(rig.eng->observe(rig.sys).n_bridges, 1);
  }
  // (b) a row of spheres along x with gaps: 0.5 skin (listed always), skin + 0.5 reach
  // (within the reach: listed only while a bridge holds the pair, and none does before the
  // spheres have touched), skin + 2 reach (never)
  const Real reach = srup;
  dem::System base;
  base.particle = kMat;
  const std::vector<Real> gaps = {0.5 * skin, skin + 0.5 * reach, skin + 2 * reach, 0.5 * skin,
                                  skin + 0.5 * reach};
  base.p.resize(gaps.size() + 1);
  Real x = 0;
  for (std::size_t k = 0; k <= gaps.size(); ++k) {
    base.p.id[k] = std::int64_t(k);
    base.p.r[k] = r;
    base.p.x[k] = Vec3(x, 0, 0);
    if (k < gaps.size()) x += 2 * r + gaps[k];
  }
  base.p.set_mass(kMat.density, 1.0);
  for (bool& a : base.walls.active) a = false;
  const auto pairs_of = [&](const std::string& bridge, Real rch) {
    dem::System s = base;
    auto eng = dem::make_engine({"hertz", "off", "off", bridge}, spec(false, theta, 1e-6),
                                spec(true, theta, 1e-6), skin, rch);
    eng->prime(s, 1e-6);
    return eng->list_pairs();
  };
  const std::size_t n_skin = dem::brute_force_pairs(base.p, skin, 0).size();
  const std::size_t n_reach = dem::brute_force_pairs(base.p, skin, reach).size();
  EXPECT_EQ(n_skin, 2u);
  EXPECT_EQ(n_reach, 4u);
  EXPECT_EQ(pairs_of("off", reach), n_skin);
  EXPECT_EQ(pairs_of("off", 0.0), n_skin);
  // no bridge yet: nothing beyond the skin can act before the next build
  EXPECT_EQ(pairs_of("pendular", reach), n_skin);
  // the list itself: a pair within the reach is listed when a bridge holds it (sticky), a
  // sticky pair beyond the reach is not, and without a sticky set the reach lists them all
  const auto listed = [&](const std::vector<std::uint64_t>* sticky) {
    dem::Particles q = base.p;
    dem::VerletList vl(skin, reach);
    dem::PairList l;
    vl.build(q, l, sticky);
    std::vector<std::pair<std::int64_t, std::int64_t>> ids;
    for (std::size_t k = 0; k < l.size(); ++k)
      ids.emplace_back(std::min(q.id[l.i[k]], q.id[l.j[k]]), std::max(q.id[l.i[k]], q.id[l.j[k]]));
    std::sort(ids.begin(), ids.end());
    return ids;
  };
  using Ids = std::vector<std::pair<std::int64_t, std::int64_t>>;
  std::vector<std::uint64_t> sticky = {dem::pair_key(1, 2), dem::pair_key(2, 3)};
  std::sort(sticky.begin(), sticky.end());
  EXPECT_EQ(listed(&sticky), (Ids{{0, 1}, {1, 2}, {3, 4}}));
  const std::vector<std::uint64_t> none;
  EXPECT_EQ(listed(&none), (Ids{{0, 1}, {3, 4}}));
  EXPECT_EQ(listed(nullptr).size(), n_reach);
}

// Particle-wall bridge on the bottom wall (R = 1 mm, theta = 0.3 rad): the sphere
// touches the plane, is lifted at dS/dt = S_rup/2000 per step; the force on it is
// -F z with F the closed form (short and exact forms), the load on the bottom punch is
// that tensile force (negative), zero at and beyond S_rup = (1+theta/2)(phi V_p/2)^{1/3};
// lowering to S_rup/2 gives nothing; touching again re-forms it.
TEST(CapillaryWall, BottomWallBridgeForceAndRupture) {
  SingleThread one;
  const Real r = 1e-3, theta = 0.3, s_min = 1e-3 * r;
  const Real v = ref_wall_volume(r), srup = ref_srup(theta, v), gc = kGamma * std::cos(theta);
  for (bool exact : {false, true}) {
    SCOPED_TRACE(exact ? "exact" : "short");
    dem::System sys;
    sys.particle = kMat;
    sys.p.resize(1);
    sys.p.id[0] = 0;
    sys.p.r[0] = r;
    sys.p.x[0] = Vec3(0, 0, r - 1e-7);
    sys.p.set_mass(kMat.density, 1.0);
    sys.p.inv_m[0] = kInvM;
    for (bool& a : sys.walls.active) a = false;
    sys.walls.active[dem::Walls::kBottom] = true;
    const dem::InteractionSpec pp = spec(false, theta, s_min), pw = spec(true, theta, s_min, exact);
    const Real reach = Cap::reach(Cap::Params::make(pp), Cap::Params::make(pw), r);
    EXPECT_LE(rel(reach, srup), 1e-15);  // the wall's gap is the larger one
    auto eng = dem::make_engine({"hertz", "off", "off", "pendular"}, pp, pw, 0.1 * srup, reach);
    const Real dt = 1e-6, ds = srup / 2000, u = ds / dt;
    eng->prime(sys, dt);
    auto lift = [&](Real vz, auto until, auto check) {
      sys.p.v[0] = Vec3(0, 0, vz);
      for (long k = 0; k < 100000; ++k) {
        eng->step(sys, dt);
        const Real s = sys.p.x[0].z() - r;
        check(s, -sys.p.f[0].z());
        if (until(s)) return;
      }
      ADD_FAILURE() << "did not reach its target";
    };
    long n_checked = 0;
    Real max_err = 0, s_last = -1, s_zero = -1;
    auto check = [&](Real s, Real f) {
      if (s <= 0) return;
      if (s < srup) {
        const Real fr = exact ? ref_wall_exact(gc, r, s, v, s_min) : ref_wall_short(gc, r, s, v, s_min);
        max_err = std::max(max_err, rel(f, fr));
        if (f > 0) s_last = s;
        ++n_checked;
        if (sys.loads.bottom != -f) ADD_FAILURE() << "bottom load " << sys.loads.bottom << " vs " << -f;
        if (sys.loads.n_bottom != 0) ADD_FAILURE() << "counted as touching at S = " << s;
      } else {
        if (s_zero < 0) s_zero = s;
        if (f != 0) ADD_FAILURE() << "wall force " << f << " at S = " << s << " >= S_rup";
      }
    };
    for (int round = 0; round < 2; ++round) {
      SCOPED_TRACE(round == 0 ? "first bridge" : "re-formed bridge");
      n_checked = 0;
      max_err = 0;
      s_last = s_zero = -1;
      lift(u, [&](Real s) { return s > 1.2 * srup; }, check);
      EXPECT_GT(n_checked, 1500);
      EXPECT_LE(max_err, 1e-10);
      EXPECT_GT(s_last, srup - 2 * ds);
      EXPECT_LT(s_last, srup);
      EXPECT_GE(s_zero, srup);
      EXPECT_LT(s_zero, srup + 2 * ds);
      lift(-u, [&](Real s) { return s < 0.5 * srup; }, [&](Real s, Real f) {
        if (f != 0) ADD_FAILURE() << "wall bridge re-formed without contact at S = " << s;
      });
      lift(-u, [&](Real s) { return s < -2 * ds; }, [](Real, Real) {});
    }
    std::printf("[capillary wall %s] max rel err %.3g, S_rup/R = %.5f\n", exact ? "exact" : "short",
                max_err, srup / r);
  }
}

}  // namespace
