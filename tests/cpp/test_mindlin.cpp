// Mindlin-Deresiewicz tangential law, on the kernels with a prescribed geometry:
// the normal overlap is fixed by the positions, the tangential displacement is
// imposed as g.vt * dt per call (PHYSICS.md "Tangential contact"; physics-notes.md
// section 2). Both forms are covered: TangentialMindlinPaper (force from the stored
// displacement xi) and TangentialMindlinIncremental (dF = -8 G* a dxi, capped).
//
// Independent reference values (not read from the solver):
//   identical materials: E* = Y/(2(1-nu^2)), G* = E*(1-nu)/(4-2nu)
//   Hertz: a = sqrt(R* delta), F_n = 4/3 E* a delta
//   xi_max = 3 mu F_n/(16 G* a) = mu (2-nu)/(2(1-nu)) delta   (Hertzian F_n, identical materials)
//   initial tangential stiffness 8 G* a
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "contact/contact_law.hpp"
#include "contact/interaction_spec.hpp"

namespace {

using dem::ContactGeometry;
using dem::Real;
using dem::Vec3;

const dem::Material kMat{2700, 7.0e10, 0.30};
constexpr Real kR = 1e-3;       // both radii [m]
constexpr Real kDelta = 1e-6;   // reference overlap [m]
constexpr Real kMu = 0.3;
constexpr Real kDt = 1e-7;      // any positive step: only vt*dt enters

Real e_star_ref() { return kMat.youngs / (2 * (1 - kMat.poisson * kMat.poisson)); }
Real g_star_ref() { return e_star_ref() * (1 - kMat.poisson) / (4 - 2 * kMat.poisson); }
Real a_ref(Real delta) { return std::sqrt(kR / 2 * delta); }
Real fn_ref(Real delta) { return 4.0 / 3.0 * e_star_ref() * a_ref(delta) * delta; }
Real xi_max_ref(Real delta) {
  return kMu * (2 - kMat.poisson) / (2 * (1 - kMat.poisson)) * delta;
}

dem::InteractionSpec spec() { return dem::mix(kMat, kMat, kMu, 1.0); }

/// Pair i at the origin, j along n with overlap delta; the tangential part of dxi
/// is the imposed displacement increment over one step kDt.
ContactGeometry geom(const Vec3& n, Real delta, const Vec3& dxi) {
  const Vec3 xj = n.normalized() * (2 * kR - delta);
  return dem::sphere_sphere(Vec3::Zero(), xj, kR, kR, dxi / kDt, Vec3::Zero(), Vec3::Zero(),
                            Vec3::Zero(), 1.0);
}

dem::NormalResult normal(const ContactGeometry& g) {
  dem::NormalHertz::History h;
  return dem::NormalHertz::eval(g, dem::NormalHertz::Params::make(spec()), h);
}

Vec3 stored(const dem::TangentialMindlinPaper::History& h) { return h.xi; }
Vec3 stored(const dem::TangentialMindlinIncremental::History& h) { return h.ft; }

bool finite(const Vec3& v) { return v.allFinite(); }

/// One call of law T on the prescribed geometry.
template <class T>
Vec3 step(typename T::History& h, const Vec3& n, Real delta, const Vec3& dxi) {
  const ContactGeometry g = geom(n, delta, dxi);
  return T::eval(g, dem::TangentialParams::make(spec()), h, normal(g), kDt);
}

// ------------------------------------------------------------------ moduli
TEST(MindlinModuli, MixGivesMindlinGStarForIdenticalMaterials) {
  // G* = G/(2(2-nu)) = E*(1-nu)/(4-2nu): exact algebra, so only rounding (1e-14).
  for (const dem::Material& m : {kMat, dem::Material{2800, 4.8e10, 0.20},
                                 dem::Material{1400, 1.0e9, 0.40}}) {
    const dem::InteractionSpec s = dem::mix(m, m, 0.3, 1.0);
    const Real es = m.youngs / (2 * (1 - m.poisson * m.poisson));
    EXPECT_NEAR(s.e_star / es, 1.0, 1e-14);
    EXPECT_NEAR(s.g_star / (es * (1 - m.poisson) / (4 - 2 * m.poisson)), 1.0, 1e-14);
    EXPECT_NEAR(s.g_star / (dem::shear_modulus(m) / (2 * (2 - m.poisson))), 1.0, 1e-14);
    EXPECT_EQ(s.mu, 0.3);
  }
}

TEST(MindlinModuli, MixOfDifferentMaterialsIsSymmetricAndRigidIsTheLimit) {
  const dem::Material a = kMat, b{7850, 2.08e11, 0.30};
  const dem::InteractionSpec ab = dem::mix(a, b, 0.1, 1.0), ba = dem::mix(b, a, 0.1, 1.0);
  EXPECT_NEAR(ab.e_star / ba.e_star, 1.0, 1e-15);
  EXPECT_NEAR(ab.g_star / ba.g_star, 1.0, 1e-15);
  const Real ga = a.youngs / (2 * (1 + a.poisson)), gb = b.youngs / (2 * (1 + b.poisson));
  EXPECT_NEAR(ab.g_star * ((2 - a.poisson) / ga + (2 - b.poisson) / gb), 1.0, 1e-14);
  // rigid partner: E* = Y/(1-nu^2), G* = G/(2-nu); a 1e12 times stiffer body of the
  // same nu agrees to ~1e-12
  const dem::InteractionSpec r = dem::mix_rigid(a, 0.1, 1.0);
  EXPECT_NEAR(r.e_star / (a.youngs / (1 - a.poisson * a.poisson)), 1.0, 1e-14);
  EXPECT_NEAR(r.g_star / (ga / (2 - a.poisson)), 1.0, 1e-14);
  const dem::Material stiff{a.density, a.youngs * 1e12, a.poisson};
  const dem::InteractionSpec near_rigid = dem::mix(a, stiff, 0.1, 1.0);
  EXPECT_NEAR(near_rigid.e_star / r.e_star, 1.0, 1e-11);
  EXPECT_NEAR(near_rigid.g_star / r.g_star, 1.0, 1e-11);
}

TEST(MindlinModuli, HertzKernelMatchesReference) {
  // The references below assume NormalHertz gives a = sqrt(R* delta), F = 4/3 E* a delta.
  const ContactGeometry g = geom(Vec3::UnitZ(), kDelta, Vec3::Zero());
  const dem::NormalResult nr = normal(g);
  EXPECT_NEAR(nr.a / a_ref(kDelta), 1.0, 1e-9);  // delta from positions: ~1e-10 rounding
  EXPECT_NEAR(nr.fn / fn_ref(kDelta), 1.0, 1e-9);
  EXPECT_NEAR(3 * kMu * nr.fn / (16 * g_star_ref() * nr.a) / xi_max_ref(kDelta), 1.0, 1e-9);
}

// --------------------------------------------------------- both forms
template <class T>
class MindlinBoth : public ::testing::Test {};
using Laws = ::testing::Types<dem::TangentialMindlinPaper, dem::TangentialMindlinIncremental>;
struct LawNames {
  template <class T>
  static std::string GetName(int) {
    return T::kName;  // mindlin_deresiewicz (paper form) | mindlin_incremental
  }
};
TYPED_TEST_SUITE(MindlinBoth, Laws, LawNames);

// dF_t/dxi at xi -> 0 is 8 G* a. The paper form's secant over x = xi/xi_max is
// 8 G* a (1 - x/4 + ...), so x = 1e-3 is 2.5e-4 low: inside the 0.5 % asked, and a
// G* without the (2-nu) factor (x 1.7) or a wrong a (x sqrt 2) fails it.
TYPED_TEST(MindlinBoth, InitialStiffnessIs8GStarA) {
  using T = TypeParam;
  const Real k_ref = 8 * g_star_ref() * a_ref(kDelta);
  const Real dx = 1e-3 * xi_max_ref(kDelta);
  typename T::History h;
  const Vec3 f = step<T>(h, Vec3::UnitZ(), kDelta, Vec3(dx, 0, 0));
  EXPECT_NEAR(-f.x() / dx / k_ref, 1.0, 5e-3);
  EXPECT_NEAR(f.y(), 0.0, 1e-12 * std::abs(f.x()));
  EXPECT_NEAR(f.z(), 0.0, 1e-12 * std::abs(f.x()));
  // the same after ten increments in another in-plane direction, from scratch
  typename T::History h2;
  const Vec3 d2 = 0.1 * dx * Vec3(1, 2, 0).normalized();
  Vec3 f2;
  for (int k = 0; k < 10; ++k) f2 = step<T>(h2, Vec3::UnitZ(), kDelta, d2);
  EXPECT_NEAR(-f2.dot(d2.normalized()) / (10 * d2.norm()) / k_ref, 1.0, 5e-3);
}

// |F_t| <= mu F_n on a path with loading past full slip, reversal, a circle in
// the tangent plane, and a normal-force drop (with and without tangential motion).
// The cap is applied by the law, so this holds to rounding: 1e-12 relative.
TYPED_TEST(MindlinBoth, NeverAboveCoulombLimit) {
  using T = TypeParam;
  const Real xm = xi_max_ref(kDelta);
  typename T::History h;
  long checked = 0, at_limit = 0;
  auto check = [&](Real delta, const Vec3& dxi) {
    const Vec3 n = Vec3::UnitZ();
    const Vec3 f = step<T>(h, n, delta, dxi);
    const Real fmax = kMu * normal(geom(n, delta, dxi)).fn;
    ASSERT_TRUE(finite(f) && finite(stored(h)));
    EXPECT_LE(f.norm(), fmax * (1 + 1e-12)) << "step " << checked;
    EXPECT_LE(std::abs(f.dot(n)), 1e-12 * fmax);
    at_limit += f.norm() >= fmax * (1 - 1e-12);
    ++checked;
  };
  for (int k = 0; k < 100; ++k) check(kDelta, Vec3(0.03 * xm, 0, 0));  // to 3 xi_max
  for (int k = 0; k < 200; ++k) check(kDelta, Vec3(-0.03 * xm, 0, 0));  // back to -3
  for (int k = 0; k < 100; ++k) {  // a circle of circumference 5 xi_max
    const Real phi = 2 * dem::kPi * k / 100;
    check(kDelta, 0.05 * xm * Vec3(std::cos(phi), std::sin(phi), 0));
  }
  for (int k = 1; k <= 100; ++k)  // normal force drops to 3 % while still sliding slowly
    check(kDelta * (1 - 0.9 * k / 100.0), Vec3(0, 1e-3 * xm, 0));
  for (int k = 1; k <= 50; ++k)  // and further at fixed tangential position
    check(kDelta * 0.1 * (1 - 0.9 * k / 50.0), Vec3::Zero());
  EXPECT_EQ(checked, 550);
  EXPECT_GT(at_limit, 100);  // the path does reach full sliding
}

// The stored vector follows a rotating normal: it stays in the tangent plane and
// keeps its length (a rigid rotation; physics-notes 2, "3-D handling"). First 60
// steps of 1 deg about y, which turn n from z towards x in the x-z plane: xi (along
// x) must turn with it by exactly 60 deg. Then 140 random ~1 deg rotations. No
// tangential motion throughout, so the force magnitude must not change. Tolerance
// 1e-12: 200 renormalisations accumulate ~1e-14.
TYPED_TEST(MindlinBoth, StoredVectorRotatesWithNormal) {
  using T = TypeParam;
  typename T::History h;
  const Vec3 f0 = step<T>(h, Vec3::UnitZ(), kDelta, Vec3(0.5 * xi_max_ref(kDelta), 0, 0));
  const Real len0 = stored(h).norm();
  ASSERT_GT(len0, 0);
  std::mt19937_64 rng(7);
  std::normal_distribution<Real> nd;
  Vec3 n = Vec3::UnitZ();
  for (int k = 0; k < 200; ++k) {
    const Vec3 axis = k < 60 ? Vec3::UnitY() : Vec3(nd(rng), nd(rng), nd(rng)).normalized();
    n = (Eigen::AngleAxisd(dem::kPi / 180, axis) * n).normalized();
    const Vec3 f = step<T>(h, n, kDelta, Vec3::Zero());
    const Vec3 s = stored(h);
    EXPECT_LE(std::abs(s.dot(n)), 1e-12 * len0) << "rotation " << k;
    EXPECT_NEAR(s.norm() / len0, 1.0, 1e-12) << "rotation " << k;
    EXPECT_LE(std::abs(f.dot(n)), 1e-12 * f0.norm());
    EXPECT_NEAR(f.norm() / f0.norm(), 1.0, 1e-12);
    if (k == 59) {  // turned with n, in the x-z plane
      EXPECT_NEAR(f.normalized().dot(f0.normalized()), 0.5, 1e-12);
      EXPECT_NEAR(f.y(), 0.0, 1e-12 * f0.norm());
    }
  }
}

// 0/0 guards: zero tangential displacement, zero normal force (with and without a
// stored displacement), and the full composed law exactly at touching (delta = 0,
// a = 0) give finite, zero tangential forces.
TYPED_TEST(MindlinBoth, ZeroDisplacementAndZeroNormalForceGiveNoNaN) {
  using T = TypeParam;
  const dem::TangentialParams p = dem::TangentialParams::make(spec());
  {  // no displacement yet
    typename T::History h;
    const Vec3 f = step<T>(h, Vec3::UnitZ(), kDelta, Vec3::Zero());
    EXPECT_TRUE(finite(f) && finite(stored(h)));
    EXPECT_EQ(f, Vec3::Zero());
  }
  for (Real a : {0.0, a_ref(kDelta)}) {  // F_n = 0 with a = 0, or with a > 0 (dashpot)
    typename T::History h;
    step<T>(h, Vec3::UnitZ(), kDelta, Vec3(0.5 * xi_max_ref(kDelta), 0, 0));
    ASSERT_NE(stored(h).norm(), 0.0);
    const ContactGeometry g = geom(Vec3::UnitZ(), kDelta, Vec3(1e-9, 0, 0));
    const Vec3 f = T::eval(g, p, h, dem::NormalResult{0.0, a, 0.0}, kDt);
    EXPECT_TRUE(finite(f) && finite(stored(h))) << "a = " << a;
    EXPECT_EQ(f.norm(), 0.0) << "a = " << a;
    // and zero displacement with zero normal force
    typename T::History h0;
    const Vec3 f0 = T::eval(geom(Vec3::UnitZ(), kDelta, Vec3::Zero()), p, h0,
                            dem::NormalResult{0.0, a, 0.0}, kDt);
    EXPECT_TRUE(finite(f0) && finite(stored(h0)));
    EXPECT_EQ(f0.norm(), 0.0);
  }
  {  // the composed law at delta = 0 exactly (|x_j - x_i| = 2R), sliding
    using Law = dem::ContactLaw<dem::NormalHertz, T>;
    const typename Law::Params lp = Law::make(spec());
    typename Law::History lh;
    const ContactGeometry g0 = geom(Vec3::UnitZ(), kDelta, Vec3(1e-8, 0, 0));
    Law::eval(g0, lp, lh, kDt);  // some history first
    ContactGeometry g = dem::sphere_sphere(Vec3::Zero(), Vec3(0, 0, 2 * kR), kR, kR,
                                           Vec3(0.1, 0, 0), Vec3::Zero(), Vec3::Zero(),
                                           Vec3::Zero(), 1.0);
    ASSERT_EQ(g.delta, 0.0);
    const dem::PairForce pf = Law::eval(g, lp, lh, kDt);
    EXPECT_TRUE(finite(pf.f) && finite(pf.ti) && finite(pf.tj) && std::isfinite(pf.ft) &&
                std::isfinite(pf.energy));
    EXPECT_EQ(pf.f.norm(), 0.0);
    EXPECT_EQ(pf.ft, 0.0);
  }
}

// The composed law: force on i = -F_n n + F_t, torques R_i n x F_t and R_j n x F_t.
TYPED_TEST(MindlinBoth, ComposedLawAddsNormalAndTangentialAndTorques) {
  using T = TypeParam;
  using Law = dem::ContactLaw<dem::NormalHertz, T>;
  const typename Law::Params lp = Law::make(spec());
  typename Law::History lh;
  typename T::History th;
  const Vec3 n = Vec3(1, 1, 1).normalized();
  const Vec3 dxi = 0.3 * xi_max_ref(kDelta) * Vec3(1, -1, 0).normalized();
  const ContactGeometry g = geom(n, kDelta, dxi);
  const dem::PairForce pf = Law::eval(g, lp, lh, kDt);
  const Vec3 ft = step<T>(th, n, kDelta, dxi);
  const Real fn = normal(g).fn;
  EXPECT_NEAR((pf.f - (-fn * g.n + ft)).norm(), 0.0, 1e-12 * fn);
  EXPECT_NEAR((pf.ti - kR * g.n.cross(ft)).norm(), 0.0, 1e-12 * kR * fn);
  EXPECT_NEAR((pf.tj - kR * g.n.cross(ft)).norm(), 0.0, 1e-12 * kR * fn);
  EXPECT_NEAR(pf.fn / fn, 1.0, 1e-14);
  EXPECT_NEAR(pf.ft / ft.norm(), 1.0, 1e-14);
  EXPECT_LT(ft.dot(dxi), 0.0);  // opposes the displacement of i relative to j
}

// --------------------------------------------------------- paper form
using Paper = dem::TangentialMindlinPaper;

// The force-displacement curve F = mu F_n [1 - (1 - xi/xi_max)^{3/2}] and the
// onset of full sliding exactly at xi_max = 3 mu F_n/(16 G* a), here with the
// independent value mu (2-nu)/(2(1-nu)) delta (same to ~1e-10, the rounding of
// delta from the positions). Tolerances 1e-9: that rounding only.
TEST(MindlinPaper, CurveAndFullSlidingExactlyAtXiMax) {
  const Real xm = xi_max_ref(kDelta), fmax = kMu * fn_ref(kDelta);
  for (Real x : {0.1, 0.5, 0.9, 0.999}) {
    Paper::History h;
    const Vec3 f = step<Paper>(h, Vec3::UnitZ(), kDelta, Vec3(x * xm, 0, 0));
    EXPECT_NEAR(-f.x() / (fmax * (1 - std::pow(1 - x, 1.5))), 1.0, 1e-9) << "x = " << x;
    EXPECT_LT(f.norm(), fmax * (1 - 0.9 * std::pow(1 - x, 1.5)));
    EXPECT_NEAR(h.xi.norm() / (x * xm), 1.0, 1e-12);  // below xi_max: not capped
  }
  for (Real x : {1.0, 1.001, 3.0}) {  // at and beyond xi_max: mu F_n, |xi| = xi_max
    Paper::History h;
    const Vec3 f = step<Paper>(h, Vec3::UnitZ(), kDelta, Vec3(x * xm, 0, 0));
    EXPECT_NEAR(-f.x() / fmax, 1.0, 1e-9) << "x = " << x;
    EXPECT_NEAR(h.xi.norm() / xm, 1.0, 1e-9) << "x = " << x;
    EXPECT_GT(h.xi.x(), 0.0);
  }
  // Sliding on: |xi| stays capped; a reversal then starts from xi_max.
  Paper::History h;
  for (int k = 0; k < 50; ++k) {
    const Vec3 f = step<Paper>(h, Vec3::UnitZ(), kDelta, Vec3(0.2 * xm, 0, 0));
    if (k >= 5) {
      EXPECT_NEAR(h.xi.norm() / xm, 1.0, 1e-9);
      EXPECT_NEAR(f.norm() / fmax, 1.0, 1e-9);
    }
  }
  const Vec3 f = step<Paper>(h, Vec3::UnitZ(), kDelta, Vec3(-0.5 * xm, 0, 0));
  EXPECT_NEAR(h.xi.x() / (0.5 * xm), 1.0, 1e-9);
  EXPECT_NEAR(-f.x() / (fmax * (1 - std::pow(0.5, 1.5))), 1.0, 1e-9);
}

// A normal-force drop at fixed xi shrinks xi_max below |xi|: the force is then
// mu F_n of the new F_n and |xi| is capped at the new xi_max (no stale excess).
TEST(MindlinPaper, NormalForceDropCapsStoredDisplacement) {
  Paper::History h;
  step<Paper>(h, Vec3::UnitZ(), kDelta, Vec3(0.8 * xi_max_ref(kDelta), 0, 0));
  const Real d2 = 0.5 * kDelta;  // xi_max halves: 0.8 > 0.5
  const Vec3 f = step<Paper>(h, Vec3::UnitZ(), d2, Vec3::Zero());
  EXPECT_NEAR(f.norm() / (kMu * fn_ref(d2)), 1.0, 1e-9);
  EXPECT_NEAR(h.xi.norm() / xi_max_ref(d2), 1.0, 1e-9);
}

// --------------------------------------------------------- incremental form
using Incr = dem::TangentialMindlinIncremental;

// dF = -8 G* a dxi exactly on loading and on unloading from the cap, capped at
// mu F_n (tolerance 1e-9: the rounding of delta from the positions).
TEST(MindlinIncremental, ConstantStiffnessAndCap) {
  const Real k = 8 * g_star_ref() * a_ref(kDelta), fmax = kMu * fn_ref(kDelta);
  const Real d = 0.01 * fmax / k;  // 1 % of the way to the cap per step
  Incr::History h;
  for (int s = 1; s <= 50; ++s) {
    const Vec3 f = step<Incr>(h, Vec3::UnitZ(), kDelta, Vec3(d, 0, 0));
    EXPECT_NEAR(-f.x() / (k * d * s), 1.0, 1e-9) << "step " << s;
  }
  for (int s = 0; s < 100; ++s) step<Incr>(h, Vec3::UnitZ(), kDelta, Vec3(d, 0, 0));
  EXPECT_NEAR(-h.ft.x() / fmax, 1.0, 1e-9);  // at the cap after 150 % of the way
  const Vec3 f = step<Incr>(h, Vec3::UnitZ(), kDelta, Vec3(-10 * d, 0, 0));
  EXPECT_NEAR(-f.x() / (fmax - 10 * k * d), 1.0, 1e-9);  // unloads from the cap with 8 G* a
}

}  // namespace
