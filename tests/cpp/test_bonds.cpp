// Potyondy & Cundall (2004) parallel bonds (PHYSICS.md "Bonds"; physics-notes section 4;
// the sign conventions and formulas are those of solver/bonds/parallel_bond.hpp).
//  1. a bonded pair under prescribed motion in its four modes (tension, shear, bending,
//     twist): stiffnesses k_n A, k_t A, k_n I, k_t J and the force and moment on each end;
//  2. breakage exactly at the threshold of each mode, the break record, and a broken bond
//     that never acts again;
//  3. objectivity: a loaded bond turned rigidly keeps its forces and moments;
//  4. energy of a free bonded pair in the Engine: nothing created over hundreds of periods;
//  5. a bonded chain as a cantilever under a tip load, against the Euler-Bernoulli beam and
//     against the exact result for the discrete chain of springs;
//  6. the bond time step: analytic per mode, and the step limit it implies is the real one.
// Runs on the Engine use one OpenMP thread (restored afterwards): a few particles do not pay
// for a fork/join and the results do not depend on the thread count.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bonds/parallel_bond.hpp"
#include "contact/law_select.hpp"
#include "core/system.hpp"

namespace {

using dem::BreakMode;
using dem::Index;
using dem::Real;
using dem::Vec3;

struct SingleThread {
  int saved = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(saved); }
};

struct Stopwatch {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

constexpr Real kPi = dem::kPi;
constexpr Real kR = 1e-3;         // particle radius [m]
constexpr Real kRb = 0.68 * kR;   // bond radius, lambda = 0.68 [m]
constexpr Real kL0 = 2 * kR;      // bond length of touching spheres [m]
constexpr Real kYb = 200e6;       // Y_b of the paper [Pa]
constexpr Real kSigma = 15e6;     // sigma_b of the paper [Pa]
constexpr Real kPsi = 2.5;        // k_n/k_t != 1, so that k_n and k_t cannot be confused
constexpr Real kTopZ = 0.0123;    // punch position handed to the break log [m]
const dem::Material kMat{2500, 1.0e9, 0.30};

Real area(Real rb) { return kPi * rb * rb; }
Real inertia(Real rb) { return 0.25 * kPi * rb * rb * rb * rb; }
Real polar(Real rb) { return 0.5 * kPi * rb * rb * rb * rb; }

dem::BondSpec make_spec(Real psi, Real strength) {
  dem::BondSpec s;
  s.youngs = kYb;
  s.stiffness_ratio = psi;
  s.lambda = 0.68;
  s.strength = strength;
  s.radius_reading = "min_radius";
  return s;
}

Real rel(Real a, Real b) { return std::abs(a - b) / std::abs(b); }
Real rel(const Vec3& a, const Vec3& b) { return (a - b).norm() / b.norm(); }

/// A generic bond axis (no component zero) with two unit vectors completing a right-handed
/// orthonormal frame.
const Vec3 kN0 = Vec3(1, 2, 2) / 3;
const Vec3 kT0 = Vec3(2, -2, 1) / 3;
const Vec3 kE0 = kN0.cross(kT0);

/// Two spheres and one bond between them under prescribed motion. Each increment moves the
/// centres by v dt and then updates the bond with the same v and w: the order of the
/// Engine's step (positions, then forces), so that the bond's increments add up to the
/// displacement of the centres.
struct Pair {
  SingleThread one;  // two particles do not pay for a fork/join
  dem::Particles p;
  dem::BondSet bonds;
  Real dt = 1e-6;
  long step = 0;

  Pair(const dem::BondSpec& spec, const Vec3& n) : bonds(spec) {
    p.resize(2);
    p.id = {17, 42};
    p.r = {kR, kR};
    p.x[0] = Vec3(0.01, -0.02, 0.03);
    p.x[1] = p.x[0] + kL0 * n;
    p.set_mass(kMat.density, 1.0);
    bonds.add(p, 0, 1, kRb);
  }
  void apply() {
    for (Vec3& f : p.f) f.setZero();
    for (Vec3& t : p.t) t.setZero();
    ++step;
    bonds.apply(p, dt, step * dt, step, kTopZ);
  }
  void increment(const Vec3& vi, const Vec3& vj, const Vec3& wi, const Vec3& wj) {
    p.v = {vi, vj};
    p.w = {wi, wj};
    p.x[0] += dt * vi;
    p.x[1] += dt * vj;
    apply();
  }
  Vec3 n() const { return (p.x[1] - p.x[0]).normalized(); }
  Real len() const { return (p.x[1] - p.x[0]).norm(); }
  Real kn() const { return kYb / kL0; }
  Real kt() const { return kn() / bonds.spec().stiffness_ratio; }
};

// =====================================================================================
// 1. Stiffness of a pair, four modes
// =====================================================================================
// Tolerance 0.1 %: tension, bending and twist are exact up to rounding (n does not turn);
// in shear n turns by theta = u/L = 1e-3 and the increments integrate |v_s| = V cos(theta),
// a relative error theta^2/6 ~ 2e-7. Using k_n for k_t (psi = 2.5) is a 150 % error, I for J
// or pi R^4/2 for I a 100 % error, a sign error 200 %.

constexpr long kSteps = 1000;
constexpr Real kU = 1e-3 * kL0;  // displacement of tension and shear [m]
constexpr Real kTheta = 1e-3;    // relative rotation of bending and twist [rad]

TEST(BondPairStiffness, PureTensionGivesKnAuAlongTheAxis) {
  Pair pr(make_spec(kPsi, kSigma), kN0);
  const Vec3 vj = kN0 * (kU / (kSteps * pr.dt));  // j pulled away along n
  for (long k = 0; k < kSteps; ++k) pr.increment(Vec3::Zero(), vj, Vec3::Zero(), Vec3::Zero());
  const Real u = pr.len() - kL0, fref = pr.kn() * area(kRb) * u;
  const dem::BondSet& b = pr.bonds;
  std::printf("[bond tension] u = %.6e m (%.3g of L), fn = %.9e N, -kn A u = %.9e N, rel %.2e\n",
              u, u / kL0, b.fn(0), -fref, rel(b.fn(0), -fref));
  EXPECT_NEAR(u, kU, 1e-9 * kU);
  EXPECT_LT(rel(b.fn(0), -fref), 1e-3);  // tension: fn < 0 (compression positive)
  EXPECT_LT(b.fs(0).norm(), 1e-9 * fref);
  EXPECT_EQ(b.mt(0), 0.0);
  EXPECT_EQ(b.mb(0).norm(), 0.0);
  // i is pulled towards j, j towards i; no moment
  EXPECT_LT(rel(pr.p.f[0], fref * kN0), 1e-3) << pr.p.f[0].transpose();
  EXPECT_LT(rel(pr.p.f[1], -fref * kN0), 1e-3) << pr.p.f[1].transpose();
  EXPECT_LT(pr.p.t[0].norm(), 1e-9 * fref * kL0);
  EXPECT_LT(pr.p.t[1].norm(), 1e-9 * fref * kL0);
  EXPECT_NEAR(b.energy(), 0.5 * pr.kn() * area(kRb) * u * u, 1e-3 * 0.5 * fref * u);
}

TEST(BondPairStiffness, PureShearWithRotationsLockedGivesKtAuAndTheLeverMoment) {
  Pair pr(make_spec(kPsi, kSigma), kN0);
  const Vec3 vi = kT0 * (kU / (kSteps * pr.dt));  // i translated across the axis
  for (long k = 0; k < kSteps; ++k) pr.increment(vi, Vec3::Zero(), Vec3::Zero(), Vec3::Zero());
  const Vec3 n = pr.n();
  const Vec3 t = (kT0 - kT0.dot(n) * n).normalized();  // the shear direction in the bond's plane
  const Real A = area(kRb), fref = pr.kt() * A * kU;
  const Vec3 fs_ref = -fref * t;  // resists i's motion
  const dem::BondSet& b = pr.bonds;
  std::printf("[bond shear] |fs| = %.9e N, kt A u = %.9e N, rel %.2e; fn = %.3e N "
              "(second order, -kn A u^2/2L = %.3e N)\n",
              b.fs(0).norm(), fref, rel(b.fs(0), fs_ref), b.fn(0),
              -pr.kn() * A * kU * kU / (2 * kL0));
  EXPECT_LT(rel(b.fs(0), fs_ref), 1e-3);
  EXPECT_LT(std::abs(b.fs(0).dot(n)), 1e-12 * fref);
  EXPECT_EQ(b.mt(0), 0.0);
  EXPECT_EQ(b.mb(0).norm(), 0.0);
  // the axial force is the stretch of second order, u^2/(2L): 1e-3 of |fs|
  const Real fn_ref = -pr.kn() * A * (pr.len() - kL0);
  EXPECT_NEAR(b.fn(0), fn_ref, 1e-2 * std::abs(fn_ref));
  // on i: -fn n + fs; on j: fn n - fs; both ends carry the lever moment (L/2) n x fs
  const Vec3 fi = -fn_ref * n + fs_ref, lever = 0.5 * pr.len() * n.cross(fs_ref);
  EXPECT_LT(rel(pr.p.f[0], fi), 1e-3) << pr.p.f[0].transpose();
  EXPECT_LT(rel(pr.p.f[1], -fi), 1e-3) << pr.p.f[1].transpose();
  EXPECT_LT(rel(pr.p.t[0], lever), 1e-3) << pr.p.t[0].transpose();
  EXPECT_LT(rel(pr.p.t[1], lever), 1e-3) << pr.p.t[1].transpose();
  EXPECT_NEAR(lever.norm(), 0.5 * kL0 * fref, 1e-3 * 0.5 * kL0 * fref);
}

TEST(BondPairStiffness, PureBendingGivesKnIThetaAndNoForce) {
  Pair pr(make_spec(kPsi, kSigma), kN0);
  // w_i = +omega e, w_j = -omega e: relative rotation 2 omega t, w_i + w_j = 0 (no shear)
  const Vec3 w = kE0 * (0.5 * kTheta / (kSteps * pr.dt));
  for (long k = 0; k < kSteps; ++k) pr.increment(Vec3::Zero(), Vec3::Zero(), w, -w);
  const Real mref = pr.kn() * inertia(kRb) * kTheta;
  const dem::BondSet& b = pr.bonds;
  std::printf("[bond bending] |mb| = %.9e N m, kn I theta = %.9e N m, rel %.2e\n",
              b.mb(0).norm(), mref, rel(b.mb(0), -mref * kE0));
  EXPECT_LT(rel(b.mb(0), -mref * kE0), 1e-3);  // resists i's rotation
  EXPECT_EQ(b.fn(0), 0.0);
  EXPECT_EQ(b.fs(0).norm(), 0.0);
  EXPECT_EQ(b.mt(0), 0.0);
  EXPECT_LT(rel(pr.p.t[0], -mref * kE0), 1e-3) << pr.p.t[0].transpose();
  EXPECT_LT(rel(pr.p.t[1], mref * kE0), 1e-3) << pr.p.t[1].transpose();
  EXPECT_EQ(pr.p.f[0].norm(), 0.0);
  EXPECT_EQ(pr.p.f[1].norm(), 0.0);
  EXPECT_NEAR(b.energy(), 0.5 * mref * kTheta, 1e-3 * 0.5 * mref * kTheta);
}

TEST(BondPairStiffness, PureTwistGivesKtJThetaAlongTheAxis) {
  Pair pr(make_spec(kPsi, kSigma), kN0);
  const Vec3 w = kN0 * (0.5 * kTheta / (kSteps * pr.dt));
  for (long k = 0; k < kSteps; ++k) pr.increment(Vec3::Zero(), Vec3::Zero(), w, -w);
  const Real mref = pr.kt() * polar(kRb) * kTheta;
  const dem::BondSet& b = pr.bonds;
  std::printf("[bond twist] mt = %.9e N m, -kt J theta = %.9e N m, rel %.2e\n", b.mt(0), -mref,
              rel(b.mt(0), -mref));
  EXPECT_LT(rel(b.mt(0), -mref), 1e-3);
  EXPECT_EQ(b.fn(0), 0.0);
  EXPECT_EQ(b.fs(0).norm(), 0.0);
  EXPECT_EQ(b.mb(0).norm(), 0.0);
  EXPECT_LT(rel(pr.p.t[0], -mref * kN0), 1e-3) << pr.p.t[0].transpose();
  EXPECT_LT(rel(pr.p.t[1], mref * kN0), 1e-3) << pr.p.t[1].transpose();
  EXPECT_EQ(pr.p.f[0].norm(), 0.0);
  EXPECT_EQ(pr.p.f[1].norm(), 0.0);
  EXPECT_NEAR(b.energy(), 0.5 * mref * kTheta, 1e-3 * 0.5 * mref * kTheta);
}

// =====================================================================================
// 2. Breakage at the threshold
// =====================================================================================
// The threshold x* (displacement or relative rotation) is reached in increments of
// x*/1000.5: after 1000 increments the bond stands at 0.9995 of its strength, after 1001 at
// 1.0005. The margin 5e-4 is far above rounding (and, in shear, above the theta^2/6 ~ 6e-7 of
// the turning axis), so the bond must be intact at 1000 and broken at 1001: the break
// displacement is within one increment (1e-3 of x*) of the threshold.

constexpr long kBefore = 1000;
constexpr Real kSplit = kBefore + 0.5;

struct Motion {
  Vec3 vi = Vec3::Zero(), vj = Vec3::Zero(), wi = Vec3::Zero(), wj = Vec3::Zero();
};

Real angle_to_vertical(const Vec3& n) { return std::acos(std::abs(n.z())) * 180 / kPi; }

/// Drives the pair to the threshold and past it; checks the intact/broken states, the log
/// and the silence of the broken bond while the motion is reversed for a long while.
/// `stress` is the logged stress that names the mode (sigma for Tension, tau for Shear).
void break_at_threshold(Pair& pr, const Motion& m, BreakMode mode, Real strength,
                        Real angle_deg, const char* label) {
  const dem::BondSet& b = pr.bonds;
  for (long k = 1; k <= kBefore; ++k) {
    pr.increment(m.vi, m.vj, m.wi, m.wj);
    ASSERT_EQ(b.state(0), BreakMode::Intact) << label << ": broke early at increment " << k;
  }
  const Real r = kRb, A = area(r), I = inertia(r), J = polar(r);
  const Real sigma = -b.fn(0) / A + b.mb(0).norm() * r / I;
  const Real tau = b.fs(0).norm() / A + std::abs(b.mt(0)) * r / J;
  const Real before = (mode == BreakMode::Tension ? sigma : tau) / strength;
  EXPECT_NEAR(before, kBefore / kSplit, 1e-5) << label;
  EXPECT_GT(pr.p.f[0].norm() + pr.p.t[0].norm(), 0.0) << label << ": intact bond acts";
  pr.increment(m.vi, m.vj, m.wi, m.wj);
  ASSERT_EQ(b.state(0), mode) << label << ": not broken (or wrong mode) at the crossing";
  EXPECT_EQ(b.intact(), 0);
  EXPECT_EQ(b.broken(mode), 1);
  EXPECT_EQ(b.broken(mode == BreakMode::Tension ? BreakMode::Shear : BreakMode::Tension), 0);
  ASSERT_EQ(b.breaks().size(), 1u);
  const dem::BondBreak& e = b.breaks()[0];
  EXPECT_EQ(e.i, 17);
  EXPECT_EQ(e.j, 42);
  EXPECT_EQ(e.mode, mode);
  EXPECT_EQ(e.step, kBefore + 1);
  EXPECT_DOUBLE_EQ(e.time, (kBefore + 1) * pr.dt);
  EXPECT_DOUBLE_EQ(e.top_z, kTopZ);
  // the angle of the axis when it broke; nominal where the motion does not turn the axis
  EXPECT_NEAR(e.angle_deg, angle_to_vertical(pr.n()), 1e-9) << label;
  if (!std::isnan(angle_deg)) {
    EXPECT_NEAR(e.angle_deg, angle_deg, 1e-6) << label;
  }
  const Real logged = (mode == BreakMode::Tension ? e.sigma : e.tau) / strength;
  EXPECT_NEAR(logged, (kBefore + 1) / kSplit, 1e-5) << label;
  std::printf("[bond break %s] stress/strength %.6f one increment before, %.6f at the break "
              "(increment 1/%.1f of the threshold), angle %.4f deg\n",
              label, before, logged, kSplit, e.angle_deg);
  // the break step itself adds nothing, and nothing ever again, pushed back or not
  for (long k = 0; k < 3 * kBefore; ++k) {
    EXPECT_EQ(pr.p.f[0].squaredNorm() + pr.p.f[1].squaredNorm(), 0.0) << label;
    EXPECT_EQ(pr.p.t[0].squaredNorm() + pr.p.t[1].squaredNorm(), 0.0) << label;
    if (::testing::Test::HasFailure()) return;
    pr.increment(-m.vi, -m.vj, -m.wi, -m.wj);
  }
  EXPECT_EQ(b.state(0), mode);
  EXPECT_EQ(b.fn(0), 0.0);
  EXPECT_EQ(b.fs(0).norm() + b.mb(0).norm() + std::abs(b.mt(0)), 0.0);
  EXPECT_EQ(b.energy(), 0.0);
  EXPECT_EQ(b.breaks().size(), 1u);
  EXPECT_EQ(b.records(pr.p).size(), 0u);
}

TEST(BondBreakage, TensionBreaksAtSigmaLOverYbWithItsAngleToVertical) {
  const Vec3 n(std::sin(kPi / 6), 0, std::cos(kPi / 6));  // 30 deg from the vertical
  Pair pr(make_spec(kPsi, kSigma), n);
  const Real u_star = kSigma * kL0 / kYb;  // 1.5e-4 m
  Motion m;
  m.vj = n * (u_star / kSplit / pr.dt);
  break_at_threshold(pr, m, BreakMode::Tension, kSigma, 30.0, "tension");
}

TEST(BondBreakage, ShearBreaksAtSigmaOverKt) {
  // A weaker bond (sigma_b/Y_b = 7.5e-4) keeps the shear displacement at threshold small
  // (u*/L = 1.9e-3): a translation of i turns the bond axis by u/L, and at the paper's
  // strength (u*/L = 0.19) the small-displacement threshold u* = sigma_b/k_t would not hold.
  const Real strength = 0.01 * kSigma;
  Pair pr(make_spec(kPsi, strength), kN0);
  const Real u_star = strength / pr.kt();
  Motion m;
  m.vi = kT0 * (u_star / kSplit / pr.dt);
  // i's translation turns the axis (48.19 deg at the start): its angle at the break is checked
  break_at_threshold(pr, m, BreakMode::Shear, strength, std::nan(""), "shear");
}

TEST(BondBreakage, BendingBreaksInTensionAtSigmaLOverYbRb) {
  const Vec3 n = Vec3::UnitX();  // horizontal bond: 90 deg
  Pair pr(make_spec(kPsi, kSigma), n);
  const Real theta_star = kSigma * kL0 / (kYb * kRb);  // relative rotation, 0.22 rad
  Motion m;
  m.wi = Vec3::UnitY() * (0.5 * theta_star / kSplit / pr.dt);
  m.wj = -m.wi;
  break_at_threshold(pr, m, BreakMode::Tension, kSigma, 90.0, "bending");
}

TEST(BondBreakage, TwistBreaksInShearAtSigmaOverKtRb) {
  const Vec3 n = -Vec3::UnitZ();  // vertical bond: 0 deg
  Pair pr(make_spec(kPsi, kSigma), n);
  const Real theta_star = kSigma / (pr.kt() * kRb);  // relative rotation, 0.55 rad
  Motion m;
  m.wi = n * (0.5 * theta_star / kSplit / pr.dt);
  m.wj = -m.wi;
  break_at_threshold(pr, m, BreakMode::Shear, kSigma, 0.0, "twist");
}

// =====================================================================================
// 3. Objectivity
// =====================================================================================
// A bond loaded in all four modes is turned rigidly by 30 deg in 3000 steps about the pair's
// centre c: the positions are turned exactly (a rotation matrix per step, so the bond length
// stays put), both spheres spin at W, and each moves at v = (x_new - x_old)/dt, which is
// W x (x - c) at mid-step up to (W dt)^2/24: the relation between positions and velocities
// that the Engine's step has (x += v dt, then the forces with that v). Nothing deforms the
// bond, so fn, |fs|, mt, |mb| and the energy must stay constant (tolerance 1e-6: a centred
// update keeps them to rounding, while increments taken along the end-of-step axis add a
// spurious stretch L (1 - cos W dt) per step, 4.6e-3 of the preload's fn over this turn), and
// fs, mb must stay in the bond's plane and turn with it.

/// A pair loaded by 500 increments of stretch, shear, bending and twist at once, well below
/// the paper's strength (sigma ~ 3.4 MPa, tau ~ 1.3 MPa).
Pair loaded_pair() {
  Pair pr(make_spec(kPsi, kSigma), kN0);
  const long n = 500;
  const Real s = 1.0 / (n * pr.dt);
  const Vec3 vi = kT0 * (2e-5 * s), vj = kN0 * (2e-5 * s);
  const Vec3 w = kE0 * (0.01 * s) + kN0 * (0.01 * s);
  for (long k = 0; k < n; ++k) pr.increment(vi, vj, w, -w);
  return pr;
}

struct Invariants {
  Real fn, fs, mt, mb, e;
};
Invariants invariants(const dem::BondSet& b) {
  return {b.fn(0), b.fs(0).norm(), b.mt(0), b.mb(0).norm(), b.energy()};
}

struct TurnResult {
  Real dfn = 0, dfs = 0, dmt = 0, dmb = 0, de = 0;  // max relative changes
  Real off_plane = 0;                               // max |fs.n|/|fs|, |mb.n|/|mb|
  Real fs_dir = 0, mb_dir = 0;                      // |fs - R fs0|/|fs0| at the end, same mb
};

TurnResult turn_rigidly(Pair& pr, const Vec3& axis, Real angle, long steps) {
  const dem::BondSet& b = pr.bonds;
  const Invariants i0 = invariants(b);
  const Vec3 fs0 = b.fs(0), mb0 = b.mb(0);
  const Real dphi = angle / steps;
  const Vec3 W = axis * (dphi / pr.dt);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(dphi, axis).toRotationMatrix();
  TurnResult out;
  for (long k = 0; k < steps; ++k) {
    const Vec3 c = 0.5 * (pr.p.x[0] + pr.p.x[1]);
    for (int q = 0; q < 2; ++q) {
      const Vec3 x = c + R * (pr.p.x[q] - c);
      pr.p.v[q] = (x - pr.p.x[q]) / pr.dt;  // the chord: x moves by v dt, as in the Engine
      pr.p.w[q] = W;
      pr.p.x[q] = x;
    }
    pr.apply();
    const Invariants i = invariants(b);
    out.dfn = std::max(out.dfn, rel(i.fn, i0.fn));
    out.dfs = std::max(out.dfs, rel(i.fs, i0.fs));
    out.dmt = std::max(out.dmt, rel(i.mt, i0.mt));
    out.dmb = std::max(out.dmb, rel(i.mb, i0.mb));
    out.de = std::max(out.de, rel(i.e, i0.e));
    const Vec3 n = pr.n();
    out.off_plane = std::max({out.off_plane, std::abs(b.fs(0).dot(n)) / i.fs,
                              std::abs(b.mb(0).dot(n)) / i.mb});
  }
  const Eigen::Matrix3d Rt = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  out.fs_dir = rel(b.fs(0), Vec3(Rt * fs0));
  out.mb_dir = rel(b.mb(0), Vec3(Rt * mb0));
  return out;
}

void expect_objective(const TurnResult& r, Real dir_tol, const char* label) {
  std::printf("[bond objectivity %s] max rel change fn %.2e |fs| %.2e mt %.2e |mb| %.2e "
              "energy %.2e; off-plane %.2e; |fs - R fs0| %.2e, |mb - R mb0| %.2e\n",
              label, r.dfn, r.dfs, r.dmt, r.dmb, r.de, r.off_plane, r.fs_dir, r.mb_dir);
  EXPECT_LT(r.dfn, 1e-6) << label;
  EXPECT_LT(r.dfs, 1e-6) << label;
  EXPECT_LT(r.dmt, 1e-6) << label;
  EXPECT_LT(r.dmb, 1e-6) << label;
  EXPECT_LT(r.de, 1e-6) << label;
  EXPECT_LT(r.off_plane, 1e-9) << label;
  EXPECT_LT(r.fs_dir, dir_tol) << label;
  EXPECT_LT(r.mb_dir, dir_tol) << label;
}

TEST(BondObjectivity, RigidTurnAboutAnAxisAcrossTheBondKeepsItsLoads) {
  Pair pr = loaded_pair();
  ASSERT_EQ(pr.bonds.state(0), BreakMode::Intact);
  const Invariants i0 = invariants(pr.bonds);
  ASSERT_GT(std::abs(i0.fn), 0.0);
  ASSERT_GT(i0.fs * i0.mb * std::abs(i0.mt), 0.0);
  const Vec3 n = pr.n();
  // an axis across the bond with components along both fs and mb
  Vec3 a = kT0 + 2 * kE0;
  a = (a - a.dot(n) * n).normalized();
  const TurnResult r = turn_rigidly(pr, a, kPi / 6, 3000);
  // Direction: projecting and rescaling turns the stored vector with n up to a relative
  // O(dphi^2) per step, a drift ~ angle dphi/2 = 5e-5 over the turn; 1e-3 catches a
  // vector left behind (|fs - R fs0| ~ 0.5 at 30 deg).
  expect_objective(r, 1e-3, "across");
}

TEST(BondObjectivity, RigidSpinAboutTheBondAxisKeepsItsLoads) {
  Pair pr = loaded_pair();
  const TurnResult r = turn_rigidly(pr, pr.n(), kPi / 6, 3000);
  // n does not turn; fs and mb are spun about n by exact rotations: rounding only
  expect_objective(r, 1e-9, "about n");
}

// =====================================================================================
// Engine rigs: spheres of radius kR, no walls, no gravity unless set, Hertz contacts
// that never act (the gaps stay open), bonds between the pairs within the gap tolerance.
// =====================================================================================

constexpr Real kGap = 1e-3 * kR;  // [m], far above the oscillation amplitudes (~1e-7 m)
constexpr Real kSkin = 0.1 * kR;  // neighbour skin [m]

struct Rig {
  dem::System sys;
  std::unique_ptr<dem::EngineBase> eng;
  const dem::BondSet& bonds() const { return *eng->bonds(); }
};

std::unique_ptr<Rig> make_rig(const std::vector<Vec3>& x, dem::BondSpec spec) {
  auto rig = std::make_unique<Rig>();
  dem::System& s = rig->sys;
  s.particle = kMat;
  s.p.resize(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    s.p.id[k] = std::int64_t(k);
    s.p.r[k] = kR;
    s.p.x[k] = x[k];
  }
  s.p.set_mass(kMat.density, 1.0);
  for (bool& a : s.walls.active) a = false;
  const dem::InteractionSpec pp = dem::mix(kMat, kMat, 0.3, 1.0);
  dem::InteractionSpec pw = dem::mix_rigid(kMat, 0.3, 1.0);
  pw.wall = true;
  // Hertz, no tangential law: no contact torque, so rotation is integrated for the bonds only
  rig->eng = dem::make_engine({"hertz", "off", "off", "off"}, pp, pw, kSkin, 0.0);
  // the order of a run: forces primed at the start (at rest), bonds made later
  rig->eng->prime(s, 1e-7);
  spec.gap_tolerance = 2 * kGap;
  rig->eng->create_bonds(s, spec);
  return rig;
}

Index find(const dem::Particles& p, std::int64_t id) {
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.id[k] == id) return Index(k);
  ADD_FAILURE() << "no particle id " << id;
  return 0;
}

/// Kinetic energy (translation + rotation, from the inertia the dynamics uses) plus bond
/// energy, and the same less (dt^2/8) sum(|f|^2/m + |t|^2/I): velocity Verlet conserves the
/// latter exactly for linear springs (per mode: v^2/2 + w^2 x^2 (1 - w^2 dt^2/4)/2), while the
/// former swings by up to (w dt)^2/4 of the energy of each mode within a period.
/// `spin`: kinetic energy of the pair's common spin about its axis, (I_i + I_j) W_n^2 / 2.
struct Energy {
  Real raw = 0, shadow = 0, spin = 0;
};
Energy energy(const dem::System& s, const dem::BondSet& b, Real dt) {
  Real ke = 0, corr = 0;
  const dem::Particles& p = s.p;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.inv_m[i] > 0) ke += 0.5 * p.v[i].squaredNorm() / p.inv_m[i];
    if (p.inv_I[i] > 0) ke += 0.5 * p.w[i].squaredNorm() / p.inv_I[i];
    corr += p.f[i].squaredNorm() * p.inv_m[i] + p.t[i].squaredNorm() * p.inv_I[i];
  }
  const Real e = ke + b.energy();
  const Vec3 n = (p.x[1] - p.x[0]).normalized();
  const Real I0 = 1 / p.inv_I[0], I1 = 1 / p.inv_I[1];
  const Real wn = (I0 * p.w[0] + I1 * p.w[1]).dot(n) / (I0 + I1);
  return {e, e - dt * dt / 8 * corr, 0.5 * (I0 + I1) * wn * wn};
}

/// A free bonded pair on an oblique axis: spheres 0 and 1 at a gap kGap.
std::unique_ptr<Rig> bonded_pair(Real psi) {
  return make_rig({Vec3::Zero(), (2 * kR + kGap) * kN0}, make_spec(psi, 1e15));
}

/// Set moving once the bond is made: relative normal, tangential and spin motion, a mean
/// spin of 2.8 rad/s about the axis and a net angular momentum that turns the whole pair.
std::unique_ptr<Rig> moving_pair(Real psi) {
  auto rig = bonded_pair(psi);
  dem::System& s = rig->sys;
  const Index i = find(s.p, 0), j = find(s.p, 1);
  s.p.v[i] = 0.02 * kN0 + 0.015 * kT0 - 0.01 * kE0;
  s.p.v[j] = -s.p.v[i];
  s.p.w[i] = Vec3(3, -5, 8);
  s.p.w[j] = Vec3(-2, 4, 1);
  return rig;
}

/// Relative motion only (equal and opposite v and w): every bond mode vibrates, no mean spin
/// about the axis; the shear motion's angular momentum turns the pair slowly (~5 rad/s).
std::unique_ptr<Rig> vibrating_pair(Real psi) {
  auto rig = bonded_pair(psi);
  dem::System& s = rig->sys;
  const Index i = find(s.p, 0), j = find(s.p, 1);
  s.p.v[i] = 0.02 * kN0 + 0.015 * kT0;
  s.p.v[j] = -s.p.v[i];
  s.p.w[i] = 5 * kE0 + 5 * kN0;
  s.p.w[j] = -s.p.w[i];
  return rig;
}

Real gap_of_pair(const dem::System& s) { return (s.p.x[1] - s.p.x[0]).norm() - 2 * kR; }

struct RunStats {
  Real e0 = 0, raw_min = 1e300, raw_max = 0, shadow_dev = 0;  // shadow_dev: max |E~/E0 - 1|
  Real raw_max_first = 0, raw_max_last = 0;                    // first and last fifth
  Real gap_min = 1e300;
  Real spin_dev = 0;  // max relative change of the spin energy about the axis
  long steps_done = 0;
  bool unstable = false;  // InstabilityError, or energy beyond 1e6 E0
};

/// Steps the pair; with `less_spin` every energy is taken less the spin energy about the
/// axis (the energy of the vibrations, when the axis does not turn and that spin is kept).
RunStats run_pair(Rig& rig, Real dt, long steps, bool less_spin = false) {
  dem::System& s = rig.sys;
  RunStats r;
  const Energy e0 = energy(s, rig.bonds(), dt);
  const Real spin0 = e0.spin, cut = less_spin ? spin0 : 0;
  r.e0 = e0.raw - cut;
  try {
    for (long k = 0; k < steps; ++k) {
      rig.eng->step(s, dt);
      Energy e = energy(s, rig.bonds(), dt);
      ++r.steps_done;
      if (spin0 > 0) r.spin_dev = std::max(r.spin_dev, std::abs(e.spin / spin0 - 1));
      if (less_spin) {
        e.raw -= e.spin;
        e.shadow -= e.spin;
      }
      if (!(e.raw < 1e6 * r.e0)) {
        r.unstable = true;
        break;
      }
      r.raw_min = std::min(r.raw_min, e.raw);
      r.raw_max = std::max(r.raw_max, e.raw);
      r.shadow_dev = std::max(r.shadow_dev, std::abs(e.shadow / r.e0 - 1));
      if (k < steps / 5) r.raw_max_first = std::max(r.raw_max_first, e.raw);
      if (k >= steps - steps / 5) r.raw_max_last = std::max(r.raw_max_last, e.raw);
      r.gap_min = std::min(r.gap_min, gap_of_pair(s));
    }
  } catch (const dem::InstabilityError&) {
    r.unstable = true;
  }
  return r;
}

// =====================================================================================
// 4. Energy of a free bonded pair
// =====================================================================================
// dt = 0.2 of the bond step: w dt = 0.2 in the stiffest (shear) mode. 50000 steps are ~560
// periods of the slowest (bending) mode and ~1600 of the shear mode, while the pair turns by
// 0.5 rad. The modified energy E~ must stay within 1e-3 of E0. The plain KE + bond energy
// cannot be held to 1e-3 at this step: it is E~ plus a positive swing of up to
// 1/(1 - (w dt)^2/4) - 1 = 1.01 % of the energy of the shear mode; it must stay inside that
// band and its envelope must not grow from the first fifth of the run to the last.

TEST(BondEnergy, FreeBondedPairConservesEnergyOverManyPeriods) {
  SingleThread one;
  Stopwatch sw;
  auto rig = moving_pair(1.5);
  dem::System& s = rig->sys;
  ASSERT_EQ(rig->bonds().size(), 1u);
  const dem::BondStep cs = rig->bonds().critical_step(s.p);
  ASSERT_EQ(cs.mode, "shear");
  const Real dt = 0.2 * cs.dt;
  const long steps = 50000;
  const Vec3 n_start = (s.p.x[find(s.p, 1)] - s.p.x[find(s.p, 0)]).normalized();
  const RunStats r = run_pair(*rig, dt, steps);
  const Vec3 n_end = (s.p.x[find(s.p, 1)] - s.p.x[find(s.p, 0)]).normalized();
  const dem::Observables o = rig->eng->observe(s);
  const Energy e_end = energy(s, rig->bonds(), dt);
  const Real swing = 1 / (1 - 0.04 / 4) - 1;
  std::printf("[bond energy] dt = %.4g s (0.2 of %s step), %ld steps, pair turned %.3f rad, "
              "list builds %ld: |E~/E0 - 1| <= %.2e; KE+U in [%.6f, %.6f] E0 (swing bound "
              "%.4f); envelope first/last fifth %.8f / %.8f; min gap %.3g m; %.2f s\n",
              dt, cs.mode.c_str(), r.steps_done, std::acos(std::min(1.0, n_start.dot(n_end))),
              rig->eng->list_builds(), r.shadow_dev, r.raw_min / r.e0, r.raw_max / r.e0,
              1 + swing, r.raw_max_first / r.e0, r.raw_max_last / r.e0, r.gap_min, sw.s());
  ASSERT_FALSE(r.unstable);
  ASSERT_EQ(r.steps_done, steps);
  ASSERT_GT(r.gap_min, 0.0) << "contacts acted";
  EXPECT_EQ(rig->bonds().intact(), 1);
  EXPECT_LT(r.shadow_dev, 1e-3);
  EXPECT_GT(r.raw_min, (1 - 1e-3) * r.e0);
  EXPECT_LT(r.raw_max, (1 + swing + 1e-3) * r.e0);
  EXPECT_LT(r.raw_max_last, (1 + 1e-4) * r.raw_max_first) << "energy envelope grows";
  // the Engine's own observables: same kinetic energy (rotation included) and bond energy
  EXPECT_NEAR(o.kinetic_energy + o.bond_energy, e_end.raw, 1e-12 * r.e0);
  EXPECT_EQ(o.n_contacts, 0);
}

// A pair spinning about its own axis at W = 200 rad/s, with normal, bending and twist
// vibrations on top (equal and opposite across the pair): the axis does not turn and no
// torque acts about it, so the common spin and its energy are kept exactly (checked). In
// continuous time carrying M_b and F_s round with the spin does no work. Nothing here is
// nonlinear (the axis stays put), so the modified energy E~ is an invariant of the scheme up
// to rounding: the energy of the vibrations (E~ less the spin energy) must stay within 1e-6
// over 60000 steps at 0.2 of the bond step (9.4 rad of spin, ~140 bending periods). A carry
// that is not centred in the step (the stored moment turned by the whole step's spin, then
// the increment added unturned) pumps energy in: the amplitude of a mode grows by
// (omega dt)^2/2 sin(W dt/2)/sin(omega dt) per step, an e-fold every ~4/(omega dt) rad of
// spin (57 rad for the bending mode here: +5 % of its energy over the run).
TEST(BondEnergy, PairSpinningAboutItsAxisKeepsItsVibrationEnergy) {
  SingleThread one;
  Stopwatch sw;
  auto rig = bonded_pair(1.5);
  dem::System& s = rig->sys;
  const Index i = find(s.p, 0), j = find(s.p, 1);
  const Vec3 n = kN0;
  const Real W = 200;
  s.p.v[i] = 0.005 * n;  // normal, bending and twist energies ~2.5 : 1 : 1
  s.p.v[j] = -s.p.v[i];
  s.p.w[i] = (W + 5) * n + 5 * kE0;
  s.p.w[j] = (W - 5) * n - 5 * kE0;
  const dem::BondStep cs = rig->bonds().critical_step(s.p);
  const Real dt = 0.2 * cs.dt;
  const long steps = 60000;
  const RunStats r = run_pair(*rig, dt, steps, /*less_spin=*/true);
  const Vec3 n_end = (s.p.x[find(s.p, 1)] - s.p.x[find(s.p, 0)]).normalized();
  std::printf("[bond energy spin] W = %.0f rad/s about the axis, %.3f rad in %ld steps: "
              "vibration |E~/E0 - 1| <= %.2e; KE+U in [%.6f, %.6f] E0; spin energy kept to "
              "%.1e; axis turned %.1e rad; %.2f s\n",
              W, W * dt * r.steps_done, r.steps_done, r.shadow_dev, r.raw_min / r.e0,
              r.raw_max / r.e0, r.spin_dev, std::acos(std::min(1.0, n.dot(n_end))), sw.s());
  ASSERT_FALSE(r.unstable);
  ASSERT_GT(r.gap_min, 0.0) << "contacts acted";
  EXPECT_LT(r.spin_dev, 1e-9);
  EXPECT_LT(r.shadow_dev, 1e-6);
}

// =====================================================================================
// 5. Cantilever
// =====================================================================================
// N bonds along x (N + 1 spheres, gap kGap: contacts never act), sphere 0 clamped by
// inv_m = inv_I = 0, gravity -z. The weights (physical masses p.m) are the load: the tip
// sphere carries P, each sphere between carries w = 0.01 P. The inertia (inv_m, inv_I)
// is that of a glass sphere for every free sphere: a static equilibrium does not depend on
// it, and equal inertia keeps the stiffest and the slowest modes ~10^3 apart.
//
// Exact result of the discrete chain (small rotations): a load Q at sphere k (at x = k L_b)
// bends bonds 1..k; bond m carries the moment Q (k - m + 1/2) L_b at its centre (relative
// rotation M/(k_n I)) and the shear force Q (slip Q/(k_t A)); beyond k the chain stays
// straight and turns with sphere k. Summing the centre-to-centre steps
//   delta_k = Q [ L_b^3 (k^3/3 - k/12 + k^2 (N - k)/2) / (Y_b I) + k / (k_t A) ],
// with k_n = Y_b/L_b. For k = N: Q L_b^3 (N^3/3 - N/12)/(Y_b I) + N Q/(k_t A).
// Euler-Bernoulli beam of length L = N L_b: delta_k = Q a^2 (3 L - a)/(6 Y_b I), a = k L_b.
// The chain differs from the beam by -k/12 L_b^3/(Y_b I) per load and by the shear slip:
// -1/(4N^2) and 3 psi R_b^2/(4 N^2 L_b^2) relative for the tip load, 0.17 % and 0.15 % here.

TEST(BondCantilever, TipDeflectionMatchesTheChainAndTheBeam) {
  SingleThread one;
  Stopwatch sw;
  const long N = 12;
  const Real psi = kPsi;
  std::vector<Vec3> x;
  for (long k = 0; k <= N; ++k) x.push_back(Vec3(k * (2 * kR + kGap), 0, 0));
  auto rig = make_rig(x, make_spec(psi, 1e15));
  dem::System& s = rig->sys;
  const dem::BondSet& b = rig->bonds();
  ASSERT_EQ(b.size(), std::size_t(N));
  const Real Lb = b.length0(0), Rb = b.radius(0);
  ASSERT_NEAR(Lb, 2 * kR + kGap, 1e-15);
  ASSERT_NEAR(Rb, kRb, 1e-15);
  const Real A = area(Rb), I = inertia(Rb), kt = kYb / Lb / psi, L = N * Lb;
  const Real g = 9.81;
  // tip load: deflection/L = 1e-3 (small rotations: nonlinear terms ~1e-6)
  const Real P = 1e-3 * 3 * kYb * I / (L * L);
  const Real m_glass = kMat.density * 4.0 / 3.0 * kPi * kR * kR * kR;
  for (std::size_t q = 0; q < s.p.size(); ++q) {
    const long k = long(s.p.id[q]);
    s.p.m[q] = (k == N ? 1.0 : 0.01) * P / g;
    s.p.inv_m[q] = k == 0 ? 0.0 : 1.0 / m_glass;
    s.p.inv_I[q] = k == 0 ? 0.0 : 1.0 / (0.4 * m_glass * kR * kR);
  }
  rig->eng->masses_changed(s);
  s.gravity = Vec3(0, 0, -g);
  s.local_damping = 0.7;
  const dem::BondStep cs = b.critical_step(s.p);
  const Real dt = 0.5 * cs.dt;
  rig->eng->prime(s, dt);  // forces with the weights, at rest: the bonds do not change

  Real chain = 0, beam = 0;
  for (long k = 1; k <= N; ++k) {
    const Real Q = (k == N ? 1.0 : 0.01) * P, kk = Real(k);
    chain += Q * (Lb * Lb * Lb * (kk * kk * kk / 3 - kk / 12 + kk * kk * (N - kk) / 2) / (kYb * I) +
                  kk / (kt * A));
    const Real a = k * Lb;
    beam += Q * a * a * (3 * L - a) / (6 * kYb * I);
  }
  // static equilibrium: residual force and moment on every free sphere below 1e-8 P (P Lb)
  long steps = 0;
  Real res_f = 0, res_t = 0;
  const long max_steps = 2000000;
  for (; steps < max_steps;) {
    for (int k = 0; k < 1000; ++k, ++steps) rig->eng->step(s, dt);
    res_f = res_t = 0;
    for (std::size_t q = 0; q < s.p.size(); ++q) {
      if (s.p.inv_m[q] == 0) continue;
      res_f = std::max(res_f, s.p.f[q].norm() / P);
      res_t = std::max(res_t, s.p.t[q].norm() / (P * Lb));
    }
    if (res_f < 1e-8 && res_t < 1e-8) break;
  }
  const Index tip = find(s.p, N);
  const Real delta = -(s.p.x[tip].z() - 0.0);
  const dem::Observables o = rig->eng->observe(s);
  std::printf("[bond cantilever] N = %ld, psi = %.2g, dt = %.3g s (0.5 of %s step), %ld steps, "
              "residual |f|/P %.1e, |t|/(P Lb) %.1e; tip deflection %.9e m (%.2e of L); "
              "chain %.9e (rel %.2e), beam %.9e (rel %.2e), tip load alone P L^3/3EI = %.6e; "
              "%.2f s\n",
              N, psi, dt, cs.mode.c_str(), steps, res_f, res_t, delta, delta / L, chain,
              rel(delta, chain), beam, rel(delta, beam), P * L * L * L / (3 * kYb * I), sw.s());
  ASSERT_LT(res_f, 1e-8) << "no static equilibrium in " << steps << " steps";
  ASSERT_LT(res_t, 1e-8);
  EXPECT_EQ(o.n_contacts, 0);
  EXPECT_EQ(b.intact(), N);
  // Discrete chain: the residual force 1e-8 P leaves ~1e-8 of the deflection; rotations of
  // 1.5e-3 rad make second-order terms ~1e-6. Tolerance 1e-5: leaving out the sphere weights
  // (4 % here), the shear slip (0.15 %) or the -N/12 term (0.17 %) fails it.
  EXPECT_LT(rel(delta, chain), 1e-5);
  // Euler-Bernoulli beam: the chain's two departures above are 0.17 % and 0.15 %; 0.5 %
  // covers both whatever their signs, while I = pi R_b^4/2 (a factor 2), k_t in place of
  // k_n in bending (2.5) or a bond length of R_b in k_n would be far off.
  EXPECT_LT(rel(delta, beam), 5e-3);
  // statics: the bond at the clamp carries the moment of every weight about its centre
  const Real m_clamp_ref = P * (N - 0.5) * Lb + 0.01 * P * [&] {
    Real sum = 0;
    for (long k = 1; k < N; ++k) sum += (k - 0.5) * Lb;
    return sum;
  }();
  Real m_clamp = 0;
  for (std::size_t k = 0; k < b.size(); ++k)
    m_clamp = std::max(m_clamp, b.mb(k).norm());
  std::printf("[bond cantilever] bending moment at the clamp %.9e N m, statics %.9e (rel %.1e)\n",
              m_clamp, m_clamp_ref, rel(m_clamp, m_clamp_ref));
  EXPECT_LT(rel(m_clamp, m_clamp_ref), 1e-4);
}

// =====================================================================================
// 6. Critical step
// =====================================================================================
// Each mode of a bonded pair is one degree of freedom: axial k_n A over 1/m_i + 1/m_j;
// shear k_t A over 1/m_i + 1/m_j + (L/2)^2 (1/I_i + 1/I_j) (relative translation and the
// lever of both spins, which the shear force turns the same way); bending k_n I and twist
// k_t J over 1/I_i + 1/I_j. The step is sqrt(1/(k/m)) = 1/omega of the stiffest. Four
// set-ups make each mode the stiffest in turn (unequal spheres, so that i and j matter).

struct Analytic {
  Real dt[4];
  int best;
};
Analytic analytic_step(const dem::Particles& p, Real psi, Real rb, Real len) {
  const Real kn = kYb / len, kt = kn / psi;
  const Real im = p.inv_m[0] + p.inv_m[1], ii = p.inv_I[0] + p.inv_I[1];
  const Real w2[4] = {kn * area(rb) * im, kt * area(rb) * (im + 0.25 * len * len * ii),
                      kn * inertia(rb) * ii, kt * polar(rb) * ii};
  Analytic a{};
  a.best = 0;
  for (int m = 0; m < 4; ++m) {
    a.dt[m] = 1 / std::sqrt(w2[m]);
    if (a.dt[m] < a.dt[a.best]) a.best = m;
  }
  return a;
}

TEST(BondCriticalStep, MatchesTheStiffestModeOfAPair) {
  const char* names[4] = {"axial", "shear", "bending", "twisting"};
  struct Case {
    Real psi, inv_I_factor, rb_over_len;
    int expect;
  };
  // default spheres: shear; psi = 20: axial; light rotation + psi = 50: bending;
  // light rotation + a thick bond (R_b = L, a formula check) + psi = 1: twisting
  const Case cases[4] = {{1.0, 1.0, 0.0, 1}, {20.0, 1.0, 0.0, 0}, {50.0, 1e3, 0.0, 2},
                         {1.0, 1e3, 1.0, 3}};
  for (const Case& c : cases) {
    dem::Particles p;
    p.resize(2);
    p.id = {3, 8};
    p.r = {kR, 0.6 * kR};
    p.x[0] = Vec3(0, 0, 0);
    p.x[1] = (1.6 * kR) * kN0;
    p.set_mass(kMat.density, 1.0);
    for (Real& v : p.inv_I) v *= c.inv_I_factor;
    const Real len = 1.6 * kR;
    const Real rb = c.rb_over_len > 0 ? c.rb_over_len * len : 0.68 * 0.6 * kR;
    dem::BondSet b(make_spec(c.psi, kSigma));
    EXPECT_EQ(b.critical_step(p).dt, 0.0);  // no bond: no limit
    b.add(p, 0, 1, rb);
    const Analytic a = analytic_step(p, c.psi, rb, len);
    ASSERT_EQ(a.best, c.expect) << "set-up does not make " << names[c.expect] << " stiffest";
    const dem::BondStep cs = b.critical_step(p);
    std::printf("[bond step] psi %.3g, inv_I x%.0e: %s %.6e s (analytic %s %.6e s, rel %.1e); "
                "modes %.3e %.3e %.3e %.3e s\n",
                c.psi, c.inv_I_factor, cs.mode.c_str(), cs.dt, names[a.best], a.dt[a.best],
                rel(cs.dt, a.dt[a.best]), a.dt[0], a.dt[1], a.dt[2], a.dt[3]);
    EXPECT_EQ(cs.mode, names[c.expect]);
    EXPECT_LT(rel(cs.dt, a.dt[a.best]), 1e-12);
  }
}

// Velocity Verlet is stable for omega dt < 2, i.e. dt < 2 x the bond step when that is
// 1/omega of the stiffest mode. A pair vibrating in every mode, with no mean spin about its
// axis (psi = 1: shear is the stiffest, sqrt(7/2) above the axial mode), runs 20000 steps
// bounded at 0.9 and 1.9 of the step (the swing of KE + U is at most 1/(1 - (omega dt)^2/4):
// 1.25 and 10.3) and blows up within a few steps at 2.1 (growth 1.9 per step) and 2.5 (4 per
// step). So the step limit is the real one to within 5 %: a limit 6 % too large (e.g. the
// shear mode without the spin lever: sqrt(7/2) too large) makes the 1.9 run blow up, one 6 %
// too small lets the 2.1 run live.
TEST(BondCriticalStep, VerletIsStableBelowTwiceTheBondStepAndBlowsUpAbove) {
  SingleThread one;
  Stopwatch sw;
  const Real factors[4] = {0.9, 1.9, 2.1, 2.5};
  for (Real f : factors) {
    auto rig = vibrating_pair(1.0);
    const dem::BondStep cs = rig->bonds().critical_step(rig->sys.p);
    ASSERT_EQ(cs.mode, "shear");
    const Real dt = f * cs.dt;
    const RunStats r = run_pair(*rig, dt, 20000);
    const Real swing = 1 / (1 - f * f / 4);
    std::printf("[bond stability] dt = %.2f x %.4g s: %s after %ld steps, KE+U max %.4g E0 "
                "(swing bound %.3g), envelope first/last fifth %.6f / %.6f, |E~/E0-1| %.2e\n",
                f, cs.dt, r.unstable ? "UNSTABLE" : "bounded", r.steps_done, r.raw_max / r.e0,
                f < 2 ? swing : 0.0, r.raw_max_first / r.e0, r.raw_max_last / r.e0, r.shadow_dev);
    if (f < 2) {
      EXPECT_FALSE(r.unstable) << f;
      EXPECT_EQ(r.steps_done, 20000) << f;
      EXPECT_GT(r.gap_min, 0.0) << f;
      EXPECT_LT(r.raw_max, (swing + 1e-2) * r.e0) << f;
      EXPECT_LT(r.raw_max_last, (1 + 1e-3) * r.raw_max_first) << f << ": envelope grows";
    } else {
      EXPECT_TRUE(r.unstable) << f;
      EXPECT_LT(r.steps_done, 1000) << f;
    }
  }
  std::printf("[bond stability] %.2f s\n", sw.s());
}

}  // namespace
