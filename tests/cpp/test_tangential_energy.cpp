// The Mindlin pitfall of PHYSICS.md "Tangential contact" (LAMMPS PR #2196): a tangential
// force computed from the stored displacement xi jumps when the contact radius a grows
// with xi held fixed. Kernel-level, composed law ContactLaw<NormalHertz, T> on a
// prescribed quasi-static path of (normal overlap delta, tangential displacement xi):
//
//   A: at delta1 load tangentially 0 -> xi_A = 0.5 xi_max(delta1)   (below full slip)
//   B: at xi_A press harder, delta1 -> delta2 = 2 delta1
//   C: at delta2 unload tangentially xi_A -> 0
//   D: at xi = 0 unload normally delta2 -> delta1                    (back at the start)
//
// W = closed-path integral of F_t . dxi (F_t on body i, xi the displacement of i relative
// to j) is the work the contact does on the bodies: W > 0 means energy is created.
//  * paper form: F_t(xi, delta) is a function of the state, so W = U(xi_A, delta2) -
//    U(xi_A, delta1) with U(xi, delta) = mu F_n xi_max [x - 2/5 (1 - (1-x)^{5/2})],
//    x = xi/xi_max: with xi_max ~ delta and F_n ~ delta^{3/2}, W/U_A = 2^{5/2} g(1/4)/g(1/2)
//    - 1 = 0.487 (g(x) the bracket); > 0.
//  * incremental form: F_t is unchanged in B, unloads with 8 G* a2 in C:
//    W = 1/2 (k1 - k2) xi_A^2 <= 0 with k = 8 G* a, i.e. W/U_A = 1 - sqrt 2 (U_A = k1 xi_A^2/2).
// The same corners in the other order (D before C: unload normally first) enclose no
// area for the paper form and leave the incremental force unchanged: W = 0 for both.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "contact/contact_law.hpp"
#include "contact/interaction_spec.hpp"

namespace {

using dem::ContactGeometry;
using dem::Real;
using dem::Vec3;

const dem::Material kMat{2700, 70e9, 0.3};
constexpr Real kR = 1e-3;       // both radii [m]
constexpr Real kDelta1 = 1e-6;  // [m]
constexpr Real kMu = 0.3;
constexpr Real kDt = 1e-7;      // only vt*dt enters
constexpr int kSteps = 4000;    // per leg

dem::InteractionSpec spec() { return dem::mix(kMat, kMat, kMu, 1.0); }

// independent reference values (identical materials, Hertz)
Real e_star() { return kMat.youngs / (2 * (1 - kMat.poisson * kMat.poisson)); }
Real g_star() { return e_star() * (1 - kMat.poisson) / (4 - 2 * kMat.poisson); }
Real a_of(Real d) { return std::sqrt(kR / 2 * d); }
Real fn_of(Real d) { return 4.0 / 3.0 * e_star() * a_of(d) * d; }
Real xi_max_of(Real d) { return 3 * kMu * fn_of(d) / (16 * g_star() * a_of(d)); }
/// Tangential elastic energy of the paper form at (xi, delta): integral of |F_t| dxi.
Real u_paper(Real xi, Real d) {
  const Real xm = xi_max_of(d), x = xi / xm;
  return kMu * fn_of(d) * xm * (x - 0.4 * (1 - std::pow(1 - x, 2.5)));
}

struct Corner {
  Real delta, xi;
};

struct PathResult {
  Real work = 0;       // closed-path integral of F_t . dxi [J]
  Real ft_A = 0;       // |F_t| at the end of leg A
  Real ft_B = 0;       // |F_t| at the end of leg B (after pressing harder, xi fixed)
  Real ft_end = 0;     // |F_t| back at the start
  Real max_ratio = 0;  // max |F_t| / (mu F_n) along the path
};

/// Walks the corners (starting at (delta1, 0)) in kSteps steps per leg, each a
/// linear change of delta and xi (xi along x); the work uses the trapezoidal rule
/// on F_t before and after each step.
template <class T>
PathResult walk(const std::vector<Corner>& corners) {
  using Law = dem::ContactLaw<dem::NormalHertz, T>;
  const typename Law::Params lp = Law::make(spec());
  typename Law::History h;
  const Vec3 n = Vec3::UnitZ();
  auto eval = [&](Real delta, Real dxi) {
    const ContactGeometry g = dem::sphere_sphere(Vec3::Zero(), n * (2 * kR - delta), kR, kR,
                                                 Vec3(dxi / kDt, 0, 0), Vec3::Zero(),
                                                 Vec3::Zero(), Vec3::Zero(), 1.0);
    const dem::PairForce pf = Law::eval(g, lp, h, kDt);
    const Vec3 ft = pf.f - pf.f.dot(g.n) * g.n;
    return std::make_pair(ft, ft.norm() / (kMu * pf.fn));
  };
  PathResult out;
  Corner c = {kDelta1, 0.0};
  Vec3 f_prev = eval(c.delta, 0.0).first;  // the contact exists, at rest
  for (std::size_t leg = 0; leg < corners.size(); ++leg) {
    const Corner to = corners[leg];
    for (int k = 1; k <= kSteps; ++k) {
      const Real s0 = Real(k - 1) / kSteps, s1 = Real(k) / kSteps;
      const Real dxi = (to.xi - c.xi) * (s1 - s0);
      const Real d = c.delta + (to.delta - c.delta) * s1;
      const auto [f, ratio] = eval(d, dxi);
      out.work += 0.5 * (f_prev + f).x() * dxi;
      out.max_ratio = std::max(out.max_ratio, ratio);
      f_prev = f;
    }
    if (leg == 0) out.ft_A = f_prev.norm();
    if (leg == 1) out.ft_B = f_prev.norm();
    c = to;
  }
  out.ft_end = f_prev.norm();
  return out;
}

const Real kXiA = 0.5 * xi_max_of(kDelta1);
const Real kDelta2 = 2 * kDelta1;
// A, B, C, D as in the header
const std::vector<Corner> kPressedThenSlipBack = {
    {kDelta1, kXiA}, {kDelta2, kXiA}, {kDelta2, 0.0}, {kDelta1, 0.0}};
// A, B, then normal unloading at xi_A, then tangential unloading at delta1
const std::vector<Corner> kPressedThenReleased = {
    {kDelta1, kXiA}, {kDelta2, kXiA}, {kDelta1, kXiA}, {kDelta1, 0.0}};

// Incremental form: no energy created. W <= 0 to rounding (1e-12 U_A) and, the law
// being piecewise linear in xi on each leg, W = 1/2 (k1 - k2) xi_A^2 exactly up to the
// rounding of delta through the positions (1e-8 relative). F_t does not change while
// the contact is pressed harder at fixed xi (1e-12). Below full slip throughout.
TEST(TangentialEnergy, IncrementalCreatesNoEnergy) {
  using T = dem::TangentialMindlinIncremental;
  const Real k1 = 8 * g_star() * a_of(kDelta1), k2 = 8 * g_star() * a_of(kDelta2);
  const Real u_a = 0.5 * k1 * kXiA * kXiA;
  const PathResult r = walk<T>(kPressedThenSlipBack);
  std::cout << "[tangential energy] incremental, pressed then slipped back: W = " << r.work
            << " J = " << r.work / u_a << " U_A (U_A = " << u_a << " J; theory 1 - sqrt 2 = "
            << 1 - std::sqrt(2.0) << ")\n";
  ::testing::Test::RecordProperty("incremental_W_over_UA", std::to_string(r.work / u_a));
  EXPECT_LE(r.work, 1e-12 * u_a);
  EXPECT_NEAR(r.work / (0.5 * (k1 - k2) * kXiA * kXiA), 1.0, 1e-8);
  EXPECT_NEAR(r.ft_B / r.ft_A, 1.0, 1e-12);  // no jump when a grows at fixed xi
  EXPECT_NEAR(r.ft_A / (k1 * kXiA), 1.0, 1e-8);
  EXPECT_LT(r.max_ratio, 1.0);  // never at the Coulomb cap: the laws' elastic parts only
  // the other order: W = 0 to rounding, and the force is back to zero
  const PathResult q = walk<T>(kPressedThenReleased);
  std::cout << "[tangential energy] incremental, pressed then released normally first: W = "
            << q.work / u_a << " U_A\n";
  EXPECT_NEAR(q.work / u_a, 0.0, 1e-9);
  EXPECT_LE(q.ft_end, 1e-9 * r.ft_A);
}

// Paper form: the force jumps (here: grows smoothly, with no tangential motion) when
// the contact is pressed harder at fixed xi, and the closed path creates energy. The
// measured W against the closed form U(xi_A, delta2) - U(xi_A, delta1) to 1e-6 (the
// trapezoidal rule over 4000 steps per leg: error ~ (1/4000)^2), W > 0.4 U_A, and the
// force returns to zero at the start (a function of the state). In the other order W = 0
// (1e-6 U_A).
TEST(TangentialEnergy, PaperFormCreatesEnergy) {
  using T = dem::TangentialMindlinPaper;
  const Real u_a = u_paper(kXiA, kDelta1);
  const Real w_ref = u_paper(kXiA, kDelta2) - u_a;
  const PathResult r = walk<T>(kPressedThenSlipBack);
  const Real jump = r.ft_B / r.ft_A - 1;
  std::cout << "[tangential energy] paper form, pressed then slipped back: W = " << r.work
            << " J = " << r.work / u_a << " U_A (closed form " << w_ref / u_a
            << "); F_t jumps by " << jump * 100 << " % at fixed xi (delta x2)\n";
  ::testing::Test::RecordProperty("paper_W_over_UA", std::to_string(r.work / u_a));
  ::testing::Test::RecordProperty("paper_W_J", std::to_string(r.work));
  ::testing::Test::RecordProperty("paper_Ft_jump", std::to_string(jump));
  EXPECT_NEAR(r.ft_A / (kMu * fn_of(kDelta1) * (1 - std::pow(0.5, 1.5))), 1.0, 1e-8);
  EXPECT_NEAR(r.work / w_ref, 1.0, 1e-6);
  EXPECT_GT(r.work, 0.4 * u_a);
  EXPECT_NEAR(w_ref / u_a, std::pow(2.0, 2.5) * (0.25 - 0.4 * (1 - std::pow(0.75, 2.5))) /
                                   (0.5 - 0.4 * (1 - std::pow(0.5, 2.5))) -
                               1,
              1e-12);
  // at fixed xi the force grows with a: F(xi_A, delta2)/F(xi_A, delta1), > 20 % here
  const Real fb_ref = kMu * fn_of(kDelta2) * (1 - std::pow(1 - kXiA / xi_max_of(kDelta2), 1.5));
  EXPECT_NEAR(r.ft_B / fb_ref, 1.0, 1e-8);
  EXPECT_GT(jump, 0.2);
  EXPECT_LE(r.ft_end, 1e-9 * r.ft_A);  // xi back to 0 up to the rounding of 8000 increments
  EXPECT_LT(r.max_ratio, 1.0);
  const PathResult q = walk<T>(kPressedThenReleased);
  std::cout << "[tangential energy] paper form, pressed then released normally first: W = "
            << q.work / u_a << " U_A\n";
  EXPECT_NEAR(q.work / u_a, 0.0, 1e-6);
}

}  // namespace
