// Chung & Ooi (2011, Granular Matter 13:643-656) benchmark tests 1, 2 and 4, run
// through the full Engine (neighbour list, wall contacts, velocity Verlet).
//
// Reference numbers: ../shared/research/physics-notes.md section 5. The Hertz
// closed forms (v = relative normal approach speed, m* and R* the effective mass
// and radius; for a rigid plane m* = m, R* = R, E* = Y/(1-nu^2)):
//   delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5}
//   F_max     = 4/3 E* sqrt(R*) delta_max^{3/2}
//   t_c       = 2.87 (m*^2 / (R* E*^2 v))^{1/5}
// The exact Hertz duration is t_c = 2.9432 delta_max / v, i.e. a prefactor
// 2.9432 (15/16)^{2/5} = 2.8683; 2.87 is that value rounded (0.06 % high).
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <memory>

#include "contact/law_select.hpp"
#include "core/system.hpp"

namespace {

using dem::Real;
using dem::Vec3;

struct Hertz {
  Real delta_max, f_max, t_c, t_c_exact;
};

Hertz hertz_closed_form(Real e_star, Real r_star, Real m_star, Real v) {
  Hertz h;
  h.delta_max = std::pow(15 * m_star * v * v / (16 * e_star * std::sqrt(r_star)), 0.4);
  h.f_max = 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(h.delta_max, 1.5);
  h.t_c = 2.87 * std::pow(m_star * m_star / (r_star * e_star * e_star * v), 0.2);
  // 2 * integral_0^1 dx / sqrt(1 - x^{5/2}) = 2 Gamma(7/5) Gamma(1/2) / Gamma(9/10)
  const Real c = 2 * std::tgamma(1.4) * std::tgamma(0.5) / std::tgamma(0.9);
  h.t_c_exact = c * h.delta_max / v;
  return h;
}

// One or two particles: OpenMP fork/join costs more than the work, and on a loaded
// 2-core machine it made these runs 20x slower. The solver's results do not depend
// on the thread count (blocked sums), so run these single-threaded; restored after.
struct SingleThread {
  int saved = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(saved); }
};

Real sphere_mass(Real rho, Real r) { return rho * 4.0 / 3.0 * dem::kPi * r * r * r; }

// Pair and sphere-plane values for identical spheres / a rigid plane.
Hertz pair_closed_form(const dem::Material& m, Real r, Real v_rel) {
  const Real e_star = m.youngs / (2 * (1 - m.poisson * m.poisson));
  return hertz_closed_form(e_star, r / 2, sphere_mass(m.density, r) / 2, v_rel);
}
Hertz plane_closed_form(const dem::Material& m, Real r, Real v) {
  const Real e_star = m.youngs / (1 - m.poisson * m.poisson);
  return hertz_closed_form(e_star, r, sphere_mass(m.density, r), v);
}

const dem::Material kGlass{2800, 4.8e10, 0.20};
const dem::Material kLimestone{2500, 2.0e10, 0.25};
const dem::Material kAlAlloy{2700, 7.0e10, 0.33};
const dem::Material kMgAlloy{1800, 4.0e10, 0.35};
const dem::Material kAlOxide{4000, 3.8e11, 0.23};

// Checks a computed value against a published one printed with `unit` as its last
// digit: |computed - published| <= unit/2 (+ a hair for the binary representation).
void expect_rounds_to(Real computed, Real published, Real unit, const char* what) {
  EXPECT_LE(std::abs(computed - published), 0.5 * unit * (1 + 1e-9))
      << what << ": closed form " << computed << " vs published " << published;
}

// ---------------------------------------------------------------- closed forms
// The formulas above against the numbers published by Chung & Ooi, to their
// printed digits. delta_max and F_max round to the printed values. The printed t_c
// round from the exact Hertz prefactor 2.8683; the 2.87 form is up to 0.6 of a
// last digit higher (glass: 40.36 us printed 40.3), so that one is checked to one
// unit of the last digit.
TEST(ChungOoiClosedForm, Test1PairMatchesPublished) {
  const Hertz g = pair_closed_form(kGlass, 0.010, 20.0);
  expect_rounds_to(g.delta_max * 1e6, 274.1, 0.1, "glass delta_max [um]");
  expect_rounds_to(g.f_max * 1e-3, 10.70, 0.01, "glass F_max [kN]");
  expect_rounds_to(g.t_c_exact * 1e6, 40.3, 0.1, "glass t_c exact prefactor [us]");
  EXPECT_LE(std::abs(g.t_c * 1e6 - 40.3), 0.1) << g.t_c * 1e6;
  const Hertz l = pair_closed_form(kLimestone, 0.010, 20.0);
  expect_rounds_to(l.delta_max * 1e6, 368.3, 0.1, "limestone delta_max [um]");
  expect_rounds_to(l.f_max * 1e-3, 7.11, 0.01, "limestone F_max [kN]");
  expect_rounds_to(l.t_c_exact * 1e6, 54.2, 0.1, "limestone t_c exact prefactor [us]");
  EXPECT_LE(std::abs(l.t_c * 1e6 - 54.2), 0.1) << l.t_c * 1e6;
}

TEST(ChungOoiClosedForm, Test2PlaneMatchesPublished) {
  const Hertz a = plane_closed_form(kAlAlloy, 0.10, 0.2);
  expect_rounds_to(a.delta_max * 1e6, 49.3, 0.1, "Al delta_max [um]");
  expect_rounds_to(a.f_max * 1e-3, 11.47, 0.01, "Al F_max [kN]");
  expect_rounds_to(a.t_c_exact * 1e3, 0.726, 0.001, "Al t_c exact prefactor [ms]");
  EXPECT_LE(std::abs(a.t_c * 1e3 - 0.726), 0.001) << a.t_c * 1e3;
  const Hertz m = plane_closed_form(kMgAlloy, 0.10, 0.2);
  expect_rounds_to(m.delta_max * 1e6, 52.1, 0.1, "Mg delta_max [um]");
  expect_rounds_to(m.f_max * 1e-3, 7.23, 0.01, "Mg F_max [kN]");
  expect_rounds_to(m.t_c_exact * 1e3, 0.767, 0.001, "Mg t_c exact prefactor [ms]");
  EXPECT_LE(std::abs(m.t_c * 1e3 - 0.767), 0.001) << m.t_c * 1e3;
}

// ---------------------------------------------------------------- simulations
struct Measured {
  Real delta_max = 0, f_max = 0, t_c = 0;
  Vec3 v_after = Vec3::Zero();  // of the particle with id 0
  Vec3 w_after = Vec3::Zero();
  bool separated = false;
};

std::unique_ptr<dem::EngineBase> engine_for(const std::string& tangential,
                                            const dem::Material& m, Real mu, Real e) {
  dem::LawChoice c;
  c.tangential = tangential;
  return dem::make_engine(c, dem::mix(m, m, mu, e), dem::mix_rigid(m, mu, e), /*skin=*/1e-3,
                          /*reach=*/0);
}

/// Steps until the contact, measured by `overlap(sys)` and `force(sys)`, has
/// started and ended. The contact duration is interpolated linearly between steps
/// at both ends (the overlap is linear in t there).
template <class Overlap, class Force>
Measured run_impact(dem::System& sys, dem::EngineBase& eng, Real dt, long max_steps,
                    Overlap overlap, Force force) {
  SingleThread one_thread;
  Measured out;
  eng.prime(sys, dt);
  Real d_prev = overlap(sys), t_start = -1;
  for (long k = 0; k < max_steps; ++k) {
    eng.step(sys, dt);
    const Real d = overlap(sys);
    if (d > 0 && d_prev <= 0 && t_start < 0) t_start = sys.time - dt * d / (d - d_prev);
    if (d > 0) {
      out.delta_max = std::max(out.delta_max, d);
      out.f_max = std::max(out.f_max, force(sys));
    }
    if (d <= 0 && d_prev > 0 && t_start >= 0) {
      const Real t_end = sys.time - dt * d / (d - d_prev);  // d <= 0 < d_prev
      out.t_c = t_end - t_start;
      out.separated = true;
      break;
    }
    d_prev = d;
  }
  const std::size_t i0 = sys.p.id[0] == 0 ? 0 : 1;
  out.v_after = sys.p.v[i0];
  out.w_after = sys.p.w[i0];
  return out;
}

void walls_off(dem::System& s) {
  for (bool& a : s.walls.active) a = false;
}

// Test 1: two identical spheres, +-10 m/s head-on, elastic Hertz, no gravity, no
// walls. dt = t_c/2000: velocity Verlet's errors in the peak values and in the
// duration are O((dt/t_c)^2) ~ 1e-6 and the interpolated duration is good to a
// small fraction of dt (5e-4 t_c), so a 1 % tolerance is set by the closed form's
// own rounding (2.87 vs 2.868, 0.06 %) plus margin; a wrong E*, R* or m* (a factor
// 2 anywhere moves delta_max by >= 2^{2/5}-1 = 32 %) fails it. The rebound speed
// checks energy conservation of the elastic collision to 0.1 %.
void check_pair_impact(const dem::Material& mat, const char* name) {
  SCOPED_TRACE(name);
  const Real r = 0.010, v = 10.0, gap = 1e-6;
  const Hertz ref = pair_closed_form(mat, r, 2 * v);
  dem::System sys;
  sys.particle = mat;
  sys.p.resize(2);
  for (int k = 0; k < 2; ++k) {
    sys.p.id[k] = k;
    sys.p.r[k] = r;
  }
  sys.p.x[0] = Vec3(-(r + gap / 2), 0, 0);
  sys.p.x[1] = Vec3(r + gap / 2, 0, 0);
  sys.p.v[0] = Vec3(v, 0, 0);
  sys.p.v[1] = Vec3(-v, 0, 0);
  sys.p.set_mass(mat.density, 1.0);
  walls_off(sys);
  auto eng = engine_for("off", mat, 0.35, 1.0);
  const Real dt = ref.t_c / 2000;
  const Measured m = run_impact(
      sys, *eng, dt, 10000,
      [](const dem::System& s) { return s.p.r[0] + s.p.r[1] - (s.p.x[1] - s.p.x[0]).norm(); },
      [](const dem::System& s) { return s.p.f[0].norm(); });
  ASSERT_TRUE(m.separated);
  EXPECT_NEAR(m.delta_max / ref.delta_max, 1.0, 0.01) << m.delta_max;
  EXPECT_NEAR(m.f_max / ref.f_max, 1.0, 0.01) << m.f_max;
  EXPECT_NEAR(m.t_c / ref.t_c, 1.0, 0.01) << m.t_c;
  // particle 0 moved in +x and must come back at -10 m/s along x only
  EXPECT_NEAR(-m.v_after.x() / v, 1.0, 1e-3) << m.v_after.transpose();
  EXPECT_NEAR(m.v_after.y(), 0.0, 1e-12);
  EXPECT_NEAR(m.v_after.z(), 0.0, 1e-12);
  // momentum: both particles bounce symmetrically
  EXPECT_NEAR((sys.p.v[0] + sys.p.v[1]).norm(), 0.0, 1e-9);
}

TEST(ChungOoiTest1, GlassSpheresElasticImpact) { check_pair_impact(kGlass, "glass"); }
TEST(ChungOoiTest1, LimestoneSpheresElasticImpact) { check_pair_impact(kLimestone, "limestone"); }

// Test 2: sphere on the rigid bottom punch plane (the only active wall), rigid wall
// spec (E* = Y/(1-nu^2), R* = R, m* = m). Same tolerances and reasons as test 1.
void check_plane_impact(const dem::Material& mat, const char* name) {
  SCOPED_TRACE(name);
  const Real r = 0.10, v = 0.2, gap = 1e-7;
  const Hertz ref = plane_closed_form(mat, r, v);
  dem::System sys;
  sys.particle = mat;
  sys.p.resize(1);
  sys.p.id[0] = 0;
  sys.p.r[0] = r;
  sys.p.x[0] = Vec3(0, 0, r + gap);
  sys.p.v[0] = Vec3(0, 0, -v);
  sys.p.set_mass(mat.density, 1.0);
  walls_off(sys);
  sys.walls.active[dem::Walls::kBottom] = true;
  sys.walls.bottom_z = 0;
  auto eng = engine_for("off", mat, 0.35, 1.0);
  const Real dt = ref.t_c / 2000;
  const Measured m = run_impact(
      sys, *eng, dt, 10000, [](const dem::System& s) { return s.p.r[0] - s.p.x[0].z(); },
      [](const dem::System& s) { return s.p.f[0].z(); });
  ASSERT_TRUE(m.separated);
  EXPECT_NEAR(m.delta_max / ref.delta_max, 1.0, 0.01) << m.delta_max;
  EXPECT_NEAR(m.f_max / ref.f_max, 1.0, 0.01) << m.f_max;
  EXPECT_NEAR(m.t_c / ref.t_c, 1.0, 0.01) << m.t_c;
  EXPECT_NEAR(m.v_after.z() / v, 1.0, 1e-3) << m.v_after.transpose();
  // the load the particle puts on the bottom punch is its contact force, compressive
  EXPECT_GE(sys.loads.bottom, 0.0);
}

TEST(ChungOoiTest2, AlAlloySphereOnRigidPlane) { check_plane_impact(kAlAlloy, "Al alloy"); }
TEST(ChungOoiTest2, MgAlloySphereOnRigidPlane) { check_plane_impact(kMgAlloy, "Mg alloy"); }

// Test 4: oblique impact on the rigid bottom plane, |V| = 3.9 m/s at angle theta
// from the normal, Al oxide, mu = 0.092, Hertz dashpot with input e = 0.98 (the
// no-tension clip makes the realised e_n differ slightly, so e_n is measured).
//
// Rigid-body sliding theory. Frame: the sphere moves in +x and down (-z) onto the
// plane z = 0; contact point at -R z. In gross sliding the friction on the sphere
// is -mu F_n x (it opposes the slip, which stays in +x throughout when
// tan(theta) >= 3.5 mu (1+e_n), theta >= 32.5 deg). Normal impulse J = m (1+e_n)
// V cos(theta), so
//   v_x' = V sin(theta) - mu (1+e_n) V cos(theta)  =>  e_t = v_x'/v_x = 1 - mu(1+e_n) cot(theta)
//   torque (-R z) x (-mu F_n x) = +mu R F_n y  =>  w_y' = mu J R / (2/5 m R^2)
//                                                     = +2.5 mu (1+e_n) V cos(theta) / R.
// w_y > 0 spins the sphere towards rolling in +x (rolling: v_x = R w_y). Chung &
// Ooi's omega' = -2.5 mu (1+e_n) V cos(theta)/R is the same magnitude with their
// opposite sign convention for the spin.
//
// Tolerance 2 %: the Mindlin tangential spring makes the force reach mu F_n
// after a slip of xi_max ~ 0.1 delta (vs a slip of ~ v_t t_c during the contact), so
// the impulse lost to the ramp is < 1e-3 of mu J; dt = 5 ns ~ t_c/1200 adds
// O(1e-6). A missing/doubled factor in the torque arm, mu or I breaks it by far.
struct Oblique {
  Real e_n, e_t, w_y;
};

Oblique run_oblique(const std::string& tangential, Real theta_deg) {
  const dem::Material mat = kAlOxide;
  const Real r = 0.0025, vmag = 3.9, mu = 0.092, e = 0.98, gap = 1e-8;
  const Real th = theta_deg * dem::kPi / 180;
  dem::System sys;
  sys.particle = mat;
  sys.p.resize(1);
  sys.p.id[0] = 0;
  sys.p.r[0] = r;
  sys.p.x[0] = Vec3(0, 0, r + gap);
  sys.p.v[0] = Vec3(vmag * std::sin(th), 0, -vmag * std::cos(th));
  sys.p.set_mass(mat.density, 1.0);
  walls_off(sys);
  sys.walls.active[dem::Walls::kBottom] = true;
  auto eng = engine_for(tangential, mat, mu, e);
  EXPECT_TRUE(eng->integrates_rotation());
  const Measured m = run_impact(
      sys, *eng, 5e-9, 100000, [](const dem::System& s) { return s.p.r[0] - s.p.x[0].z(); },
      [](const dem::System& s) { return s.p.f[0].z(); });
  EXPECT_TRUE(m.separated);
  return {m.v_after.z() / (vmag * std::cos(th)), m.v_after.x() / (vmag * std::sin(th)),
          m.w_after.y()};
}

class ChungOoiTest4 : public ::testing::TestWithParam<std::string> {};

TEST_P(ChungOoiTest4, SlidingRegimeSpinAndTangentialRestitution) {
  const Real r = 0.0025, vmag = 3.9, mu = 0.092;
  for (Real theta : {40.0, 50.0, 60.0, 70.0, 80.0}) {
    SCOPED_TRACE(::testing::Message() << "theta = " << theta << " deg");
    const Oblique o = run_oblique(GetParam(), theta);
    // e_n: near the dashpot's input 0.98 (the clip moves it by < 1 %)
    EXPECT_NEAR(o.e_n, 0.98, 0.01);
    const Real th = theta * dem::kPi / 180;
    const Real w_ref = 2.5 * mu * (1 + o.e_n) * vmag * std::cos(th) / r;
    const Real et_ref = 1 - mu * (1 + o.e_n) / std::tan(th);
    EXPECT_NEAR(o.w_y / w_ref, 1.0, 0.02) << "w_y = " << o.w_y << ", theory " << w_ref;
    EXPECT_NEAR(o.e_t / et_ref, 1.0, 0.02) << "e_t = " << o.e_t << ", theory " << et_ref;
    // e_t is close to 1 at large angles, so also check the tangential impulse
    // itself, 1 - e_t = mu (1+e_n) cot(theta), to the same 2 %
    EXPECT_NEAR((1 - o.e_t) / (1 - et_ref), 1.0, 0.02);
  }
}

INSTANTIATE_TEST_SUITE_P(ChungOoi, ChungOoiTest4,
                         ::testing::Values("mindlin_deresiewicz", "mindlin_incremental"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
