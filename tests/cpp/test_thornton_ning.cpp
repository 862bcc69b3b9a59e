// Thornton & Ning (1998) elastic-perfectly-plastic normal contact (PHYSICS.md "Normal
// contact"; physics-notes.md section 1): the kernel against closed forms written here
// independently of the solver, and normal impacts through the full Engine against the
// analytic coefficient of restitution (T&N eq. 44).
//
// Independent reference forms used below (physics-notes section 1):
//   delta_y = (pi p_y/(2E*))^2 R*,  F_y = pi^3 p_y^3 R*^2/(6 E*^2)
//   plastic line F = F_y + pi p_y R* (delta - delta_y)
//   a_max^2 = (2 F_max + F_y)/(2 pi p_y)   (= R* delta_max on the plastic line)
//   R_p = (4E*/(3F_max)) ((2F_max + F_y)/(2 pi p_y))^{3/2},  delta_p = a_max^2 (1/R* - 1/R_p)
//   unloading F = 4/3 E* sqrt(R_p) (delta - delta_p)^{3/2}, a = sqrt(R_p (delta - delta_p))
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include "contact/contact_law.hpp"
#include "contact/law_select.hpp"
#include "core/system.hpp"

namespace {

using dem::ContactGeometry;
using dem::NormalThorntonNing;
using dem::Real;
using dem::Vec3;

// One or two particles: OpenMP fork/join costs more than the work (see test_chung_ooi).
struct SingleThread {
  int saved = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(saved); }
};

// Material of physics-notes section 1 (Al-like), sphere on a rigid wall.
const dem::Material kMat{2700, 70e9, 0.3};
constexpr Real kR = 1e-3;    // [m]
constexpr Real kPy = 1e9;    // limiting contact pressure [Pa]
constexpr Real kMu = 0.3;

Real sphere_mass(Real r) { return kMat.density * 4.0 / 3.0 * dem::kPi * r * r * r; }
Real e_star_wall() { return kMat.youngs / (1 - kMat.poisson * kMat.poisson); }
Real e_star_pair() { return kMat.youngs / (2 * (1 - kMat.poisson * kMat.poisson)); }

// ------------------------------------------------------------ reference closed forms
struct Ref {
  Real es, rs, py;
  Real delta_y() const { return std::pow(dem::kPi * py / (2 * es), 2) * rs; }
  Real f_y() const { return std::pow(dem::kPi * py, 3) * rs * rs / (6 * es * es); }
  Real hertz(Real d, Real r) const { return 4.0 / 3.0 * es * std::sqrt(r) * std::pow(d, 1.5); }
  Real loading(Real d) const {
    return d < delta_y() ? hertz(d, rs) : f_y() + dem::kPi * py * rs * (d - delta_y());
  }
  Real a_max2(Real f_max) const { return (2 * f_max + f_y()) / (2 * dem::kPi * py); }
  Real r_p(Real f_max) const {
    return 4 * es / (3 * f_max) * std::pow(a_max2(f_max), 1.5);
  }
  Real delta_p(Real f_max) const { return a_max2(f_max) * (1 / rs - 1 / r_p(f_max)); }
  Real unloading(Real d, Real f_max) const {
    const Real e = d - delta_p(f_max);
    return e > 0 ? hertz(e, r_p(f_max)) : 0.0;
  }
};

Ref wall_ref() { return {e_star_wall(), kR, kPy}; }

dem::InteractionSpec wall_spec() {
  dem::InteractionSpec s = dem::mix_rigid(kMat, kMu, 1.0);
  s.yield_pressure = kPy;
  return s;
}
dem::InteractionSpec pair_spec() {
  dem::InteractionSpec s = dem::mix(kMat, kMat, kMu, 1.0);
  s.yield_pressure = kPy;
  return s;
}

/// Sphere of radius kR against the wall below it with overlap delta (exact: no
/// rounding through positions) and sliding velocity vx.
ContactGeometry geom(Real delta, Real vx = 0) {
  return dem::sphere_wall(Vec3(0, 0, -1), -delta, kR, Vec3(vx, 0, 0), Vec3::Zero(),
                          Vec3::Zero(), sphere_mass(kR));
}

const NormalThorntonNing::Params& params() {
  static const NormalThorntonNing::Params p = NormalThorntonNing::Params::make(wall_spec());
  return p;
}

dem::NormalResult tn(NormalThorntonNing::History& h, Real delta) {
  return NormalThorntonNing::eval(geom(delta), params(), h);
}

// ------------------------------------------------------------ analytic functions
// eq. 44 as tabulated by physics-notes section 1 (4 decimals, so +-5e-5) and e = 1 at
// and below the yield velocity.
TEST(ThorntonNingAnalytic, RestitutionMatchesTable) {
  const std::pair<Real, Real> table[] = {{1.0, 1.0},     {0.5, 0.9306},  {0.2, 0.7733},
                                         {0.1, 0.6586},  {0.05, 0.5571}, {0.02, 0.4446},
                                         {0.01, 0.3743}};
  for (auto [r, e] : table) EXPECT_NEAR(NormalThorntonNing::restitution(r), e, 5e-5) << r;
  EXPECT_EQ(NormalThorntonNing::restitution(2.0), 1.0);
  // the high-velocity limit e ~ 1.185 r^{1/4} (eq. 46), "accurate for V >~ 10 V_y": 1 %
  for (Real r : {0.01, 0.001}) {
    EXPECT_NEAR(NormalThorntonNing::restitution(r) / (1.185 * std::pow(r, 0.25)), 1.0, 0.01);
  }
}

// V_y = sqrt(pi^5 p_y^5 R*^3/(30 E*^4 m*)) = 0.1605 m/s for the set-up (physics-notes,
// 4 digits: +-5e-5), and eq. 11's sphere-on-wall form 1.56 (p_y^5/(E*^4 rho))^{1/2}
// (1.56 printed to 3 digits: 0.5 %). Two equal spheres: R* = R/2, m* = m/2, E* halved:
// V_y scales by sqrt(16 * 2 / 8) = 2 exactly.
TEST(ThorntonNingAnalytic, YieldVelocity) {
  const Real m = sphere_mass(kR);
  const Real vy = NormalThorntonNing::yield_velocity(e_star_wall(), kPy, kR, m);
  EXPECT_NEAR(vy, 0.1605, 5e-5);
  EXPECT_NEAR(vy / (1.56 * std::sqrt(std::pow(kPy, 5) / (std::pow(e_star_wall(), 4) *
                                                          kMat.density))),
              1.0, 5e-3);
  const Real vy2 = NormalThorntonNing::yield_velocity(e_star_pair(), kPy, kR / 2, m / 2);
  EXPECT_NEAR(vy2 / vy, 2.0, 1e-12);
}

// ------------------------------------------------------------ kernel
// Params: delta_y and F_y against the independent forms (rounding only: 1e-12).
TEST(ThorntonNingKernel, YieldPointAndForceContinuity) {
  const Ref ref = wall_ref();
  const Real dy = ref.delta_y(), fy = ref.f_y();
  EXPECT_NEAR(params().c_y * kR / dy, 1.0, 1e-12);
  EXPECT_NEAR(params().k_fy * kR * kR / fy, 1.0, 1e-12);
  // F_y is the Hertz force at delta_y (the two independent forms agree)
  EXPECT_NEAR(ref.hertz(dy, kR) / fy, 1.0, 1e-12);
  // both sides of delta_y on virgin loading, fresh history each: relative jump <= 1e-8
  // (the offset itself moves F by 1.5e-9)
  const Real eps = 1e-9;
  NormalThorntonNing::History h1, h2;
  const Real below = tn(h1, dy * (1 - eps)).fn, above = tn(h2, dy * (1 + eps)).fn;
  EXPECT_NEAR(below / fy, 1.0, 1e-8);
  EXPECT_NEAR(above / fy, 1.0, 1e-8);
  EXPECT_EQ(h1.r_p, 0.0);  // not yielded yet
  EXPECT_GT(h2.r_p, 0.0);  // yielded
  // the tangent is continuous too (pi p_y R* = 2 E* a_y): one-sided slopes agree to 1e-4
  // (the Hertz side's secant over 1e-5 delta_y differs from its tangent by 2.5e-6)
  const Real h = 1e-5 * dy;
  NormalThorntonNing::History h3, h4, h5, h6;
  const Real s_below = (tn(h3, dy - 1e-9 * dy).fn - tn(h4, dy - h).fn) / (h - 1e-9 * dy);
  const Real s_above = (tn(h5, dy + h).fn - tn(h6, dy + 1e-9 * dy).fn) / (h - 1e-9 * dy);
  EXPECT_NEAR(s_above / (dem::kPi * kPy * kR), 1.0, 1e-4);
  EXPECT_NEAR(s_below / s_above, 1.0, 1e-4);
  // plastic line against the reference at a few overlaps (1e-12)
  for (Real k : {1.5, 3.0, 10.0}) {
    NormalThorntonNing::History hk;
    EXPECT_NEAR(tn(hk, k * dy).fn / ref.loading(k * dy), 1.0, 1e-12) << k;
  }
}

// A loading-unloading cycle to delta_max = 5 delta_y in small steps: history R_p and
// delta_p against the closed forms, the unloading curve through (delta_max, F_max),
// reloading along it and on along the plastic line beyond delta_max, no tension below
// delta_p with the history kept, contact radius on the unloading branch.
TEST(ThorntonNingKernel, UnloadReloadCycle) {
  const Ref ref = wall_ref();
  const Real dy = ref.delta_y(), dmax = 5 * dy;
  NormalThorntonNing::History h;
  const int n = 1000;
  for (int k = 1; k <= n; ++k) {  // loading path: always the virgin curve (1e-12)
    const Real d = dmax * k / n;
    ASSERT_NEAR(tn(h, d).fn / ref.loading(d), 1.0, 1e-12) << d;
  }
  const Real fmax = ref.loading(dmax);
  EXPECT_NEAR(h.delta_max / dmax, 1.0, 1e-15);
  EXPECT_NEAR(h.f_max / fmax, 1.0, 1e-12);
  // R_p and delta_p of the cycle against the independent closed forms (1e-12)
  const Real rp = ref.r_p(fmax), dp = ref.delta_p(fmax);
  EXPECT_NEAR(h.r_p / rp, 1.0, 1e-12);
  EXPECT_NEAR(h.delta_p / dp, 1.0, 1e-12);
  EXPECT_GT(rp, kR);   // the dent is flatter than the sphere
  EXPECT_GT(dp, 0.0);
  EXPECT_LT(dp, dmax);
  // also the solver's (PHYSICS.md) form delta_p = delta_max - (3F_max/(4E* sqrt R_p))^{2/3}
  EXPECT_NEAR(dp / (dmax - std::pow(3 * fmax / (4 * e_star_wall() * std::sqrt(rp)), 2.0 / 3)),
              1.0, 1e-10);
  // continuity at delta_max on unloading (1e-8: the 1e-9 offset on a slope 2E*a_max)
  EXPECT_NEAR(tn(h, dmax * (1 - 1e-9)).fn / fmax, 1.0, 1e-8);
  // unloading branch: force and a = sqrt(R_p (delta - delta_p)) (1e-12)
  for (Real x : {0.9, 0.5, 0.1, 1e-3}) {
    const Real d = dp + x * (dmax - dp);
    const dem::NormalResult r = tn(h, d);
    EXPECT_NEAR(r.fn / ref.unloading(d, fmax), 1.0, 1e-10) << x;
    EXPECT_NEAR(r.a / std::sqrt(rp * (d - dp)), 1.0, 1e-10) << x;
    EXPECT_LT(r.fn, ref.loading(d));  // below the loading curve
  }
  // no tension: inside the dent F = 0 and a = 0; the history is kept
  for (Real d : {dp, 0.5 * dp, 1e-3 * dp}) {
    const dem::NormalResult r = tn(h, d);
    EXPECT_EQ(r.fn, 0.0) << d;
    EXPECT_EQ(r.a, 0.0) << d;
    EXPECT_EQ(h.delta_max, dmax);
    EXPECT_NEAR(h.delta_p / dp, 1.0, 1e-12);
  }
  // reloading: same curve up to delta_max (history unchanged), then the plastic line
  for (Real x : {0.2, 0.7, 1 - 1e-9}) {
    const Real d = dp + x * (dmax - dp);
    EXPECT_NEAR(tn(h, d).fn / ref.unloading(d, fmax), 1.0, 1e-10) << x;
  }
  EXPECT_NEAR(tn(h, dmax * (1 - 1e-9)).fn / fmax, 1.0, 1e-8);  // reaches (dmax, F_max)
  EXPECT_NEAR(tn(h, dmax * (1 + 1e-9)).fn / fmax, 1.0, 1e-8);  // continuous beyond
  EXPECT_EQ(h.delta_max, dmax * (1 + 1e-9));
  for (Real k : {1.2, 2.0}) {
    EXPECT_NEAR(tn(h, k * dmax).fn / ref.loading(k * dmax), 1.0, 1e-12) << k;
  }
  // and a new, larger dent from the new maximum
  const Real f2 = ref.loading(2 * dmax);
  EXPECT_NEAR(h.r_p / ref.r_p(f2), 1.0, 1e-12);
  EXPECT_NEAR(h.delta_p / ref.delta_p(f2), 1.0, 1e-12);
  EXPECT_GT(h.delta_p, dp);
}

// A contact that never yielded is plain Hertz on the way down (R_p = R*, delta_p = 0).
TEST(ThorntonNingKernel, NeverYieldedIsHertz) {
  const Ref ref = wall_ref();
  const Real dy = ref.delta_y();
  NormalThorntonNing::History h;
  for (int k = 1; k <= 100; ++k) tn(h, 0.9 * dy * k / 100);
  EXPECT_EQ(h.r_p, 0.0);
  EXPECT_EQ(h.delta_p, 0.0);
  for (Real d : {0.9 * dy, 0.5 * dy, 0.1 * dy, 1e-4 * dy}) {
    const dem::NormalResult r = tn(h, d);
    EXPECT_NEAR(r.fn / ref.hertz(d, kR), 1.0, 1e-12) << d;
    EXPECT_NEAR(r.a / std::sqrt(kR * d), 1.0, 1e-12) << d;
    // the NormalHertz kernel (no damping) gives the same force
    dem::NormalHertz::History hh;
    EXPECT_NEAR(
        r.fn / dem::NormalHertz::eval(geom(d), dem::NormalHertz::Params::make(wall_spec()), hh).fn,
        1.0, 1e-12);
  }
}

// ------------------------------------------------------------ impacts (Engine)
struct Impact {
  Real e = 0;          // restitution from the relative normal velocity
  Real delta_max = 0;  // largest overlap seen
  Real loss = 0;       // kinetic energy lost [J]
  bool separated = false;
};

Real hertz_tc(Real es, Real rs, Real ms, Real v) {
  return 2.87 * std::pow(ms * ms / (rs * es * es * v), 0.2);
}

/// Sphere dropped at v onto the bottom plane (TN, rigid wall, no gravity). dt = 1e-4
/// of the elastic Hertz duration at that speed (the plastic contact lasts longer, so
/// this is finer than t_c/10000).
Impact wall_impact(Real v) {
  SingleThread one;
  const Real m = sphere_mass(kR);
  const Real dt = hertz_tc(e_star_wall(), kR, m, v) * 1e-4;
  dem::System sys;
  sys.particle = kMat;
  sys.p.resize(1);
  sys.p.id[0] = 0;
  sys.p.r[0] = kR;
  sys.p.x[0] = Vec3(0, 0, kR + 5 * v * dt);
  sys.p.v[0] = Vec3(0, 0, -v);
  sys.p.set_mass(kMat.density, 1.0);
  for (bool& a : sys.walls.active) a = false;
  sys.walls.active[dem::Walls::kBottom] = true;
  auto eng = dem::make_engine(dem::LawChoice{"thornton_ning", "off", "off", "off"}, pair_spec(),
                              wall_spec(), 0.1 * kR, 0);
  eng->prime(sys, dt);
  Impact out;
  bool touched = false;
  for (long k = 0; k < 2000000; ++k) {
    eng->step(sys, dt);
    const Real d = kR - sys.p.x[0].z();
    if (d > 0) touched = true;
    out.delta_max = std::max(out.delta_max, d);
    if (touched && d <= 0) {
      out.separated = true;
      break;
    }
  }
  const Real v1 = sys.p.v[0].z();
  out.e = v1 / v;
  out.loss = 0.5 * m * (v * v - v1 * v1);
  return out;
}

/// Two equal spheres approaching at relative speed v (+-v/2).
Impact pair_impact(Real v) {
  SingleThread one;
  const Real m = sphere_mass(kR);
  const Real dt = hertz_tc(e_star_pair(), kR / 2, m / 2, v) * 1e-4;
  dem::System sys;
  sys.particle = kMat;
  sys.p.resize(2);
  for (int k = 0; k < 2; ++k) {
    sys.p.id[k] = k;
    sys.p.r[k] = kR;
  }
  const Real gap = 5 * v * dt;
  sys.p.x[0] = Vec3(-(kR + gap / 2), 0, 0);
  sys.p.x[1] = Vec3(kR + gap / 2, 0, 0);
  sys.p.v[0] = Vec3(v / 2, 0, 0);
  sys.p.v[1] = Vec3(-v / 2, 0, 0);
  sys.p.set_mass(kMat.density, 1.0);
  for (bool& a : sys.walls.active) a = false;
  auto eng = dem::make_engine(dem::LawChoice{"thornton_ning", "off", "off", "off"}, pair_spec(),
                              wall_spec(), 0.1 * kR, 0);
  eng->prime(sys, dt);
  Impact out;
  bool touched = false;
  for (long k = 0; k < 2000000; ++k) {
    eng->step(sys, dt);
    const Real d = 2 * kR - (sys.p.x[1] - sys.p.x[0]).norm();
    if (d > 0) touched = true;
    out.delta_max = std::max(out.delta_max, d);
    if (touched && d <= 0) {
      out.separated = true;
      break;
    }
  }
  const std::size_t i0 = sys.p.id[0] == 0 ? 0 : 1;
  const Real v_rel = sys.p.v[1 - i0].x() - sys.p.v[i0].x();  // > 0 when separating
  out.e = v_rel / v;
  out.loss = 0.25 * m * (v * v - v_rel * v_rel);  // 1/2 m* (V^2 - V'^2), m* = m/2
  return out;
}

// Restitution against eq. 44 at V_y/V = 1, 0.5, 0.2, 0.1, 0.05 (V_y from the solver's
// yield_velocity, itself checked above). Tolerance 1e-3 absolute on e (physics-notes:
// direct integration reproduces eq. 44 to ~1e-4 at dt = t_c/20000; velocity Verlet's
// O(dt^2) error and the stiffness jump at the turning point are far below 1e-3 at
// t_c/10000). A wrong R_p or delta_p, R* or m* moves e by more than 1e-2.
TEST(ThorntonNingImpact, WallRestitutionFollowsEq44) {
  const Real vy =
      NormalThorntonNing::yield_velocity(e_star_wall(), kPy, kR, sphere_mass(kR));
  for (Real r : {1.0, 0.5, 0.2, 0.1, 0.05}) {
    const Impact im = wall_impact(vy / r);
    ASSERT_TRUE(im.separated) << r;
    const Real e_ref = NormalThorntonNing::restitution(r);
    std::cout << "[TN wall] V_y/V = " << r << ": e = " << im.e << ", eq. 44 " << e_ref
              << ", diff " << im.e - e_ref << "\n";
    EXPECT_NEAR(im.e, e_ref, 1e-3) << "V_y/V = " << r;
  }
}

TEST(ThorntonNingImpact, PairRestitutionFollowsEq44) {
  const Real vy =
      NormalThorntonNing::yield_velocity(e_star_pair(), kPy, kR / 2, sphere_mass(kR) / 2);
  EXPECT_NEAR(vy, 2 * 0.1605, 1e-4);  // twice the wall value, see YieldVelocity
  for (Real r : {1.0, 0.5, 0.2, 0.1, 0.05}) {
    const Impact im = pair_impact(vy / r);
    ASSERT_TRUE(im.separated) << r;
    const Real e_ref = NormalThorntonNing::restitution(r);
    std::cout << "[TN pair] V_y/V = " << r << ": e = " << im.e << ", eq. 44 " << e_ref
              << ", diff " << im.e - e_ref << "\n";
    EXPECT_NEAR(im.e, e_ref, 1e-3) << "V_y/V = " << r;
  }
}

// The energy a cycle dissipates is the area between the loading and unloading
// curves up to the delta_max the impact reached. The area is integrated numerically
// from the kernel (Simpson, 20000 intervals per branch, with the loading branch split
// at delta_y where the second derivative jumps: error ~1e-12) and compared with the
// kinetic energy lost in the wall impact at V = 10 V_y, 1/2 m (V^2 - V'^2). 1e-3
// relative covers the run's O(dt^2) error and the sampled delta_max (the overlap is
// stationary there: error ~ (v dt)^2 / delta ~ 0). Also the area against its closed
// form (1e-9), so the quadrature itself is checked.
TEST(ThorntonNingImpact, DissipatedEnergyIsLoopArea) {
  const Ref ref = wall_ref();
  const Real vy =
      NormalThorntonNing::yield_velocity(e_star_wall(), kPy, kR, sphere_mass(kR));
  const Impact im = wall_impact(10 * vy);
  ASSERT_TRUE(im.separated);
  const Real dmax = im.delta_max, dy = ref.delta_y();
  ASSERT_GT(dmax, dy);
  // evaluates f in order from a to b (the loading branch must see increasing overlaps)
  auto simpson = [](auto f, Real a, Real b, int n) {
    const Real h = (b - a) / n;
    Real s = 0;
    for (int k = 0; k <= n; ++k) s += f(k == n ? b : a + k * h) * (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2));
    return s * h / 3;
  };
  // loading from a fresh history (monotone: each evaluation is a new maximum)
  NormalThorntonNing::History h;
  auto load = [&](Real d) { return d > 0 ? tn(h, d).fn : 0.0; };
  const Real w_load = simpson(load, 0.0, dy, 20000) + simpson(load, dy, dmax, 20000);
  ASSERT_NEAR(h.delta_max / dmax, 1.0, 1e-15);
  const Real dp = h.delta_p;
  auto unload = [&](Real d) { return tn(h, d).fn; };
  // the unloading integrand ~ (delta - delta_p)^{3/2}: Simpson converges as n^-2.5 near
  // delta_p; 20000 intervals give ~1e-11
  const Real w_unload = simpson(unload, dmax, dp, 20000);  // reversed limits: negative
  const Real area = w_load + w_unload;
  const Real fmax = ref.loading(dmax);
  const Real es = e_star_wall();
  const Real closed = 8.0 / 15 * es * std::sqrt(kR) * std::pow(dy, 2.5) + ref.f_y() * (dmax - dy) +
                      0.5 * dem::kPi * kPy * kR * (dmax - dy) * (dmax - dy) -
                      8.0 / 15 * es * std::sqrt(ref.r_p(fmax)) *
                          std::pow(dmax - ref.delta_p(fmax), 2.5);
  EXPECT_NEAR(area / closed, 1.0, 1e-9);
  std::cout << "[TN loop] V = 10 V_y: area " << area << " J, 1/2 m (V^2 - V'^2) " << im.loss
            << " J, rel diff " << im.loss / area - 1 << "\n";
  EXPECT_NEAR(im.loss / area, 1.0, 1e-3);
}

// ------------------------------------------------------------ Mindlin on TN
// On the unloading branch the composed law's Mindlin cap uses the branch contact
// radius: xi_max = 3 mu F_n / (16 G* a), a = sqrt(R_p (delta - delta_p)), not
// sqrt(R* delta) (PHYSICS.md "Tangential contact"). Load to 5 delta_y, unload to half
// way down the unloading curve, then slide. The two radii differ there by > 10 %
// (checked), so the slide at 0.999 and 1.001 of the branch xi_max and the force at
// half of it tell them apart. Tolerances 1e-9 (rounding of the single-step kernel).
TEST(ThorntonNingMindlin, XiMaxUsesBranchContactRadius) {
  using Law = dem::ContactLaw<NormalThorntonNing, dem::TangentialMindlinPaper>;
  using LawI = dem::ContactLaw<NormalThorntonNing, dem::TangentialMindlinIncremental>;
  const Ref ref = wall_ref();
  const Real dy = ref.delta_y(), dmax = 5 * dy;
  const Real fmax = ref.loading(dmax), rp = ref.r_p(fmax), dp = ref.delta_p(fmax);
  const Real d = dp + 0.5 * (dmax - dp);
  const Real a_branch = std::sqrt(rp * (d - dp)), a_hertz = std::sqrt(kR * d);
  ASSERT_GT(std::abs(a_branch / a_hertz - 1), 0.1) << a_branch << " vs " << a_hertz;
  const dem::InteractionSpec s = wall_spec();
  const Real fn = ref.unloading(d, fmax);
  const Real xm = 3 * kMu * fn / (16 * s.g_star * a_branch);
  std::cout << "[TN Mindlin] unloading branch: a = " << a_branch << " m (sqrt(R* delta) = "
            << a_hertz << "), xi_max = " << xm << " m\n";
  const Real dt = 1e-9;
  auto run = [&](Real x, Law::History& h) {
    for (int k = 1; k <= 200; ++k) Law::eval(geom(dmax * k / 200), Law::make(s), h, dt);
    for (int k = 1; k <= 100; ++k) Law::eval(geom(dmax + (d - dmax) * k / 100), Law::make(s), h, dt);
    return Law::eval(geom(d, x * xm / dt), Law::make(s), h, dt);  // one tangential step
  };
  {
    Law::History h;
    const dem::PairForce pf = run(0.5, h);
    EXPECT_NEAR(pf.fn / fn, 1.0, 1e-10);
    EXPECT_NEAR(pf.ft / (kMu * fn * (1 - std::pow(0.5, 1.5))), 1.0, 1e-9);
    EXPECT_NEAR(h.t.xi.norm() / (0.5 * xm), 1.0, 1e-9);
  }
  {
    Law::History h;
    const dem::PairForce pf = run(0.999, h);
    EXPECT_LT(pf.ft, kMu * fn * (1 - 1e-6));  // below xi_max: not yet sliding
    EXPECT_NEAR(pf.ft / (kMu * fn * (1 - std::pow(1e-3, 1.5))), 1.0, 1e-9);
    EXPECT_NEAR(h.t.xi.norm() / (0.999 * xm), 1.0, 1e-9);
  }
  {
    Law::History h;
    const dem::PairForce pf = run(1.001, h);
    EXPECT_NEAR(pf.ft / (kMu * fn), 1.0, 1e-12);  // sliding, |xi| capped at xi_max
    EXPECT_NEAR(h.t.xi.norm() / xm, 1.0, 1e-9);
  }
  {  // incremental form: initial stiffness 8 G* a with the branch radius
    LawI::History h;
    for (int k = 1; k <= 200; ++k) LawI::eval(geom(dmax * k / 200), LawI::make(s), h, dt);
    for (int k = 1; k <= 100; ++k)
      LawI::eval(geom(dmax + (d - dmax) * k / 100), LawI::make(s), h, dt);
    const Real dx = 1e-3 * xm;
    const dem::PairForce pf = LawI::eval(geom(d, dx / dt), LawI::make(s), h, dt);
    EXPECT_NEAR(pf.ft / (8 * s.g_star * a_branch * dx), 1.0, 1e-9);
  }
}

}  // namespace
