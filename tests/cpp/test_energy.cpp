// Energy conservation of the full engine (neighbour list with re-sorts, pair and
// wall contacts, velocity Verlet): an elastic (restitution 1), frictionless closed
// die with ~100 particles bouncing around, no gravity. Total energy = kinetic +
// elastic (Engine::observe) must stay constant up to the integrator's error.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "contact/law_select.hpp"
#include "core/rng.hpp"
#include "integrate/time_step.hpp"

namespace {

using dem::Real;
using dem::Vec3;

const dem::Material kGlass{2800, 4.8e10, 0.20};

struct BoxRun {
  Real max_rel_drift = 0;  // max |E(t) - E(0)| / E(0) over the samples
  Real final_rel_drift = 0;
  long collisions = 0;     // number of contacts that started (pairs + walls), sampled
  long steps = 0;
  Real e0 = 0;
  Real max_overlap_ratio = 0;  // largest delta/R* seen at the samples
};

/// N particles, radii in [0.8, 1.2] mm, at random non-overlapping positions in a
/// die of radius 6 mm between punches 12 mm apart (solid fraction ~0.3), random
/// velocities of up to 5 m/s per component. dt = dt_fraction x critical step.
BoxRun run_box(Real dt_fraction, Real restitution, long n_steps, int sample_every = 10) {
  constexpr int kN = 100;
  const Real rd = 7e-3, h = 14e-3, rmin = 0.8e-3, rmax = 1.2e-3;
  dem::System sys;
  sys.particle = kGlass;
  sys.p.resize(kN);
  dem::Rng rng(12345);
  for (int k = 0; k < kN; ++k) {
    sys.p.id[k] = k;
    sys.p.r[k] = rng.uniform(rmin, rmax);
    for (int tries = 0;; ++tries) {
      if (tries >= 100000) {
        ADD_FAILURE() << "could not place particle " << k;
        return {};
      }
      const Real r = sys.p.r[k];
      const Real rho = (rd - r - 1e-5) * std::sqrt(rng.uniform());
      const Real phi = rng.uniform(0, 2 * dem::kPi);
      const Vec3 x(rho * std::cos(phi), rho * std::sin(phi), rng.uniform(r + 1e-5, h - r - 1e-5));
      bool ok = true;
      for (int q = 0; q < k && ok; ++q)
        ok = (x - sys.p.x[q]).norm() > r + sys.p.r[q] + 1e-5;
      if (ok) {
        sys.p.x[k] = x;
        break;
      }
    }
    sys.p.v[k] = Vec3(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
  }
  sys.p.set_mass(kGlass.density, 1.0);
  sys.walls.bottom_z = 0;
  sys.walls.top_z = h;
  sys.walls.top_vz = 0;
  sys.walls.die_radius = rd;
  for (bool& a : sys.walls.active) a = true;

  const dem::InteractionSpec pp = dem::mix(kGlass, kGlass, 0.0, restitution);
  const dem::InteractionSpec pw = dem::mix(kGlass, kGlass, 0.0, restitution);
  const dem::CriticalStep cs = dem::critical_step(kGlass, rmin, rmax, 1.0, pp, pw, 0.05, false);
  const Real dt = dt_fraction * cs.dt_crit;
  dem::LawChoice law;  // hertz, tangential off
  auto eng = dem::make_engine(law, pp, pw, /*skin=*/0.2e-3, /*reach=*/0);
  EXPECT_FALSE(eng->integrates_rotation());

  BoxRun out;
  out.steps = n_steps;
  eng->prime(sys, dt);
  dem::Observables o = eng->observe(sys);
  out.e0 = o.kinetic_energy + o.elastic_energy;
  long in_contact = o.n_contacts + o.n_wall_contacts;
  EXPECT_EQ(in_contact, 0);
  for (long s = 1; s <= n_steps; ++s) {
    eng->step(sys, dt);
    if (s % sample_every) continue;
    o = eng->observe(sys);
    const Real drift = (o.kinetic_energy + o.elastic_energy - out.e0) / out.e0;
    out.max_rel_drift = std::max(out.max_rel_drift, std::abs(drift));
    out.final_rel_drift = drift;
    const long c = o.n_contacts + o.n_wall_contacts;
    out.collisions += std::max(0L, c - in_contact);
    in_contact = c;
    for (const dem::ContactRecord& r : eng->contacts(sys)) {
      const auto rad = [&](std::int64_t id) {
        for (std::size_t i = 0; i < sys.p.size(); ++i)
          if (sys.p.id[i] == id) return sys.p.r[i];
        return Real(0);
      };
      const Real ri = rad(r.i), rs = r.j < 0 ? ri : ri * rad(r.j) / (ri + rad(r.j));
      out.max_overlap_ratio = std::max(out.max_overlap_ratio, r.overlap / rs);
    }
  }
  std::printf("[ energy ] dt = %.3g x dt_crit, e = %g: %ld steps, >= %ld collisions, "
              "max |dE|/E0 = %.3g, final dE/E0 = %.3g, max delta/R* = %.3g\n",
              dt_fraction, restitution, n_steps, out.collisions, out.max_rel_drift,
              out.final_rel_drift, out.max_overlap_ratio);
  return out;
}

struct SingleThread {
  int saved = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(saved); }
};

// dt = 0.05 dt_crit, 40000 steps (~800 collisions, largest overlaps ~4 % of R*).
// Bound 1e-4 relative, from what velocity Verlet can do: it conserves a shadow
// energy, so E(t) oscillates within a contact by O((omega dt)^2) of the energy in
// that contact and has no secular drift for a force derived from a potential
// (Hertz: F = dU/d(delta), U = 2/5 F delta). Measured here: max |dE|/E0 = 7e-6 at
// 0.05, growing as dt^2 (next test), i.e. the bound has a ~15x margin and is
// exceeded at dt = 0.4 dt_crit (4e-4 measured). Things it catches: a stored energy
// that is not the integral of the force (e.g. 1/2 F delta instead of 2/5 F delta),
// any dissipation (next tests: e = 0.999 loses 5e-3), a force missing on one
// side of a pair or a wall contact that is lost/duplicated across list rebuilds.
TEST(EnergyClosedBox, ElasticFrictionlessConservesEnergy) {
  SingleThread one;
  const BoxRun r = run_box(0.05, 1.0, 40000, 5);
  EXPECT_GT(r.collisions, 500);           // the run really is collisional
  EXPECT_GT(r.max_overlap_ratio, 0.01);   // and the contacts are not grazing
  EXPECT_LT(r.max_rel_drift, 1e-4);
}

// The energy error is the integrator's: halving dt divides it by ~4 (second
// order; measured 4.1). Same physical time (10000 steps at 0.1, 5000 at 0.2), every
// step sampled. The ratio window [2.5, 6.5] fails for a first-order error (2) and
// for a drift that does not shrink with dt (1), e.g. a history or rebuild defect.
// dt = 0.4 dt_crit also shows that the 1e-4 bound of the test above is not vacuous.
TEST(EnergyClosedBox, DriftIsSecondOrderInDt) {
  SingleThread one;
  const BoxRun a = run_box(0.1, 1.0, 10000, 1);
  const BoxRun b = run_box(0.2, 1.0, 5000, 1);
  ASSERT_GT(a.max_rel_drift, 0.0);
  const Real ratio = b.max_rel_drift / a.max_rel_drift;
  EXPECT_GT(ratio, 2.5);
  EXPECT_LT(ratio, 6.5);
  const BoxRun c = run_box(0.4, 1.0, 2500, 1);
  EXPECT_GT(c.max_rel_drift, 1e-4);
}

// The measure sees dissipation: restitution 0.999 (dashpot) must lose far more
// than the bound (measured 5e-3 over 20000 steps), and only lose.
TEST(EnergyClosedBox, SmallDissipationIsDetected) {
  SingleThread one;
  const BoxRun r = run_box(0.05, 0.999, 20000, 10);
  EXPECT_LT(r.final_rel_drift, -10 * 1e-4);
  EXPECT_NEAR(r.max_rel_drift, -r.final_rel_drift, 1e-3 * r.max_rel_drift + 1e-5);
}

}  // namespace
