// Rolling resistance (PHYSICS.md "Rolling friction"; physics-notes section 6).
//
// Rolling sphere on a plane, constant rolling torque M = mu_r R F_n (opposing w).
// Frame: the sphere rolls in +x on the bottom plane z = 0, contact point at -R z,
// w = (0, w_y, 0) with no slip v_x = R w_y. Friction F_x acts at the contact point,
// the torque of F_x about the centre is (-R z) x (F_x x) = -R F_x y. Then
//   m a       = F_x
//   I a / R   = -R F_x - mu_r R F_n            (I dw_y/dt, dw_y/dt = a/R)
// => a (m R + I/R) = -mu_r R F_n  =>  a = -mu_r R F_n / (R (m + I/R^2)),
// and with F_n = m g (at rest vertically) and I = 2/5 m R^2:  a = -(5/7) mu_r g.
// The no-slip condition needs |F_x| = (5/7) mu_r m g <= mu_s m g (0.071 <= 0.3 here).
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "contact/law_select.hpp"
#include "core/system.hpp"
#include "integrate/time_step.hpp"

namespace {

using dem::Real;
using dem::Vec3;

// One particle: OpenMP fork/join costs more than the work (see test_chung_ooi.cpp).
struct SingleThread {
  int saved = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(saved); }
};

const dem::Material kMat{2500, 1.0e9, 0.30};
constexpr Real kR = 0.01, kG = 9.81, kMuR = 0.1, kMuS = 0.3;

/// Least-squares slope of y(t).
Real slope(const std::vector<Real>& t, const std::vector<Real>& y) {
  const std::size_t n = t.size();
  Real st = 0, sy = 0;
  for (std::size_t k = 0; k < n; ++k) {
    st += t[k];
    sy += y[k];
  }
  st /= n;
  sy /= n;
  Real num = 0, den = 0;
  for (std::size_t k = 0; k < n; ++k) {
    num += (t[k] - st) * (y[k] - sy);
    den += (t[k] - st) * (t[k] - st);
  }
  return num / den;
}

/// A sphere at its static Hertz overlap on the rigid bottom plane, gravity on, rolling
/// without slip in +x at v0 = w R.
struct Rig {
  dem::System sys;
  std::unique_ptr<dem::EngineBase> eng;
  Real m = 0, inv_I = 0, fn0 = 0;
  dem::InteractionSpec pw;
};

/// step_cap: constant_torque regularised by the I|w|/dt cap instead of its rolling spring.
/// tilt: the plane's slope angle (gravity tilted towards +x) [rad].
Rig make_rig(const std::string& rolling, Real v0, bool step_cap = false, Real tilt = 0) {
  Rig rig;
  dem::System& sys = rig.sys;
  sys.particle = kMat;
  sys.p.resize(1);
  sys.p.id[0] = 0;
  sys.p.r[0] = kR;
  sys.p.set_mass(kMat.density, 1.0);
  rig.m = sys.p.m[0];
  rig.inv_I = sys.p.inv_I[0];
  dem::InteractionSpec pp = dem::mix(kMat, kMat, kMuS, 1.0);
  rig.pw = dem::mix_rigid(kMat, kMuS, 1.0);
  pp.mu_roll = rig.pw.mu_roll = kMuR;
  pp.roll_step_cap = rig.pw.roll_step_cap = step_cap;
  rig.pw.wall = true;
  // static overlap: m g cos(tilt) = 4/3 E* sqrt(R) d0^{3/2}
  rig.fn0 = rig.m * kG * std::cos(tilt);
  const Real d0 = std::pow(3 * rig.fn0 / (4 * rig.pw.e_star * std::sqrt(kR)), 2.0 / 3.0);
  sys.p.x[0] = Vec3(0, 0, kR - d0);
  sys.p.v[0] = Vec3(v0, 0, 0);
  sys.p.w[0] = Vec3(0, v0 / kR, 0);
  for (bool& a : sys.walls.active) a = false;
  sys.walls.active[dem::Walls::kBottom] = true;
  sys.gravity = Vec3(kG * std::sin(tilt), 0, -kG * std::cos(tilt));
  rig.eng = dem::make_engine({"hertz", "mindlin_deresiewicz", rolling, "off"}, pp, rig.pw,
                             /*skin=*/1e-4, /*reach=*/0);
  return rig;
}

// Observables after a step. The torque on the sphere is p.t = -R F_x y + M_roll
// (tangential lever arm + rolling moment, see the frame above), F_x = p.f.x, so
// the applied rolling moment is M_y = p.t.y + R p.f.x; F_n = p.f.z + m g.
Real rolling_moment(const dem::System& s) { return s.p.t[0].y() + kR * s.p.f[0].x(); }
Real normal_force(const Rig& r) { return r.sys.p.f[0].z() + r.m * kG; }

struct RollRun {
  Real a_v = 0, a_w = 0;         // fitted deceleration of v_x and of R w_y [m/s^2]
  Real max_moment_err = 0;       // max |M_y + mu_r R F_n| / (mu_r R F_n) in the fit window
  long window_samples = 0;
  long stop_step = -1;           // first step with w_y <= bound
  Real t_stop = 0;
  Real max_w_after = 0;          // max |w_y| after the stop [rad/s]
  Real max_w_late = 0;           // the same over the last kLate steps
  Real max_dx_late = 0;          // |x - x(start of late window)| over the last kLate steps [m]
  long n_after = 0, flips_after = 0, full_flips = 0;
  Real max_cap_excess = 0;       // max (|M_y| - I |w_half|/dt) / (mu_r R F_n) after the stop
  Real max_opposing = 0;         // max M_y w_half after the stop (> 0: M_y drives w) [W]
  bool finite = true;
  Real bound = 0;                // mu_r R F_n dt / I [rad/s]
};

constexpr long kLate = 5000;

RollRun run_constant_torque(Real dt, Real v0, long steps_after_stop) {
  SingleThread one;
  Rig rig = make_rig("constant_torque", v0, /*step_cap=*/true);
  dem::System& sys = rig.sys;
  const Real a_ref = -5.0 / 7.0 * kMuR * kG;
  const Real t_ref = v0 / -a_ref;
  const Real full = kMuR * kR * rig.fn0;
  RollRun out;
  out.bound = full * dt * rig.inv_I;
  rig.eng->prime(sys, dt);
  std::vector<Real> tt, vv, ww;
  Real m_prev = 0, x_late0 = 0;
  const long max_steps = long(1.5 * t_ref / dt) + steps_after_stop;
  long last = max_steps;
  for (long k = 0; k < last; ++k) {
    rig.eng->step(sys, dt);
    const Real wy = sys.p.w[0].y(), my = rolling_moment(sys);
    out.finite = out.finite && std::isfinite(wy) && std::isfinite(my) &&
                 std::isfinite(sys.p.v[0].x());
    if (out.stop_step < 0) {
      if (sys.time >= 0.1 * t_ref && sys.time <= 0.8 * t_ref) {
        tt.push_back(sys.time);
        vv.push_back(sys.p.v[0].x());
        ww.push_back(kR * wy);
        const Real fn = normal_force(rig);
        out.max_moment_err =
            std::max(out.max_moment_err, std::abs(my + kMuR * kR * fn) / (kMuR * kR * fn));
      }
      if (wy <= out.bound) {
        out.stop_step = k;
        out.t_stop = sys.time;
        last = std::min(max_steps, k + 1 + steps_after_stop);
      }
    } else {
      ++out.n_after;
      out.max_w_after = std::max(out.max_w_after, std::abs(wy));
      if (my * m_prev < 0) {
        ++out.flips_after;
        if (std::abs(my) > 0.5 * full && std::abs(m_prev) > 0.5 * full) ++out.full_flips;
      }
      // w at the force evaluation (after the first half-kick): w_half = w - dt/2 T / I
      const Real w_half = wy - 0.5 * dt * rig.inv_I * sys.p.t[0].y();
      out.max_cap_excess =
          std::max(out.max_cap_excess, (std::abs(my) - std::abs(w_half) / (rig.inv_I * dt)) / full);
      out.max_opposing = std::max(out.max_opposing, my * w_half);
      if (k == last - kLate) x_late0 = sys.p.x[0].x();
      if (k >= last - kLate) {
        out.max_w_late = std::max(out.max_w_late, std::abs(wy));
        out.max_dx_late = std::max(out.max_dx_late, std::abs(sys.p.x[0].x() - x_late0));
      }
    }
    m_prev = my;
  }
  out.window_samples = long(tt.size());
  if (tt.size() > 2) {
    out.a_v = slope(tt, vv);
    out.a_w = slope(tt, ww);
  }
  return out;
}

// dt = 1e-5 s: the Hertz contact at rest (k_n = 2 E* a ~ 2e5 N/m, m ~ 0.0105 kg) has
// a period of 1.5 ms and the tangential Mindlin spring (k_t = 8 G* a ~ 1.6e5 N/m) one
// of ~0.9 ms, so >= 90 steps per period. The sudden rolling torque at t = 0 excites
// the undamped tangential spring, so v_x carries a ripple (~1e-4 m/s) on the linear
// decay; the least-squares fit over 0.1..0.8 of the stopping time (~110 ripple
// periods) averages it to ~0.3 % of a. Tolerance 2 % (the brief's): a moment with R*
// = R/2, a missing factor I/R^2 (a = -mu_r g, +40 %) or any cap active away from
// rest (decelerates faster) fails it.
TEST(RollingConstantTorqueStepCap, RollingSphereDeceleratesAtFiveSeventhsMuRGAndStaysStopped) {
  const Real dt = 1e-5, v0 = 0.1;
  const Real a_ref = -5.0 / 7.0 * kMuR * kG;
  const RollRun r = run_constant_torque(dt, v0, 10000);
  std::printf("[rolling] a_v/a_ref = %.6f, a_w/a_ref = %.6f, t_stop = %.5f s (v0/|a| = %.5f), "
              "max|w| after stop = %.3g rad/s (bound %.3g), late %.3g, flips %ld/%ld\n",
              r.a_v / a_ref, r.a_w / a_ref, r.t_stop, v0 / -a_ref, r.max_w_after, r.bound,
              r.max_w_late, r.flips_after, r.n_after);
  ASSERT_TRUE(r.finite);
  ASSERT_GT(r.window_samples, 1000);
  EXPECT_NEAR(r.a_v / a_ref, 1.0, 0.02) << "a_v = " << r.a_v << ", theory " << a_ref;
  EXPECT_NEAR(r.a_w / a_ref, 1.0, 0.02) << "a_w = " << r.a_w << ", theory " << a_ref;
  // Away from rest the regularisation is inactive: the applied moment is the paper's
  // -mu_r R F_n w/|w| to rounding (1e-12; the moment is recovered as the difference
  // p.t_y + R p.f_x of terms of the same size, ~1e-16 relative).
  EXPECT_LT(r.max_moment_err, 1e-12);
  // Stops when it should: t_stop = v0/|a| within 2 % (same reason as above).
  ASSERT_GE(r.stop_step, 0) << "never stopped";
  EXPECT_NEAR(r.t_stop / (v0 / -a_ref), 1.0, 0.02);
  ASSERT_GE(r.n_after, 9000);
  // Stays stopped. Bound: one step's worth of the full rolling torque,
  // mu_r R F_n dt / I. Argument: once the per-particle cap binds, the step from w_half
  // to the next w_half is w' = w + dt (T_s + M)/I with M = -I w/dt, i.e. w' = dt T_s / I,
  // T_s = -R F_x the tangential spring's torque, and |T_s| after the stop stays below
  // mu_r R F_n (the spring's force there is a few 1e-3 N, R F_x ~ 3e-5 < 1e-4 N m).
  EXPECT_LE(r.max_w_after, r.bound) << "w chatters above one step of the rolling torque";
  // The cap also damps the spring's ripple: the sphere ends at rest. Late window (the
  // last 5000 steps, >= 0.05 s after the stop): |w| < 1 % of the bound and the centre
  // moves < 1e-6 R.
  EXPECT_LE(r.max_w_late, 0.01 * r.bound);
  EXPECT_LE(r.max_dx_late, 1e-6 * kR);
  // No chatter: the rolling moment never flips sign between two steps at (more than
  // half) its full value, as the unregularised law does every step at rest; it changes
  // sign only with the tangential spring's slow oscillation (period ~90-180 steps, so
  // a few flips per period): <= 1 flip per 20 steps. An unregularised law gives ~1 per
  // step.
  EXPECT_EQ(r.full_flips, 0);
  EXPECT_LE(r.flips_after, r.n_after / 20);
  // The regularisation itself: |M| <= I |w_half| / dt (relative slack 1e-9 of the full
  // moment for rounding) and M never drives w (M w_half <= 0).
  EXPECT_LE(r.max_cap_excess, 1e-9);
  EXPECT_LE(r.max_opposing, 0.0);
}

// Same run at half the time step: the cap I|w|/dt doubles, so if it acted anywhere away
// from rest the fitted deceleration would change. Both runs resolve the tangential
// ripple (90 and 180 steps per period), so their fits differ by far less than the
// ripple's 0.3 %; tolerance 0.5 %.
TEST(RollingConstantTorqueStepCap, DecelerationIndependentOfTimeStepAwayFromRest) {
  const Real v0 = 0.1;
  const RollRun a = run_constant_torque(1e-5, v0, 100);
  const RollRun b = run_constant_torque(0.5e-5, v0, 100);
  std::printf("[rolling] a(dt)/a(dt/2) = %.6f\n", a.a_v / b.a_v);
  ASSERT_TRUE(a.finite && b.finite);
  EXPECT_NEAR(a.a_v / b.a_v, 1.0, 0.005);
  EXPECT_LT(b.max_moment_err, 1e-12);
}

// ---------------------------------------------------------------- zero spin
TEST(RollingConstantTorqueStepCap, ZeroSpinGivesExactlyZeroMomentAndNoNaN) {
  using RC = dem::RollingConstantTorque;
  const RC::Params p{kMuR, 1e9, 2.25, /*step_cap=*/true};
  RC::History h;
  const dem::NormalResult nr{2.0, 1e-4, 0};
  // both at rest
  dem::ContactGeometry g = dem::sphere_sphere(Vec3(0, 0, 0), Vec3(0.0019, 0, 0), 0.001, 0.001,
                                              Vec3::Zero(), Vec3::Zero(), Vec3::Zero(),
                                              Vec3::Zero(), 1.0);
  dem::RollingMoments mm = RC::eval(g, p, h, nr, 1e-6);
  EXPECT_TRUE(mm.mi == Vec3::Zero()) << mm.mi.transpose();
  EXPECT_TRUE(mm.mj == Vec3::Zero()) << mm.mj.transpose();
  // i at rest, j spinning: each particle's own R and w (R_j = 0.5 mm here)
  g = dem::sphere_sphere(Vec3(0, 0, 0), Vec3(0.0014, 0, 0), 0.001, 0.0005, Vec3::Zero(),
                         Vec3::Zero(), Vec3::Zero(), Vec3(0, 3.0, 4.0), 1.0);
  mm = RC::eval(g, p, h, nr, 1e-6);
  EXPECT_TRUE(mm.mi == Vec3::Zero());
  const Vec3 mj_ref = -kMuR * 0.0005 * 2.0 * Vec3(0, 0.6, 0.8);
  EXPECT_LE((mm.mj - mj_ref).norm(), 1e-15 * mj_ref.norm()) << mm.mj.transpose();
  // tiny spins: |w|^2 underflows to 0 (1e-300: zero moment), is subnormal (1e-160:
  // |w|^2 keeps only ~1e-6 relative precision, so w/|w| is a unit vector to ~1e-6 only),
  // or is normal (1e-20: full moment to rounding). All finite; after the per-particle
  // cap the applied moment is <= I |w| / dt, i.e. negligible.
  const Real full = kMuR * 0.001 * 2.0, inv_I = 1.0 / 4e-10, dt = 1e-6;
  for (Real w : {1e-300, 1e-160, 1e-20}) {
    g.wi = Vec3(w, 0, 0);
    mm = RC::eval(g, p, h, nr, dt);
    EXPECT_TRUE(mm.mi.allFinite()) << w;
    EXPECT_LE(mm.mi.norm(), full * (w == 1e-160 ? 1 + 1e-4 : 1 + 1e-15)) << w;
    const Vec3 lim = RC::limit(mm.mi, g.wi, inv_I, dt);
    EXPECT_TRUE(lim.allFinite()) << w;
    EXPECT_LE(lim.norm(), w / (inv_I * dt) * (1 + 1e-12)) << w;
  }
  EXPECT_NEAR(RC::eval(g, p, h, nr, dt).mi.norm(), full, 1e-15 * full);  // 1e-20 still rolls
  g.wi = Vec3(1e-300, 0, 0);
  EXPECT_TRUE(RC::eval(g, p, h, nr, dt).mi == Vec3::Zero());
  // the per-particle cap at w = 0: zero moment, no 0/0
  const Vec3 z = RC::limit(Vec3::Zero(), Vec3::Zero(), 1e9, 1e-6);
  EXPECT_TRUE(z == Vec3::Zero());
  const Vec3 z2 = RC::limit(Vec3(1e-3, 0, 0), Vec3::Zero(), 1e9, 1e-6);
  EXPECT_TRUE(z2.allFinite());
  EXPECT_EQ(z2.norm(), 0.0);
}

// Through the engine: a sphere resting on the plane without spin keeps w exactly 0.
TEST(RollingConstantTorque, SphereAtRestStaysExactlyAtRest) {
  for (bool step_cap : {false, true}) {
  SCOPED_TRACE(step_cap ? "step_cap" : "spring");
  SingleThread one;
  Rig rig = make_rig("constant_torque", 0.0, step_cap);
  const Real dt = 1e-5;
  rig.eng->prime(rig.sys, dt);
  for (int k = 0; k < 2000; ++k) {
    rig.eng->step(rig.sys, dt);
    ASSERT_TRUE(rig.sys.p.t[0].allFinite() && rig.sys.p.w[0].allFinite()) << k;
    ASSERT_TRUE(rig.sys.p.w[0] == Vec3::Zero()) << k << ": " << rig.sys.p.w[0].transpose();
    ASSERT_EQ(rolling_moment(rig.sys), 0.0) << k;
  }
  EXPECT_GT(normal_force(rig), 0.99 * rig.fn0);  // it is in contact throughout
  }
}

// ---------------------------------------------------------------- EPSD
// Spring-slider law (Ai et al. 2011 type C without the dashpot): M <- M - k_r w_t dt,
// k_r = 2.25 (2 E* a) mu_r^2 R*^2, |M| <= mu_r R* |F_n|; +M on i, -M on j.
TEST(RollingEpsd, InitialStiffnessCapAndUnloading) {
  using RE = dem::RollingEpsd;
  const Real e_star = 3.0e9, mu_r = 0.2, fn = 5.0, a = 2e-5, dt = 1e-7;
  const RE::Params p{mu_r, e_star};
  const Real ri = 0.001, rj = 0.0006;
  const Real rs = ri * rj / (ri + rj);
  const Vec3 wi(0.3, 40.0, 0.0), wj(0.0, -10.0, 7.0);  // n = +x: the x parts are twist
  const dem::ContactGeometry g = dem::sphere_sphere(Vec3(0, 0, 0), Vec3(ri + rj - 1e-6, 0, 0),
                                                    ri, rj, Vec3::Zero(), Vec3::Zero(), wi, wj,
                                                    1.0);
  const dem::NormalResult nr{fn, a, 0};
  const Real kr = 2.25 * (2 * e_star * a) * mu_r * mu_r * rs * rs;
  const Vec3 wt(0, 50.0, -7.0);  // (wi - wj) without its x (normal) part
  RE::History h;
  dem::RollingMoments mm = RE::eval(g, p, h, nr, dt);
  // first step: M = -k_r dt w_t (closed form, 1e-12)
  const Vec3 m1 = -kr * dt * wt;
  EXPECT_LE((mm.mi - m1).norm(), 1e-12 * m1.norm()) << mm.mi.transpose() << " vs " << m1.transpose();
  EXPECT_LE((mm.mj + m1).norm(), 1e-12 * m1.norm());
  // grows linearly while elastic: after k steps M = -k k_r dt w_t
  const Real cap = mu_r * rs * fn;
  const long k_el = long(0.5 * cap / (kr * dt * wt.norm()));
  ASSERT_GT(k_el, 3);
  for (long k = 1; k < k_el; ++k) mm = RE::eval(g, p, h, nr, dt);
  EXPECT_LE((mm.mi - Real(k_el) * m1).norm(), 1e-9 * k_el * m1.norm());
  // keeps turning: capped at mu_r R* F_n (full mobilisation), antiparallel to w_t
  for (long k = 0; k < 4 * k_el; ++k) mm = RE::eval(g, p, h, nr, dt);
  EXPECT_NEAR(mm.mi.norm() / cap, 1.0, 1e-12);
  EXPECT_LE((mm.mi / mm.mi.norm() + wt.normalized()).norm(), 1e-12);
  // reverse the roll: unloads elastically from the cap by k_r dt |w_t| per step
  dem::ContactGeometry g2 = g;
  g2.wi = wj;
  g2.wj = wi;
  mm = RE::eval(g2, p, h, nr, dt);
  EXPECT_NEAR(mm.mi.norm(), cap - kr * dt * wt.norm(), 1e-12 * cap);
}

struct EpsdRun {
  Real a_v = 0, t_stop = -1, max_ke_after = 0, max_dx_after = 0, ke0 = 0, max_w_after = 0;
  Real max_moment = 0;  // max |M_y| / (mu_r R F_n) over the run
  bool finite = true;
};

/// A spring-limited rolling law ("epsd", or "constant_torque" with its rolling spring).
EpsdRun run_epsd(Real dt, Real v0, long steps_after_stop, const char* rolling = "epsd") {
  SingleThread one;
  Rig rig = make_rig(rolling, v0);
  dem::System& sys = rig.sys;
  const Real a_ref = -5.0 / 7.0 * kMuR * kG, t_ref = v0 / -a_ref;
  EpsdRun out;
  rig.eng->prime(sys, dt);
  out.ke0 = rig.eng->observe(sys).kinetic_energy;
  std::vector<Real> tt, vv;
  Real x_stop = 0;
  long last = long(1.5 * t_ref / dt) + steps_after_stop;
  for (long k = 0; k < last; ++k) {
    rig.eng->step(sys, dt);
    const Real wy = sys.p.w[0].y();
    out.finite = out.finite && std::isfinite(wy) && std::isfinite(sys.p.v[0].x());
    out.max_moment =
        std::max(out.max_moment, std::abs(rolling_moment(sys)) / (kMuR * kR * normal_force(rig)));
    if (out.t_stop < 0) {
      if (sys.time >= 0.1 * t_ref && sys.time <= 0.8 * t_ref) {
        tt.push_back(sys.time);
        vv.push_back(sys.p.v[0].x());
      }
      if (wy <= 0) {
        out.t_stop = sys.time;
        x_stop = sys.p.x[0].x();
        last = k + 1 + steps_after_stop;
      }
    } else {
      out.max_ke_after = std::max(out.max_ke_after, rig.eng->observe(sys).kinetic_energy);
      out.max_dx_after = std::max(out.max_dx_after, std::abs(sys.p.x[0].x() - x_stop));
      out.max_w_after = std::max(out.max_w_after, std::abs(wy));
    }
  }
  if (tt.size() > 2) out.a_v = slope(tt, vv);
  return out;
}

// A sphere given a small spin (v0 = 0.05 m/s, w = 5 rad/s) on the plane, EPSD law.
// Rolling spring: a = sqrt(R d0) ~ 8.9e-5 m, k_r = 2.25 (2E*a) mu_r^2 R^2 ~ 0.44 N m/rad,
// so the spring mobilises within ~M_cap/(k_r w) ~ 5e-5 s; from then on it slides at
// the cap mu_r R F_n, the deceleration is the constant-torque one, -(5/7) mu_r g (2 %,
// same fit as above). Then it comes to rest: with no dashpot the spring holds the
// sphere in an undamped rocking about the stopping point, within the elastic range.
// Bounds (after the stop, the first step with w_y <= 0):
//  * energy: the rocking's energy is at most what the two springs can hold,
//    M_cap^2/(2 k_r) (rolling spring at its cap) + 1.5 (mu_s F_n)^2 / k_t (the Mindlin
//    spring at full mobilisation, int_0^xi_max F dxi <= mu_s F_n xi_max,
//    xi_max = 3 mu_s F_n/(16 G* a) = 1.5 mu_s F_n / k_t), ~1.3e-3 of the initial KE;
//  * position: the centre stays within 2 R M_cap/k_r (rocking from one extreme of the
//    rolling spring to the other) + 2 xi_max of where it stopped (~5e-6 m, vs 1.8 mm
//    rolled).
void expect_spinning_sphere_comes_to_rest(const char* rolling) {
  const Real dt = 1e-5, v0 = 0.05;
  const EpsdRun r = run_epsd(dt, v0, 10000, rolling);
  Rig rig = make_rig(rolling, v0);  // for the constants only
  const Real a0 = std::sqrt(kR * (kR - rig.sys.p.x[0].z()));
  const Real kr = 2.25 * (2 * rig.pw.e_star * a0) * kMuR * kMuR * kR * kR;
  const Real kt = 8 * rig.pw.g_star * a0;
  const Real mcap = kMuR * kR * rig.fn0, ft_cap = kMuS * rig.fn0;
  const Real e_bound = mcap * mcap / (2 * kr) + 1.5 * ft_cap * ft_cap / kt;
  const Real x_bound = 2 * kR * mcap / kr + 2 * 1.5 * ft_cap / kt;
  const Real a_ref = -5.0 / 7.0 * kMuR * kG;
  std::printf("[%s] a/a_ref = %.6f, t_stop = %.5f s, KE after/KE0 = %.3g (bound %.3g), "
              "|dx| after = %.3g m (bound %.3g), max|w| after %.3g, max|M|/cap %.9f\n",
              rolling, r.a_v / a_ref, r.t_stop, r.max_ke_after / r.ke0, e_bound / r.ke0,
              r.max_dx_after, x_bound, r.max_w_after, r.max_moment);
  ASSERT_TRUE(r.finite);
  EXPECT_NEAR(r.a_v / a_ref, 1.0, 0.02);
  ASSERT_GT(r.t_stop, 0) << "never stopped";
  EXPECT_NEAR(r.t_stop / (v0 / -a_ref), 1.0, 0.02);
  EXPECT_LE(r.max_ke_after, e_bound);
  EXPECT_LE(r.max_dx_after, x_bound);
  // the spring moment never exceeds mu_r R* F_n (rounding of the recovered moment 1e-12)
  EXPECT_LE(r.max_moment, 1 + 1e-12);
}

TEST(RollingEpsd, SpinningSphereOnPlaneComesToRest) { expect_spinning_sphere_comes_to_rest("epsd"); }

// ---------------------------------------------------------------- constant torque, spring
// The default regularisation of the paper's law: a rolling spring per contact side. On a
// wall (R* = R_i, w_j = 0, w_i tangential) it is the EPSD spring exactly, so the same run
// and bounds hold: rolling, the moment is the paper's mu_r R F_n (deceleration 5/7 mu_r g,
// 2 %); at rest it holds the sphere within its elastic range.
TEST(RollingConstantTorqueSpring, SpinningSphereOnPlaneDeceleratesAndComesToRest) {
  expect_spinning_sphere_comes_to_rest("constant_torque");
}

// Law level: each side its own spring on its own full w (twist included, as the paper's
// w/|w|) and radius: M_i <- M_i - kappa (2E*a) mu_r^2 R_i^2 w_i dt, |M_i| <= mu_r R_i F_n.
TEST(RollingConstantTorqueSpring, FirstStepCapAndUnloadingPerSide) {
  using RC = dem::RollingConstantTorque;
  const Real e_star = 3.0e9, mu_r = 0.2, fn = 5.0, a = 2e-5, dt = 1e-7, kappa = 2.25;
  const RC::Params p{mu_r, e_star, kappa, false};
  const Real ri = 0.001, rj = 0.0006;
  const Vec3 wi(0.3, 40.0, 0.0), wj(0.0, -10.0, 7.0);
  const dem::ContactGeometry g = dem::sphere_sphere(Vec3(0, 0, 0), Vec3(ri + rj - 1e-6, 0, 0),
                                                    ri, rj, Vec3::Zero(), Vec3::Zero(), wi, wj,
                                                    1.0);
  const dem::NormalResult nr{fn, a, 0};
  const Real ki = kappa * (2 * e_star * a) * mu_r * mu_r * ri * ri;
  const Real kj = kappa * (2 * e_star * a) * mu_r * mu_r * rj * rj;
  RC::History h;
  dem::RollingMoments mm = RC::eval(g, p, h, nr, dt);
  EXPECT_LE((mm.mi + ki * dt * wi).norm(), 1e-12 * ki * dt * wi.norm());
  EXPECT_LE((mm.mj + kj * dt * wj).norm(), 1e-12 * kj * dt * wj.norm());
  // keeps turning: each side capped at its own mu_r R F_n, antiparallel to its own w
  const Real cap_i = mu_r * ri * fn, cap_j = mu_r * rj * fn;
  const long k_full = long(4 * std::max(cap_i / (ki * dt * wi.norm()), cap_j / (kj * dt * wj.norm())));
  for (long k = 0; k < k_full; ++k) mm = RC::eval(g, p, h, nr, dt);
  EXPECT_NEAR(mm.mi.norm() / cap_i, 1.0, 1e-12);
  EXPECT_NEAR(mm.mj.norm() / cap_j, 1.0, 1e-12);
  EXPECT_LE((mm.mi / mm.mi.norm() + wi.normalized()).norm(), 1e-11);
  EXPECT_LE((mm.mj / mm.mj.norm() + wj.normalized()).norm(), 1e-11);
  // reverse i's spin: its spring unloads elastically, by k_i dt |w_i| per step
  dem::ContactGeometry g2 = g;
  g2.wi = -wi;
  mm = RC::eval(g2, p, h, nr, dt);
  EXPECT_NEAR(mm.mi.norm(), cap_i - ki * dt * wi.norm(), 1e-12 * cap_i);
  // a wall side (R = 0) carries no moment
  dem::ContactGeometry gw = g;
  gw.rj = 0;
  RC::History hw;
  EXPECT_TRUE(RC::eval(gw, p, hw, nr, dt).mj == Vec3::Zero());
  // separation resets it (ContactLaw::separate clears the history)
  EXPECT_TRUE(RC::History{}.mi == Vec3::Zero());
}

// ---------------------------------------------------------------- rest, both forms
// A sphere at rest on a plane inclined at tan(theta) = mu_r / 2: the rolling resistance
// must hold it (the friction's torque R m g sin(theta) is half the paper's mu_r R F_n).
//  * spring: it turns by phi = R m g sin(theta) / k_r and stays (rocking about that angle,
//    undamped); the same for dt and dt/2.
//  * step_cap: the cap admits w = R m g sin(theta) dt / I every step: the sphere creeps
//    down the slope at a rate proportional to dt. This is the time-step dependence of the
//    compaction (docs/accuracy-cost.md, the rolling ablation).
struct InclineRun {
  Real phi_mean = 0;     // mean rotation over [t/5, t] [rad]
  Real creep = 0;        // drift of the mean rotation, [t/2, 3t/4] to [3t/4, t] [rad/s]
  Real phi_eq = 0;       // R m g sin(theta) / k_r
  bool finite = true;
};

InclineRun run_incline(bool step_cap, Real dt, Real t_end) {
  SingleThread one;
  const Real tilt = std::atan(0.5 * kMuR);
  Rig rig = make_rig("constant_torque", 0.0, step_cap, tilt);
  dem::System& sys = rig.sys;
  const Real a0 = std::sqrt(kR * (kR - sys.p.x[0].z()));
  const Real kr = 2.25 * (2 * rig.pw.e_star * a0) * kMuR * kMuR * kR * kR;
  InclineRun out;
  out.phi_eq = kR * rig.m * kG * std::sin(tilt) / kr;
  rig.eng->prime(sys, dt);
  const long steps = std::lround(t_end / dt);
  Real phi = 0, sum_phi = 0, sum3 = 0, sum4 = 0;
  long n_mean = 0, n3 = 0, n4 = 0;
  for (long k = 0; k < steps; ++k) {
    rig.eng->step(sys, dt);
    phi += sys.p.w[0].y() * dt;
    out.finite = out.finite && sys.p.w[0].allFinite();
    if (k >= steps / 5) {
      sum_phi += phi;
      ++n_mean;
    }
    if (k >= steps / 2 && k < 3 * steps / 4) {
      sum3 += phi;
      ++n3;
    } else if (k >= 3 * steps / 4) {
      sum4 += phi;
      ++n4;
    }
  }
  out.phi_mean = sum_phi / n_mean;
  out.creep = (sum4 / n4 - sum3 / n3) / (0.25 * t_end);
  return out;
}

TEST(RollingAtRest, ResistanceAtRestDoesNotDependOnTimeStep) {
  const Real t_end = 0.4;  // ~35 periods of the rolling spring's rocking (11 ms)
  const InclineRun a = run_incline(false, 1e-5, t_end), b = run_incline(false, 0.5e-5, t_end);
  const InclineRun ca = run_incline(true, 1e-5, t_end), cb = run_incline(true, 0.5e-5, t_end);
  std::printf("[rest] spring: phi/phi_eq = %.5f (dt), %.5f (dt/2), drift %.3g / %.3g rad/s; "
              "step_cap: drift %.4g (dt) / %.4g (dt/2) rad/s, ratio %.4f (phi_eq %.3g rad)\n",
              a.phi_mean / a.phi_eq, b.phi_mean / b.phi_eq, a.creep, b.creep, ca.creep, cb.creep,
              ca.creep / cb.creep, a.phi_eq);
  ASSERT_TRUE(a.finite && b.finite && ca.finite && cb.finite);
  // spring: the static angle of the closed form (mean over ~30 rocking periods: 3 %),
  // the same for both steps (0.5 %), and no creep: the mean angle of the last quarter
  // of the run is that of the quarter before within 10 % of phi_eq (~9 rocking periods
  // each), where step_cap drifts by ~1.1 phi_eq (dt) per quarter.
  EXPECT_NEAR(a.phi_mean / a.phi_eq, 1.0, 0.03);
  EXPECT_NEAR(a.phi_mean / b.phi_mean, 1.0, 0.005);
  EXPECT_LT(std::abs(a.creep) * 0.25 * t_end, 0.1 * a.phi_eq);
  EXPECT_LT(std::abs(b.creep) * 0.25 * t_end, 0.1 * b.phi_eq);
  // step_cap: creeps at g sin(theta) dt / (0.4 R) (5 %), so halving dt halves it
  const Real creep_ref = kG * std::sin(std::atan(0.5 * kMuR)) * 1e-5 / (0.4 * kR);
  EXPECT_NEAR(ca.creep / creep_ref, 1.0, 0.05);
  EXPECT_NEAR(ca.creep / cb.creep, 2.0, 0.1);
}

}  // namespace

namespace {
// The critical step counts the rolling spring: sqrt(I/k_r) of the smallest particle,
// k_r = kappa (2 E* a) mu_r^2 R^2, a at max_overlap_ratio. At kappa = 2.25, mu_r = 0.2 its
// frequency is sqrt(1.25 kappa mu_r^2) = 0.34 of the normal mode's: not limiting. A stiff
// spring (kappa = 1e4) limits the step, and the step cap (no spring) never does.
TEST(RollingSpringStep, CriticalStepCountsTheRollingSpring) {
  const dem::Material glass{2500, 1.0e9, 0.30};
  const Real rmin = 0.001, rmax = 0.002, ratio = 0.05;
  dem::InteractionSpec pp = dem::mix(glass, glass, 0.3, 1.0), pw = dem::mix_rigid(glass, 0.1, 1.0);
  const dem::CriticalStep none = dem::critical_step(glass, rmin, rmax, 1.0, pp, pw, ratio);
  for (dem::InteractionSpec* sp : {&pp, &pw}) sp->mu_roll = 0.2;
  const dem::CriticalStep soft = dem::critical_step(glass, rmin, rmax, 1.0, pp, pw, ratio);
  EXPECT_EQ(soft.contact, none.contact);
  for (dem::InteractionSpec* sp : {&pp, &pw}) sp->roll_stiffness = 1e4;
  const dem::CriticalStep stiff = dem::critical_step(glass, rmin, rmax, 1.0, pp, pw, ratio);
  // the particle-wall contact of the smallest particle: a = sqrt(R delta), delta = ratio R
  const Real m = glass.density * 4.0 / 3.0 * dem::kPi * rmin * rmin * rmin;
  const Real a = std::sqrt(rmin * ratio * rmin);
  const Real kr_r2 = 1e4 * 2 * pw.e_star * a * 0.04;
  const Real ref = std::sqrt(0.4 * m / kr_r2);
  EXPECT_NEAR(stiff.contact / ref, 1.0, 1e-12);
  EXPECT_LT(stiff.contact, none.contact);
  EXPECT_NE(stiff.limiting.find("rolling spring"), std::string::npos) << stiff.limiting;
  for (dem::InteractionSpec* sp : {&pp, &pw}) sp->roll_step_cap = true;
  EXPECT_EQ(dem::critical_step(glass, rmin, rmax, 1.0, pp, pw, ratio).contact, none.contact);
}
}  // namespace
