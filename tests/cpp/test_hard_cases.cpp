// Numerical stability in hard cases (iron-ore material of the paper: rho 5170, Y 9 GPa,
// nu 0.29, p_y 300 MPa, particles 25-75 um):
//  1. deep plastic overlaps: a Thornton-Ning compaction to packing 0.75 with every law on
//     (Mindlin, constant rolling torque, pendular bridges), mass scaling 1e8, slow punch;
//  2. size ratio 3: a 25 um and a 75 um sphere against each other and against a wall,
//     Hertz and Thornton-Ning, head-on and oblique; a bidisperse 25/75 um compaction;
//  3. mass scaling 1e10 (the paper's value) during compaction;
//  4. time-step fractions at the stable limit (0.9, 1.0), above it (1.5: refused) and far
//     above it with the unsafe override (50: InstabilityError);
//  5. the zero cases of every law: zero tangential displacement, zero spin, zero gap,
//     coincident centres.
// Whole scenes run in-process (dem::Simulation); two-body cases on the Engine directly.
// Everything runs on one OpenMP thread (restored afterwards): the solver's results do not
// depend on the thread count and a few hundred particles do not pay for a fork/join.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "contact/law_select.hpp"
#include "core/rng.hpp"
#include "core/system.hpp"
#include "integrate/time_step.hpp"
#include "scene/scene.hpp"
#include "stages/simulation.hpp"

namespace {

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

const dem::Material kOre{5170.0, 9.0e9, 0.29};
constexpr Real kYield = 300e6;
constexpr Real kMuPP = 0.3, kMuPW = 0.1;
constexpr Real kRSmall = 12.5e-6, kRLarge = 37.5e-6;  // 25 and 75 um diameters

bool finite(const Vec3& v) { return v.allFinite(); }

// =====================================================================================
// Scene-level helpers
// =====================================================================================

/// The deep-plastic die compaction of test 1 and its variants: every law on.
/// 150 particles of 25-75 um in a 0.3 mm die, a loose random fill (packing 0.45 as
/// generated, ~0.37 once the lid is on) lowered without settling (2e-5 s), then the punch.
std::string deep_scene(Real fraction, Real velocity, Real mass_scaling, Real target,
                       const std::string& time_step_extra = "", long count = 150, long seed = 11) {
  return fmt::format(R"(seed: {seed}
particles:
  count: {count}
  diameter_min: 25.0e-6
  diameter_max: 75.0e-6
  density: 5170.0
  youngs_modulus: 9.0e9
  poisson_ratio: 0.29
die:
  diameter: 0.3e-3
contact:
  normal: thornton_ning
  yield_pressure: 300.0e6
  tangential: mindlin_deresiewicz
  rolling: constant_torque
  rolling_friction: 0.2
  friction_particle: 0.3
  friction_wall: 0.1
capillary:
  model: pendular
time_step:
  fraction: {fraction}
{extra}output:
  every: 50
stages:
  - type: fill
    packing: 0.45
    gravity_scale: 1000.0
    max_time: 2.0e-5
  - type: compact
    velocity: {velocity}
    mass_scaling: {s}
    target_packing: {target}
    snapshot_packings: [0.6, 0.65, 0.7]
)",
                     fmt::arg("seed", seed), fmt::arg("count", count),
                     fmt::arg("fraction", fraction), fmt::arg("extra", time_step_extra),
                     fmt::arg("velocity", velocity), fmt::arg("s", mass_scaling),
                     fmt::arg("target", target));
}

const dem::StageRecord& stage(const dem::RunRecord& rec, const std::string& name) {
  for (const auto& s : rec.stages)
    if (s.name == name) return s;
  throw std::runtime_error("no stage " + name);
}

const std::vector<double>& col(const dem::StageRecord& st, const std::string& name) {
  for (std::size_t k = 0; k < st.ts.names.size(); ++k)
    if (st.ts.names[k] == name) return st.ts.cols[k];
  throw std::runtime_error("no column " + name);
}

/// Every time-series value finite, except inertial_number (NaN exactly when the punch
/// pressure is not positive) and energy_ratio (NaN exactly when no elastic energy).
void check_series_finite(const dem::StageRecord& st) {
  SCOPED_TRACE("stage " + st.name);
  const auto& p = col(st, "pressure_top");
  const auto& ee = col(st, "elastic_energy");
  const auto& in = col(st, "inertial_number");
  const auto& er = col(st, "energy_ratio");
  ASSERT_GT(st.ts.rows(), 2u);
  for (std::size_t c = 0; c < st.ts.names.size(); ++c) {
    const std::string& n = st.ts.names[c];
    if (n == "inertial_number" || n == "energy_ratio") continue;
    for (std::size_t r = 0; r < st.ts.rows(); ++r)
      ASSERT_TRUE(std::isfinite(st.ts.cols[c][r])) << n << " row " << r;
  }
  for (std::size_t r = 0; r < st.ts.rows(); ++r) {
    if (p[r] > 0) {
      ASSERT_TRUE(std::isfinite(in[r]) && in[r] > 0)
          << "inertial_number row " << r << " p " << p[r];
    } else {
      ASSERT_TRUE(std::isnan(in[r])) << "inertial_number defined without pressure, row " << r;
    }
    if (ee[r] > 0) {
      ASSERT_TRUE(std::isfinite(er[r]) && er[r] >= 0)
          << "energy_ratio row " << r << " EE " << ee[r];
    } else {
      ASSERT_TRUE(std::isnan(er[r])) << "energy_ratio defined without elastic energy, row " << r;
    }
  }
}

struct SnapStats {
  std::size_t pair_contacts = 0, wall_contacts = 0, bridge_only = 0, mixed_pairs = 0;
  Real max_pair_over_rmin = 0, median_pair_over_rmin = 0, max_pair_over_rstar = 0;
  Real max_wall_over_r = 0;
  Real max_protrusion_over_r = 0;  // beyond a wall surface, / own radius
  Real max_ft_over_mufn = 0;
};

/// Thornton-Ning loading curve at overlap delta: the upper envelope of the law (the
/// unloading/reloading curves lie below it at the same overlap).
Real tn_loading_force(Real e_star, Real r_star, Real delta) {
  const Real c = std::pow(dem::kPi * kYield / (2 * e_star), 2);
  const Real dy = c * r_star;
  if (delta < dy) return 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(delta, 1.5);
  return 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(dy, 1.5) +
         dem::kPi * kYield * r_star * (delta - dy);
}

/// A snapshot's particles and contacts: all finite; every particle inside the die
/// (any protrusion beyond a wall surface is a recorded contact with that wall, with the
/// same overlap to rounding, and shallower than the particle's radius: the centre never
/// crosses a wall); every contact within its law's bounds: fn >= 0, |ft| <= mu fn,
/// fn at most the Thornton-Ning loading force at that overlap (when `tn`); a record
/// without overlap is a bridge and carries no contact force.
SnapStats check_snapshot(const dem::SnapshotRecord& s, Real die_radius, bool tn,
                         Real bridge_reach) {
  SCOPED_TRACE("snapshot " + s.label);
  SnapStats st;
  std::map<std::int64_t, Real> rad;
  for (std::size_t k = 0; k < s.id.size(); ++k) {
    EXPECT_TRUE(finite(s.x[k]) && finite(s.v[k]) && finite(s.w[k]) && finite(s.f[k]) &&
                std::isfinite(s.r[k]))
        << "particle " << s.id[k];
    rad[s.id[k]] = s.r[k];
  }
  const Real e_star = dem::mix(kOre, kOre, 0, 1).e_star;
  std::map<std::pair<std::int64_t, std::int64_t>, Real> wall_overlap;
  std::vector<Real> pair_ratio;
  for (const dem::ContactRecord& c : s.contacts) {
    if (!(std::isfinite(c.fn) && std::isfinite(c.ft) && std::isfinite(c.overlap)) ||
        !rad.count(c.i) || (c.j >= 0 && !rad.count(c.j))) {
      ADD_FAILURE() << "contact " << c.i << "-" << c.j << ": fn " << c.fn << " ft " << c.ft
                    << " overlap " << c.overlap;
      continue;
    }
    const bool wall = c.j < 0;
    const Real ri = rad[c.i];
    const Real rj = wall ? 0 : rad[c.j];
    const Real r_star = wall ? ri : ri * rj / (ri + rj);
    const Real mu = wall ? kMuPW : kMuPP;
    if (c.overlap <= 0) {  // bridge only: apart, within the rupture distance
      ++st.bridge_only;
      EXPECT_EQ(c.fn, 0.0) << c.i << "-" << c.j;
      EXPECT_EQ(c.ft, 0.0) << c.i << "-" << c.j;
      EXPECT_LE(-c.overlap, bridge_reach * (1 + 1e-12)) << c.i << "-" << c.j;
      continue;
    }
    EXPECT_GE(c.fn, 0.0) << "tension in contact " << c.i << "-" << c.j;
    EXPECT_LE(c.ft, mu * c.fn * (1 + 1e-12)) << "contact " << c.i << "-" << c.j;
    if (c.fn > 0) st.max_ft_over_mufn = std::max(st.max_ft_over_mufn, c.ft / (mu * c.fn));
    if (tn) {
      EXPECT_LE(c.fn, tn_loading_force(e_star, r_star, c.overlap) * (1 + 1e-9))
          << "above the Thornton-Ning loading curve: " << c.i << "-" << c.j;
    }
    if (wall) {
      ++st.wall_contacts;
      st.max_wall_over_r = std::max(st.max_wall_over_r, c.overlap / ri);
      wall_overlap[{c.i, c.j}] = c.overlap;
    } else {
      ++st.pair_contacts;
      if (std::max(ri, rj) > 2 * std::min(ri, rj)) ++st.mixed_pairs;
      pair_ratio.push_back(c.overlap / std::min(ri, rj));
      st.max_pair_over_rstar = std::max(st.max_pair_over_rstar, c.overlap / r_star);
    }
  }
  if (!pair_ratio.empty()) {
    std::sort(pair_ratio.begin(), pair_ratio.end());
    st.max_pair_over_rmin = pair_ratio.back();
    st.median_pair_over_rmin = pair_ratio[pair_ratio.size() / 2];
  }
  const Real bottom = s.attrs.at("bottom_z"), top = s.attrs.at("top_z");
  for (std::size_t k = 0; k < s.id.size(); ++k) {
    const Real r = s.r[k];
    const Real rho = std::sqrt(s.x[k].x() * s.x[k].x() + s.x[k].y() * s.x[k].y());
    const Real prot[3] = {bottom - (s.x[k].z() - r), s.x[k].z() + r - top, rho + r - die_radius};
    for (int w = 0; w < 3; ++w) {
      if (!(prot[w] > 0)) continue;
      st.max_protrusion_over_r = std::max(st.max_protrusion_over_r, prot[w] / r);
      EXPECT_LT(prot[w], r) << "particle " << s.id[k] << " has its centre beyond wall " << w;
      auto it = wall_overlap.find({s.id[k], -1 - w});
      if (it == wall_overlap.end()) {
        ADD_FAILURE() << "particle " << s.id[k] << " is " << prot[w] << " m beyond wall " << w
                      << " without a contact with it";
        continue;
      }
      EXPECT_NEAR(it->second, prot[w], 1e-9 * r) << "particle " << s.id[k] << " wall " << w;
    }
  }
  return st;
}

void print_stats(const char* tag, const dem::SnapshotRecord& s, const SnapStats& st) {
  std::printf(
      "[ hard ] %s %-16s packing %.4f p_top %6.2f MPa: %zu pair + %zu wall contacts, "
      "%zu bridges apart; overlap/R_min median %.3f max %.3f (max/R* %.3f); "
      "wall overlap/R max %.3f; max |ft|/(mu fn) %.17g\n",
      tag, s.label.c_str(), s.attrs.at("packing"), s.attrs.at("pressure_top") / 1e6,
      st.pair_contacts, st.wall_contacts, st.bridge_only, st.median_pair_over_rmin,
      st.max_pair_over_rmin, st.max_pair_over_rstar, st.max_wall_over_r, st.max_ft_over_mufn);
}

struct SceneRun {
  dem::RunRecord rec;
  Real die_radius = 0, reach = 0;
  double wall_s = 0;
};

SceneRun run_scene(const std::string& text, const std::string& source = "hard.yaml") {
  SingleThread one;
  Stopwatch sw;
  dem::Simulation sim(dem::parse_scene(text, source));
  SceneRun out;
  out.rec = sim.run();
  out.die_radius = 0.5 * sim.scene().die_diameter;
  out.reach = sim.reach();
  out.wall_s = sw.s();
  return out;
}

/// Quasi-static window: rows of the compaction at packing >= phi_min.
Real max_over(const dem::StageRecord& st, const std::string& name, Real phi_min) {
  const auto& phi = col(st, "packing");
  const auto& v = col(st, name);
  Real m = 0;
  for (std::size_t r = 0; r < st.ts.rows(); ++r)
    if (phi[r] >= phi_min) m = std::max(m, v[r]);
  return m;
}

// =====================================================================================
// 1. Deep plastic overlaps
// =====================================================================================

// Punch speed 2e-4 m/s with mass scaling 1e8: the punch moves 1.6e-8 m (1e-3 R_min)
// per step, and once the compact carries load (packing >= 0.65, p_top >= 25 MPa) the
// inertial number I = eps_dot d sqrt(rho s / P) is below 5e-3 (measured 4.8e-3 max):
// quasi-static by the usual I < 1e-2 criterion. Bounds below are from the run with a
// margin of 2-2.5x: energy_ratio (kinetic / elastic) < 1e-2 over packing >= 0.65
// (measured <= 4e-3) and < 5e-3 at the end (2.1e-3). Typical overlaps at packing 0.75
// are 10-20 % of the smaller radius (median 0.17); the deepest contacts, small spheres
// squeezed between large ones at p_y = 300 MPa, reach ~0.8 R_min (~1.3 R*).
TEST(HardDeepPlastic, ThorntonNingCompactionTo075StaysBoundedAndWithinLawBounds) {
  const SceneRun run = run_scene(deep_scene(0.2, 2e-4, 1e8, 0.75));
  const dem::StageRecord& c = stage(run.rec, "compact");
  EXPECT_EQ(c.str_attrs.at("stop_reason"), "target_packing");
  EXPECT_GE(col(c, "packing").back(), 0.75);
  check_series_finite(stage(run.rec, "fill"));
  check_series_finite(c);
  const Real i_max = max_over(c, "inertial_number", 0.65);
  const Real ratio_max = max_over(c, "energy_ratio", 0.65);
  const Real ratio_end = col(c, "energy_ratio").back();
  EXPECT_LT(i_max, 1e-2) << "not quasi-static";
  EXPECT_LT(ratio_max, 1e-2);
  EXPECT_LT(ratio_end, 5e-3);
  ASSERT_GE(run.rec.snapshots.size(), 4u);
  SnapStats last;
  for (const auto& s : run.rec.snapshots) {
    const SnapStats st = check_snapshot(s, run.die_radius, true, run.reach);
    print_stats("deep", s, st);
    last = st;
  }
  EXPECT_GE(last.median_pair_over_rmin, 0.10);
  EXPECT_LE(last.median_pair_over_rmin, 0.20);
  EXPECT_GE(last.max_pair_over_rmin, 0.10) << "the overlaps are not deep";
  EXPECT_GT(last.max_ft_over_mufn, 0.999) << "no contact slides: the friction cap is untested";
  std::printf(
      "[ hard ] deep: p_top %.2f MPa at packing %.4f, max I (packing >= 0.65) %.3g, "
      "max KE/EE %.3g, final KE/EE %.3g, %.0f steps, %.2f s wall\n",
      col(c, "pressure_top").back() / 1e6, col(c, "packing").back(), i_max, ratio_max, ratio_end,
      c.num_attrs.at("steps"), run.wall_s);
}

// =====================================================================================
// 2. Size ratio 3: two bodies on the Engine
// =====================================================================================

struct Body {
  Real r;
  Vec3 x, v, w = Vec3::Zero();
};

struct TwoBody {
  bool touched = false, separated = false, all_finite = true;
  Real ke0 = 0, ke1 = 0;     // kinetic energy (translation + rotation) before / after
  Vec3 mom0, mom1;           // linear momentum before / after
  Real max_newton3 = 0;      // max |sum of forces| / max |force| over the steps
  Real max_torque_asym = 0;  // max |t_i/R_i - t_j/R_j| / |t_i/R_i| (pairs)
  Real max_ft_over_mufn = 0;
  Real delta_max = 0;
  std::vector<Vec3> v_after, w_after;  // by id
  long steps = 0;
};

Real kinetic(const dem::Particles& p) {
  Real e = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    e += 0.5 * p.v[k].squaredNorm() / p.inv_m[k] + 0.5 * p.w[k].squaredNorm() / p.inv_I[k];
  return e;
}

Vec3 momentum(const dem::Particles& p) {
  Vec3 m = Vec3::Zero();
  for (std::size_t k = 0; k < p.size(); ++k) m += p.v[k] / p.inv_m[k];
  return m;
}

/// Particle-particle or particle-wall constants with every law's parameters set (a law
/// that is off ignores its own): walls of the particle material, p_y 300 MPa, mu_r 0.2,
/// water bridges (gamma 0.073 N/m, theta 0, phi 5 %, S_min 1e-3 of the mean radius).
dem::InteractionSpec full_spec(bool wall) {
  dem::InteractionSpec s = dem::mix(kOre, kOre, wall ? kMuPW : kMuPP, 1.0);
  s.yield_pressure = kYield;
  s.mu_roll = 0.2;
  s.gamma_cos = 0.073;
  s.liquid_fraction = 0.05;
  s.s_min = 1e-3 * 25e-6;
  s.wall = wall;
  return s;
}

/// Neighbour reach of the bridges of spheres up to r_max.
Real bridge_reach(Real r_max) {
  return dem::CapillaryPendular::reach(dem::CapillaryPendular::Params::make(full_spec(false)),
                                       dem::CapillaryPendular::Params::make(full_spec(true)),
                                       r_max);
}

/// Bodies (ids 0, 1, ...) with the bottom punch at z = 0 as the only wall when `wall`;
/// no gravity. Steps until a contact has been made and every contact is gone.
TwoBody run_bodies(const std::vector<Body>& bodies, bool wall, const dem::LawChoice& law, Real dt,
                   long max_steps) {
  SingleThread one;
  dem::System sys;
  sys.particle = kOre;
  sys.p.resize(bodies.size());
  for (std::size_t k = 0; k < bodies.size(); ++k) {
    sys.p.id[k] = std::int64_t(k);
    sys.p.r[k] = bodies[k].r;
    sys.p.x[k] = bodies[k].x;
    sys.p.v[k] = bodies[k].v;
    sys.p.w[k] = bodies[k].w;
  }
  sys.p.set_mass(kOre.density, 1.0);
  for (bool& a : sys.walls.active) a = false;
  sys.walls.active[dem::Walls::kBottom] = wall;
  sys.walls.bottom_z = 0;
  Real r_max = 0;
  for (const Body& b : bodies) r_max = std::max(r_max, b.r);
  auto eng = dem::make_engine(law, full_spec(false), full_spec(true), 0.5 * kRSmall,
                              law.bridge == "off" ? 0.0 : bridge_reach(r_max));
  TwoBody out;
  out.ke0 = kinetic(sys.p);
  out.mom0 = momentum(sys.p);
  eng->prime(sys, dt);
  for (long s = 0; s < max_steps; ++s) {
    eng->step(sys, dt);
    ++out.steps;
    const dem::Particles& p = sys.p;
    Vec3 fsum = Vec3::Zero();
    Real fmax = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      out.all_finite = out.all_finite && finite(p.x[k]) && finite(p.v[k]) && finite(p.w[k]) &&
                       finite(p.f[k]) && finite(p.t[k]);
      fsum += p.f[k];
      fmax = std::max(fmax, p.f[k].norm());
    }
    if (!out.all_finite) break;
    if (!wall && fmax > 0) out.max_newton3 = std::max(out.max_newton3, fsum.norm() / fmax);
    if (!wall && p.size() == 2 && eng->integrates_rotation()) {
      const Vec3 a = p.t[0] / p.r[0], b = p.t[1] / p.r[1];
      if (a.norm() > 0)
        out.max_torque_asym = std::max(out.max_torque_asym, (a - b).norm() / a.norm());
    }
    eng->observe(sys);
    bool touching = false;
    for (const dem::ContactRecord& c : eng->contacts(sys)) {
      if (c.overlap <= 0) continue;
      touching = true;
      out.delta_max = std::max(out.delta_max, c.overlap);
      const Real mu = c.j < 0 ? kMuPW : kMuPP;
      if (c.fn > 0) out.max_ft_over_mufn = std::max(out.max_ft_over_mufn, c.ft / (mu * c.fn));
    }
    out.touched = out.touched || touching;
    if (out.touched && !touching) {
      out.separated = true;
      break;
    }
  }
  out.ke1 = kinetic(sys.p);
  out.mom1 = momentum(sys.p);
  out.v_after.resize(sys.p.size());
  out.w_after.resize(sys.p.size());
  for (std::size_t k = 0; k < sys.p.size(); ++k) {
    out.v_after[sys.p.id[k]] = sys.p.v[k];
    out.w_after[sys.p.id[k]] = sys.p.w[k];
  }
  return out;
}

Real sphere_mass(Real r) { return kOre.density * 4.0 / 3.0 * dem::kPi * r * r * r; }

/// Hertz contact duration for effective E*, R*, m* at approach speed v.
Real hertz_tc(Real e_star, Real r_star, Real m_star, Real v) {
  return 2.87 * std::pow(m_star * m_star / (r_star * e_star * e_star * v), 0.2);
}

struct PairCase {
  Real r_star, m_star, e_star;
};
PairCase small_large() {
  const Real ms = sphere_mass(kRSmall), ml = sphere_mass(kRLarge);
  return {kRSmall * kRLarge / (kRSmall + kRLarge), ms * ml / (ms + ml),
          dem::mix(kOre, kOre, 0, 1).e_star};
}

/// The small sphere (id 0) moving at +v along `dir` (unit, in the x-z plane) towards the
/// large one (id 1), which moves at -v/2 along x; `offset` is the impact parameter (lateral
/// offset of the centres) as a fraction of R_s + R_l. A small gap before contact.
std::vector<Body> pair_bodies(Real v, Real offset, Real gap = 1e-8) {
  const Real rs = kRSmall + kRLarge;
  const Real b = offset * rs;
  const Real dx = std::sqrt(rs * rs - b * b) + gap;
  return {Body{kRSmall, Vec3(-dx, 0, b), Vec3(v, 0, 0)},
          Body{kRLarge, Vec3(0, 0, 0), Vec3(-0.5 * v, 0, 0)}};
}

dem::LawChoice law(const std::string& normal, const std::string& tangential,
                   const std::string& rolling = "off", const std::string& bridge = "off") {
  dem::LawChoice c;
  c.normal = normal;
  c.tangential = tangential;
  c.rolling = rolling;
  c.bridge = bridge;
  return c;
}

// Head-on elastic Hertz, size ratio 3 (R* = 9.4 um, m* = 0.96 m_s): Newton's third law
// holds exactly (the pair force is applied as +f and -f: bound 1e-15 relative), momentum
// to rounding (1e-12 relative), and the kinetic energy after the contact equals that
// before to 1e-6 (velocity Verlet at dt = t_c/2000 conserves a shadow energy: its error
// after separation is O((dt/t_c)^2) ~ 1e-7). The peak overlap matches the closed form to
// 1 % (a wrong R* or m* for unequal spheres moves it by > 10 %).
TEST(HardSizeRatio3, HertzHeadOnPairSymmetricAndElastic) {
  const PairCase pc = small_large();
  const Real v = 1.0, vrel = 1.5 * v;
  const Real tc = hertz_tc(pc.e_star, pc.r_star, pc.m_star, vrel);
  const TwoBody r = run_bodies(pair_bodies(v, 0.0), false, law("hertz", "off"), tc / 2000, 20000);
  ASSERT_TRUE(r.all_finite);
  ASSERT_TRUE(r.separated);
  EXPECT_LE(r.max_newton3, 1e-15);
  EXPECT_LE((r.mom1 - r.mom0).norm(), 1e-12 * r.mom0.norm() + 1e-12 * sphere_mass(kRSmall) * v);
  EXPECT_NEAR(r.ke1 / r.ke0, 1.0, 1e-6);
  const Real dmax =
      std::pow(15 * pc.m_star * vrel * vrel / (16 * pc.e_star * std::sqrt(pc.r_star)), 0.4);
  EXPECT_NEAR(r.delta_max / dmax, 1.0, 0.01);
  // head-on: nothing leaves the x axis
  for (const Vec3& u : r.v_after) {
    EXPECT_EQ(u.y(), 0.0);
    EXPECT_EQ(u.z(), 0.0);
  }
  std::printf(
      "[ hard ] size ratio 3 Hertz head-on: %ld steps, KE after/before - 1 = %.3g, "
      "delta_max/closed form = %.6f\n",
      r.steps, r.ke1 / r.ke0 - 1, r.delta_max / dmax);
}

// Oblique (impact parameter 0.5 and 0.9 of R_s + R_l) Hertz with each tangential form and
// each rolling law: the forces stay equal and opposite, momentum is conserved, |ft| <= mu fn,
// and no energy is created beyond the bound (1e-6 of the kinetic energy, the integrator's;
// friction and rolling only dissipate). Without rolling the two torques have the same
// lever-arm vector to rounding (t_i/R_i = t_j/R_j = n x F_t); a rolling moment is not of
// that form (constant torque: -mu_r R fn w/|w| on each body, each capped; EPSD: +M, -M).
TEST(HardSizeRatio3, HertzObliquePairSymmetricForcesAndTorques) {
  const PairCase pc = small_large();
  const Real v = 1.0;
  const Real tc = hertz_tc(pc.e_star, pc.r_star, pc.m_star, 1.5 * v);
  for (const char* tang : {"mindlin_deresiewicz", "mindlin_incremental"})
    for (const char* roll : {"off", "constant_torque", "epsd"})
      for (Real off : {0.5, 0.9}) {
        SCOPED_TRACE(fmt::format("{} rolling {} offset {}", tang, roll, off));
        const TwoBody r =
            run_bodies(pair_bodies(v, off), false, law("hertz", tang, roll), tc / 2000, 40000);
        ASSERT_TRUE(r.all_finite);
        ASSERT_TRUE(r.separated);
        EXPECT_LE(r.max_newton3, 1e-15);
        if (std::string(roll) == "off") {
          EXPECT_LE(r.max_torque_asym, 1e-13);
        }
        EXPECT_LE((r.mom1 - r.mom0).norm(),
                  1e-12 * r.mom0.norm() + 1e-12 * sphere_mass(kRSmall) * v);
        EXPECT_LE(r.max_ft_over_mufn, 1 + 1e-12);
        EXPECT_LE(r.ke1, r.ke0 * (1 + 1e-6));
        std::printf(
            "[ hard ] size ratio 3 Hertz oblique %s rolling %s offset %.1f: KE after/before "
            "= %.6f, max |ft|/(mu fn) = %.4f\n",
            tang, roll, off, r.ke1 / r.ke0, r.max_ft_over_mufn);
      }
}

// Thornton-Ning head-on, size ratio 3: the pair's coefficient of restitution against the
// analytic eq. 44 with this pair's R* and m* (V_y = 0.93 m/s here): a direct integration
// reproduces it to ~1e-3; bound 5e-3. V = 5 and 20 m/s (r = V_y/V = 0.19, 0.047).
TEST(HardSizeRatio3, ThorntonNingHeadOnPairRestitution) {
  const PairCase pc = small_large();
  const Real vy = dem::NormalThorntonNing::yield_velocity(pc.e_star, kYield, pc.r_star, pc.m_star);
  for (Real vrel : {5.0, 20.0}) {
    SCOPED_TRACE(vrel);
    const Real v = vrel / 1.5;
    const Real tc = hertz_tc(pc.e_star, pc.r_star, pc.m_star, vrel);
    const TwoBody r =
        run_bodies(pair_bodies(v, 0.0), false, law("thornton_ning", "off"), tc / 4000, 100000);
    ASSERT_TRUE(r.all_finite);
    ASSERT_TRUE(r.separated);
    EXPECT_LE(r.max_newton3, 1e-15);
    const Real e = -(r.v_after[0].x() - r.v_after[1].x()) / vrel;
    const Real e_ref = dem::NormalThorntonNing::restitution(vy / vrel);
    EXPECT_NEAR(e, e_ref, 5e-3);
    EXPECT_LE((r.mom1 - r.mom0).norm(), 1e-12 * r.mom0.norm() + 1e-12 * sphere_mass(kRSmall) * v);
    std::printf(
        "[ hard ] size ratio 3 Thornton-Ning head-on V = %g m/s (V_y = %.3f): e = %.5f, "
        "eq. 44: %.5f, delta_max/R* = %.3f\n",
        vrel, vy, e, e_ref, r.delta_max / pc.r_star);
  }
}

// Thornton-Ning oblique with every other law on (Mindlin, rolling, bridge): symmetric,
// finite, within the friction cap, and dissipative.
TEST(HardSizeRatio3, ThorntonNingObliquePairAllLaws) {
  const PairCase pc = small_large();
  const Real v = 4.0;
  const Real tc = hertz_tc(pc.e_star, pc.r_star, pc.m_star, 1.5 * v);
  for (const char* tang : {"mindlin_deresiewicz", "mindlin_incremental"})
    for (Real off : {0.3, 0.8}) {
      SCOPED_TRACE(fmt::format("{} offset {}", tang, off));
      const TwoBody r =
          run_bodies(pair_bodies(v, off), false,
                     law("thornton_ning", tang, "constant_torque", "pendular"), tc / 4000, 100000);
      ASSERT_TRUE(r.all_finite);
      ASSERT_TRUE(r.separated);
      EXPECT_LE(r.max_newton3, 1e-15);
      EXPECT_LE(r.max_ft_over_mufn, 1 + 1e-12);
      EXPECT_LT(r.ke1, r.ke0);
    }
}

/// One sphere of radius r falling on the bottom punch at speed v, angle `angle` from the
/// normal, no gravity.
std::vector<Body> wall_body(Real r, Real v, Real angle) {
  return {Body{r, Vec3(0, 0, r + 1e-9), Vec3(v * std::sin(angle), 0, -v * std::cos(angle))}};
}

// Each sphere (25 and 75 um) on a wall (R* = R, m* = m, E* of two ore bodies): elastic
// Hertz head-on rebounds at the impact speed to 1e-6 in energy; Thornton-Ning matches eq.
// 44 to 5e-3; oblique impacts (30 and 60 deg) with Mindlin and rolling stay finite, within
// mu_w fn, and do not create energy.
TEST(HardSizeRatio3, EachSphereOnAWall) {
  const Real e_star = dem::mix(kOre, kOre, 0, 1).e_star;
  for (Real r : {kRSmall, kRLarge}) {
    SCOPED_TRACE(r);
    const Real m = sphere_mass(r);
    const Real v = 1.0;
    const Real tc = hertz_tc(e_star, r, m, v);
    {
      const TwoBody h = run_bodies(wall_body(r, v, 0), true, law("hertz", "off"), tc / 2000, 20000);
      ASSERT_TRUE(h.all_finite && h.separated);
      EXPECT_NEAR(h.ke1 / h.ke0, 1.0, 1e-6);
      EXPECT_EQ(h.v_after[0].x(), 0.0);
      EXPECT_GT(h.v_after[0].z(), 0.0);
    }
    for (Real vt : {5.0, 20.0}) {
      const Real tc2 = hertz_tc(e_star, r, m, vt);
      const TwoBody t =
          run_bodies(wall_body(r, vt, 0), true, law("thornton_ning", "off"), tc2 / 4000, 100000);
      ASSERT_TRUE(t.all_finite && t.separated);
      const Real e = t.v_after[0].z() / vt;
      const Real e_ref = dem::NormalThorntonNing::restitution(
          dem::NormalThorntonNing::yield_velocity(e_star, kYield, r, m) / vt);
      EXPECT_NEAR(e, e_ref, 5e-3) << "V = " << vt;
      std::printf(
          "[ hard ] R = %g um on a wall, Thornton-Ning V = %g m/s: e = %.5f, eq. 44: %.5f\n",
          r * 1e6, vt, e, e_ref);
    }
    for (const char* normal : {"hertz", "thornton_ning"})
      for (Real angle : {0.5236, 1.0472}) {
        SCOPED_TRACE(fmt::format("{} angle {}", normal, angle));
        const TwoBody o =
            run_bodies(wall_body(r, 2.0, angle), true,
                       law(normal, "mindlin_incremental", "constant_torque"), tc / 4000, 100000);
        ASSERT_TRUE(o.all_finite && o.separated);
        EXPECT_LE(o.max_ft_over_mufn, 1 + 1e-12);
        EXPECT_LE(o.ke1, o.ke0 * (1 + 1e-6));
        EXPECT_GT(o.v_after[0].z(), 0.0);
      }
  }
}

// A bidisperse mix (40 spheres of 75 um, 160 of 25 um; by volume 87 % large) from a file,
// compacted with Thornton-Ning + Mindlin to packing 0.72: no instability, target reached,
// everything finite, inside the die, contact forces within the law's bounds, and many
// small-large contacts carrying load.
TEST(HardSizeRatio3, BidisperseCompactionRunsStably) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("dem_hard_bidisperse_{}", ::getpid());
  std::filesystem::create_directories(dir);
  const Real rd = 0.15e-3;
  {
    dem::Rng rng(2024);
    std::vector<Vec3> xs;
    std::vector<Real> rs;
    const Real height = 0.42e-3;
    for (int k = 0; k < 200; ++k) {
      const Real r = k < 40 ? kRLarge : kRSmall;
      for (int tries = 0;; ++tries) {
        ASSERT_LT(tries, 200000) << "cannot place particle " << k;
        const Real rho = (rd - r - 1e-7) * std::sqrt(rng.uniform());
        const Real th = 2 * dem::kPi * rng.uniform();
        const Vec3 x(rho * std::cos(th), rho * std::sin(th),
                     r + 1e-7 + (height - 2 * r) * rng.uniform());
        bool ok = true;
        for (std::size_t q = 0; q < xs.size() && ok; ++q)
          ok = (x - xs[q]).norm() > r + rs[q] + 1e-7;
        if (ok) {
          xs.push_back(x);
          rs.push_back(r);
          break;
        }
      }
    }
    std::ofstream f(dir / "bidisperse.txt");
    for (std::size_t k = 0; k < xs.size(); ++k)
      f << fmt::format("{} {:.17g} {:.17g} {:.17g} {:.17g}\n", k, xs[k].x(), xs[k].y(), xs[k].z(),
                       2 * rs[k]);
  }
  const std::string text = R"(particles:
  from_file: bidisperse.txt
  diameter_min: 25.0e-6
  diameter_max: 75.0e-6
  density: 5170.0
  youngs_modulus: 9.0e9
  poisson_ratio: 0.29
die:
  diameter: 0.3e-3
contact:
  normal: thornton_ning
  yield_pressure: 300.0e6
  tangential: mindlin_deresiewicz
time_step:
  fraction: 0.2
output:
  every: 50
stages:
  - type: compact
    velocity: 2.0e-4
    mass_scaling: 1.0e8
    target_packing: 0.72
    snapshot_packings: [0.6, 0.66]
)";
  const SceneRun run = run_scene(text, (dir / "scene.yaml").string());
  std::filesystem::remove_all(dir);
  const dem::StageRecord& c = stage(run.rec, "compact");
  EXPECT_EQ(c.str_attrs.at("stop_reason"), "target_packing");
  check_series_finite(c);
  EXPECT_LT(col(c, "energy_ratio").back(), 1e-2);
  ASSERT_GE(run.rec.snapshots.size(), 3u);
  SnapStats last;
  for (const auto& s : run.rec.snapshots) {
    last = check_snapshot(s, run.die_radius, true, run.reach);
    print_stats("bidisperse", s, last);
  }
  EXPECT_GT(last.mixed_pairs, 50u);
  std::printf(
      "[ hard ] bidisperse: %zu small-large contacts, p_top %.2f MPa at packing %.4f, "
      "final KE/EE %.3g, %.0f steps, %.2f s wall\n",
      last.mixed_pairs, col(c, "pressure_top").back() / 1e6, col(c, "packing").back(),
      col(c, "energy_ratio").back(), c.num_attrs.at("steps"), run.wall_s);
}

// =====================================================================================
// 3. Mass scaling 1e10
// =====================================================================================

// The deep-plastic scene at the paper's mass scaling 1e10 (dt = 7.8e-4 s): the punch is
// 10x slower than at 1e8 (2e-5 m/s), which keeps the inertial number, ~ v sqrt(s), the
// same. The compaction reaches its target, the fill velocities are carried over (scaled
// by 1e-5), inertial_number and energy_ratio are finite wherever defined, and the run is
// as quasi-static as at 1e8 (I < 1e-2, KE/EE < 1e-2 at packing >= 0.65).
TEST(HardMassScaling, PaperValue1e10CompactsToTarget) {
  const SceneRun run = run_scene(deep_scene(0.2, 2e-5, 1e10, 0.72));
  const dem::StageRecord& c = stage(run.rec, "compact");
  EXPECT_EQ(c.str_attrs.at("stop_reason"), "target_packing");
  EXPECT_EQ(c.num_attrs.at("mass_scaling"), 1e10);
  const dem::StageRecord& f = stage(run.rec, "fill");
  EXPECT_NEAR(c.num_attrs.at("dt") / f.num_attrs.at("dt"), 1e5, 1e-6 * 1e5);
  check_series_finite(f);
  check_series_finite(c);
  long defined = 0;
  for (double x : col(c, "inertial_number")) defined += std::isfinite(x);
  EXPECT_GT(defined, long(c.ts.rows() / 2));
  EXPECT_LT(max_over(c, "inertial_number", 0.65), 1e-2);
  EXPECT_LT(max_over(c, "energy_ratio", 0.65), 1e-2);
  for (const auto& s : run.rec.snapshots) {
    const SnapStats st = check_snapshot(s, run.die_radius, true, run.reach);
    if (s.label == "compact_end") print_stats("s=1e10", s, st);
  }
  std::printf(
      "[ hard ] mass scaling 1e10: dt %.3g s, %.0f steps, max I %.3g, max KE/EE %.3g "
      "(packing >= 0.65), %.2f s wall\n",
      c.num_attrs.at("dt"), c.num_attrs.at("steps"), max_over(c, "inertial_number", 0.65),
      max_over(c, "energy_ratio", 0.65), run.wall_s);
}

// =====================================================================================
// 4. Time-step fraction at and beyond the stable limit
// =====================================================================================

// Fractions 0.9 and 1.0 of dt_crit run the deep-plastic compaction to its target without
// an InstabilityError, with everything finite and inside the die.
// NOT converged, though: p_top at packing 0.75 is 33.9 MPa (0.9) and 31.4 MPa (1.0) against
// 49-51 MPa at fractions 0.1-0.6 (0.8: 38.6). The tangential-rotational mode of the Mindlin
// contacts is unstable there and saturates at sliding, below the InstabilityError detector:
// see the DISABLED_ tests after the next ones, and the report.
TEST(HardTimeStep, FractionsAtTheLimitRunStably) {
  for (Real fr : {0.9, 1.0}) {
    SCOPED_TRACE(fr);
    SceneRun run;
    ASSERT_NO_THROW(run = run_scene(deep_scene(fr, 2e-4, 1e8, 0.75)));
    const dem::StageRecord& c = stage(run.rec, "compact");
    EXPECT_EQ(c.str_attrs.at("stop_reason"), "target_packing");
    EXPECT_EQ(c.num_attrs.at("dt_fraction"), fr);
    check_series_finite(c);
    for (const auto& s : run.rec.snapshots) {
      const SnapStats st = check_snapshot(s, run.die_radius, true, run.reach);
      if (s.label == "compact_end") print_stats(fr == 1.0 ? "frac 1.0" : "frac 0.9", s, st);
    }
    std::printf("[ hard ] fraction %.1f: %.0f steps, p_top %.2f MPa at packing %.4f, %.2f s wall\n",
                fr, c.num_attrs.at("steps"), col(c, "pressure_top").back() / 1e6,
                col(c, "packing").back(), run.wall_s);
  }
}

// A fraction above 1 is refused when the scene is read, naming the key and the limit.
TEST(HardTimeStep, FractionAboveOneRefusedNamingTheLimit) {
  try {
    dem::parse_scene(deep_scene(1.5, 2e-4, 1e8, 0.75), "frac.yaml");
    FAIL() << "fraction 1.5 was accepted";
  } catch (const dem::SceneError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("time_step.fraction"), std::string::npos) << m;
    EXPECT_NE(m.find("1.5"), std::string::npos) << m;
    EXPECT_NE(m.find("dt_crit"), std::string::npos) << m;
    EXPECT_NE(m.find("unsafe_override"), std::string::npos) << m;
  }
}

// With the unsafe override a fraction of 50 is accepted and the run stops with an
// InstabilityError naming the particle, the step and the offending quantity (the distance
// moved in one step against the radius, |v|, |F|) instead of returning garbage.
TEST(HardTimeStep, FarTooLargeStepWithOverrideStopsWithDiagnostic) {
  const std::string text = deep_scene(50, 2e-4, 1e8, 0.75, "  unsafe_override: true\n");
  dem::Scene sc;
  ASSERT_NO_THROW(sc = dem::parse_scene(text, "unsafe.yaml"));
  EXPECT_EQ(sc.dt_fraction, 50);
  SingleThread one;
  dem::Simulation sim(sc);
  try {
    sim.run();
    FAIL() << "a step 50x the critical one ran to the end";
  } catch (const dem::InstabilityError& e) {
    const std::string m = e.what();
    std::printf("[ hard ] fraction 50: %s\n", m.c_str());
    EXPECT_NE(m.find("particle id"), std::string::npos) << m;
    EXPECT_NE(m.find("at step"), std::string::npos) << m;
    EXPECT_NE(m.find("moved"), std::string::npos) << m;
    EXPECT_NE(m.find("|v|"), std::string::npos) << m;
    EXPECT_EQ(m.find("nan"), std::string::npos) << "stopped only once values were NaN: " << m;
  }
}

// The tangential-rotational mode of a Mindlin contact. For a sphere on a plane (and for a
// pair, with m*), the sliding displacement obeys xi'' = -k_t (1/m + R^2/I) xi = -3.5 k_t/m xi,
// k_t = 8 G* a = 0.83 k_n (nu = 0.29): omega_t = 1.70 omega_n. dt_crit = sqrt(m*/k_n) at
// delta = max_overlap_ratio R* (0.05) counts only the normal mode, so velocity Verlet
// (stable for omega dt < 2) keeps this mode stable at fraction 1 only while
// 1.70 (delta/0.05 R*)^{1/4} < 2, i.e. delta < 0.096 R*. Setup: a 25 um sphere resting on
// the bottom punch at static overlap delta0 (gravity set so), Hertz + Mindlin, perturbed by
// a 1e-6 m/s tangential velocity; returns the largest tangential speed over 4000 steps.
Real resting_sphere_tangential_response(Real delta0_over_r, Real fraction, const char* tangential) {
  SingleThread one;
  const dem::InteractionSpec pp = dem::mix(kOre, kOre, kMuPP, 1.0),
                             pw = dem::mix(kOre, kOre, kMuPW, 1.0);
  const dem::CriticalStep cs = dem::critical_step(kOre, kRSmall, kRLarge, 1.0, pp, pw, 0.05);
  dem::System sys;
  sys.particle = kOre;
  sys.p.resize(1);
  sys.p.id[0] = 0;
  sys.p.r[0] = kRSmall;
  const Real d0 = delta0_over_r * kRSmall;
  sys.p.x[0] = Vec3(0, 0, kRSmall - d0);
  sys.p.v[0] = Vec3(1e-6, 0, 0);
  sys.p.set_mass(kOre.density, 1.0);
  for (bool& a : sys.walls.active) a = false;
  sys.walls.active[dem::Walls::kBottom] = true;
  const Real fn = 4.0 / 3.0 * pw.e_star * std::sqrt(kRSmall) * std::pow(d0, 1.5);
  sys.gravity = Vec3(0, 0, -fn / sys.p.m[0]);  // static at delta0
  auto eng = dem::make_engine(law("hertz", tangential), pp, pw, 0.5 * kRSmall, 0.0);
  const Real dt = fraction * cs.dt_crit;
  eng->prime(sys, dt);
  Real vmax = 0;
  for (int s = 0; s < 4000; ++s) {
    eng->step(sys, dt);
    vmax = std::max(vmax, std::abs(sys.p.v[0].x()));
  }
  return vmax;
}

// At the overlap where dt_crit is evaluated (0.05 R), fractions up to 1 keep the
// tangential-rotational mode stable (omega_t dt = 1.70 at fraction 1): the perturbation
// stays at its size (measured max 1.10e-6 m/s from 1e-6).
TEST(HardTimeStep, TangentialModeStableAtTheReferenceOverlap) {
  for (const char* tang : {"mindlin_deresiewicz", "mindlin_incremental"})
    for (Real fr : {0.5, 0.9, 1.0}) {
      SCOPED_TRACE(fmt::format("{} fraction {}", tang, fr));
      EXPECT_LT(resting_sphere_tangential_response(0.05, fr, tang), 2e-6);
    }
}

// FAILS (solver finding, see the report): at delta0 = 0.2 R, an overlap the compaction of
// test 1 exceeds in about half its contacts (median 0.3 R*), fraction 1.0 gives
// omega_t dt = 2.41 and the 1e-6 m/s perturbation grows to ~1.2-1.6 m/s (gross sliding after
// ~13 steps); fraction 0.5 stays at 1.1e-6. No InstabilityError: sliding friction bounds the
// growth, far below the detector's 0.2 R per step.
TEST(HardTimeStep, TangentialModeStableAtFractionOneAtCompactionOverlaps) {
  for (const char* tang : {"mindlin_deresiewicz", "mindlin_incremental"}) {
    SCOPED_TRACE(tang);
    EXPECT_LT(resting_sphere_tangential_response(0.2, 0.5, tang), 2e-6);
    EXPECT_LT(resting_sphere_tangential_response(0.2, 1.0, tang), 2e-6);
  }
}

// FAILS (solver finding): the deep-plastic compaction's punch pressure at packing 0.75
// depends on the fraction beyond the run-to-run spread once the tangential modes go unstable:
// 49.8 MPa at 0.2 and 31.4 MPa at 1.0 (-37 %); without rolling resistance -9 %. Bound 10 %.
TEST(HardTimeStep, CompactionConvergedAtFractionOne) {
  const SceneRun a = run_scene(deep_scene(0.2, 2e-4, 1e8, 0.75));
  const SceneRun b = run_scene(deep_scene(1.0, 2e-4, 1e8, 0.75));
  const Real pa = col(stage(a.rec, "compact"), "pressure_top").back();
  const Real pb = col(stage(b.rec, "compact"), "pressure_top").back();
  EXPECT_NEAR(pb / pa, 1.0, 0.10) << pa << " Pa at fraction 0.2, " << pb << " Pa at 1.0";
}

// =====================================================================================
// 5. Zero cases
// =====================================================================================

// Every combination of laws, on one geometry, must return finite forces and torques.
using LawTN = dem::ContactLaw<dem::NormalThorntonNing, dem::TangentialMindlinPaper,
                              dem::RollingConstantTorque, dem::CapillaryPendular>;
using LawTNInc = dem::ContactLaw<dem::NormalThorntonNing, dem::TangentialMindlinIncremental,
                                 dem::RollingEpsd, dem::CapillaryPendular>;
using LawHertz = dem::ContactLaw<dem::NormalHertz, dem::TangentialMindlinPaper, dem::RollingEpsd,
                                 dem::CapillaryPendular>;
using LawHertzInc = dem::ContactLaw<dem::NormalHertz, dem::TangentialMindlinIncremental,
                                    dem::RollingConstantTorque, dem::BridgeOff>;

bool finite(const dem::PairForce& f) {
  return finite(f.f) && finite(f.ti) && finite(f.tj) && finite(f.arm) && finite(f.mi) &&
         finite(f.mj) && std::isfinite(f.fn) && std::isfinite(f.ft) && std::isfinite(f.energy);
}

// Dyadic radii (ratio 3): their sums and differences are exact, so a gap can be exactly 0.
constexpr Real kRa = 3.0 / 262144.0;  // 11.4 um
constexpr Real kRb = 9.0 / 262144.0;  // 34.3 um

/// Pair geometry: i at the origin, j at distance `dist` along x.
dem::ContactGeometry pair_geom(Real dist, const Vec3& vi = Vec3::Zero(),
                               const Vec3& vj = Vec3::Zero(), const Vec3& wi = Vec3::Zero(),
                               const Vec3& wj = Vec3::Zero()) {
  return dem::sphere_sphere(
      Vec3::Zero(), Vec3(dist, 0, 0), kRa, kRb, vi, vj, wi, wj,
      sphere_mass(kRa) * sphere_mass(kRb) / (sphere_mass(kRa) + sphere_mass(kRb)));
}

// Two spheres in exact head-on contact with no tangential relative velocity: the
// sliding velocity is exactly zero, and the tangential force, its stored displacement and
// the torques are exactly zero in both Mindlin forms, at the first step of the contact
// (zero stored displacement) and with no normal force (xi and fn both zero: 0/0 guarded).
TEST(HardZero, ZeroTangentialDisplacement) {
  const dem::ContactGeometry g = pair_geom(kRa + kRb - 1e-7, Vec3(0.3, 0, 0), Vec3(-0.1, 0, 0));
  ASSERT_EQ(g.vt, Vec3::Zero());
  ASSERT_GT(g.delta, 0);
  dem::NormalResult nr{1e-3, std::sqrt(g.r_star * g.delta), 0};
  const auto tp = dem::TangentialParams::make(full_spec(false));
  for (Real fn : {1e-3, 0.0}) {
    nr.fn = fn;
    dem::TangentialMindlinPaper::History hp;
    const Vec3 fp = dem::TangentialMindlinPaper::eval(g, tp, hp, nr, 1e-9);
    EXPECT_EQ(fp, Vec3::Zero());
    EXPECT_EQ(hp.xi, Vec3::Zero());
    dem::TangentialMindlinIncremental::History hi;
    const Vec3 fi = dem::TangentialMindlinIncremental::eval(g, tp, hi, nr, 1e-9);
    EXPECT_EQ(fi, Vec3::Zero());
    EXPECT_EQ(hi.ft, Vec3::Zero());
  }
  // tiny stored displacements, down to subnormal squares and below: finite, never NaN
  for (Real len : {1e-150, 1e-158, 1e-170, 1e-300, 0.0}) {
    nr.fn = 1e-3;
    dem::TangentialMindlinPaper::History hp;
    hp.xi = Vec3(0, len, 0);
    const Vec3 fp = dem::TangentialMindlinPaper::eval(g, tp, hp, nr, 1e-9);
    EXPECT_TRUE(finite(fp) && finite(hp.xi)) << len;
    EXPECT_LE(fp.norm(), kMuPP * nr.fn) << len;
    dem::TangentialMindlinIncremental::History hi;
    hi.ft = Vec3(0, len, 0);
    const Vec3 fi = dem::TangentialMindlinIncremental::eval(g, tp, hi, nr, 1e-9);
    EXPECT_TRUE(finite(fi) && finite(hi.ft)) << len;
  }
  // the composed laws: torque exactly zero
  {
    LawTN::History h;
    const dem::PairForce f = LawTN::eval(g, LawTN::make(full_spec(false)), h, 1e-9);
    EXPECT_TRUE(finite(f));
    EXPECT_EQ(f.ft, 0.0);
    EXPECT_EQ(f.ti, Vec3::Zero());
    EXPECT_EQ(f.tj, Vec3::Zero());
    EXPECT_EQ(f.f.y(), 0.0);
    EXPECT_EQ(f.f.z(), 0.0);
  }
  // on the Engine: a head-on size-ratio-3 collision with every law on stays on the x axis
  // with no spin at all, every step
  for (const char* tang : {"mindlin_deresiewicz", "mindlin_incremental"}) {
    SCOPED_TRACE(tang);
    const PairCase pc = small_large();
    const Real tc = hertz_tc(pc.e_star, pc.r_star, pc.m_star, 1.5);
    const TwoBody r =
        run_bodies(pair_bodies(1.0, 0.0), false,
                   law("thornton_ning", tang, "constant_torque", "pendular"), tc / 2000, 200000);
    ASSERT_TRUE(r.all_finite);
    EXPECT_TRUE(r.touched);
    EXPECT_EQ(r.max_ft_over_mufn, 0.0);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(r.w_after[k], Vec3::Zero());
      EXPECT_EQ(r.v_after[k].y(), 0.0);
      EXPECT_EQ(r.v_after[k].z(), 0.0);
    }
  }
}

// Rolling laws with omega = 0 exactly: no moment (constant torque: w/|w| is 0/0 without the
// guard), the particle-level cap with |w| = 0 returns a finite zero whatever the summed
// moment; tiny spins stay finite, within mu_r R fn while |w|^2 is a normal number, and
// capped at I |w| / dt. (For 1.5e-162 < |w| < 3e-162 rad/s, |w|^2 is subnormal and w/|w|
// is off by up to +-30 %, so the contact moment may exceed mu_r R fn by that much before
// the cap; the cap then limits it to I |w|/dt ~ 1e-162 N m: harmless, checked finite only.)
TEST(HardZero, ZeroSpinRolling) {
  const dem::ContactGeometry g = pair_geom(kRa + kRb - 1e-7);
  const dem::NormalResult nr{1e-3, std::sqrt(g.r_star * g.delta), 0};
  const auto rp = dem::RollingParams::make(full_spec(false));
  const Real inv_I = 1.0 / (0.4 * sphere_mass(kRa) * kRa * kRa);
  {
    dem::RollingConstantTorque::History h;
    const auto m = dem::RollingConstantTorque::eval(g, rp, h, nr, 1e-9);
    EXPECT_EQ(m.mi, Vec3::Zero());
    EXPECT_EQ(m.mj, Vec3::Zero());
    for (const Vec3& sum : {Vec3(0, 0, 0), Vec3(1e-9, -2e-9, 3e-9)}) {
      const Vec3 lim = dem::RollingConstantTorque::limit(sum, Vec3::Zero(), inv_I, 1e-9);
      EXPECT_TRUE(finite(lim));
      EXPECT_EQ(lim, Vec3::Zero());
    }
    dem::RollingEpsd::History he;
    const auto me = dem::RollingEpsd::eval(g, rp, he, nr, 1e-9);
    EXPECT_EQ(me.mi, Vec3::Zero());
    EXPECT_EQ(me.mj, Vec3::Zero());
    // EPSD with no normal force and a stored moment: capped to zero, not 0/0
    he.m = Vec3(1e-12, 0, 0);
    const auto m0 = dem::RollingEpsd::eval(g, rp, he, dem::NormalResult{0, 0, 0}, 1e-9);
    EXPECT_TRUE(finite(m0.mi) && finite(he.m));
    EXPECT_EQ(m0.mi, Vec3::Zero());
  }
  for (Real w : {1e-100, 1e-150, 1e-154, 2.7e-162, 1e-170, 1e-300}) {
    const dem::ContactGeometry gw =
        pair_geom(kRa + kRb - 1e-7, Vec3::Zero(), Vec3::Zero(), Vec3(0, w, 0), Vec3(0, 0, w));
    dem::RollingConstantTorque::History h;
    const auto m = dem::RollingConstantTorque::eval(gw, rp, h, nr, 1e-9);
    EXPECT_TRUE(finite(m.mi) && finite(m.mj)) << w;
    // components, not norm(): the norm of a ~1e-162 vector squares into subnormals
    if (w * w >= 2.3e-308) {
      EXPECT_LE(std::abs(m.mi.y()), 0.2 * kRa * nr.fn * (1 + 1e-12)) << w;
      EXPECT_LE(std::abs(m.mj.z()), 0.2 * kRb * nr.fn * (1 + 1e-12)) << w;
    }
    const Vec3 lim = dem::RollingConstantTorque::limit(m.mi, gw.wi, inv_I, 1e-9);
    EXPECT_TRUE(finite(lim)) << w;
    EXPECT_LE(std::abs(lim.y()), w / (inv_I * 1e-9) * (1 + 1e-12)) << w;
    EXPECT_EQ(lim.x(), 0.0);
    EXPECT_EQ(lim.z(), 0.0);
  }
  // the composed law at rest in contact: no torque
  LawTN::History h;
  const dem::PairForce f = LawTN::eval(g, LawTN::make(full_spec(false)), h, 1e-9);
  EXPECT_TRUE(finite(f));
  EXPECT_EQ(f.ti, Vec3::Zero());
  EXPECT_EQ(f.tj, Vec3::Zero());
  // on the Engine: a sphere resting on the bottom punch under gravity with every law on
  // (constant torque, then EPSD) never starts to spin or slide
  for (const char* roll : {"constant_torque", "epsd"}) {
    SCOPED_TRACE(roll);
    SingleThread one;
    dem::System sys;
    sys.particle = kOre;
    sys.p.resize(1);
    sys.p.id[0] = 0;
    sys.p.r[0] = kRa;
    sys.p.x[0] = Vec3(0, 0, kRa - 1e-9);
    sys.p.set_mass(kOre.density, 1.0);
    for (bool& a : sys.walls.active) a = false;
    sys.walls.active[dem::Walls::kBottom] = true;
    sys.gravity = Vec3(0, 0, -9.81e3);
    const dem::CriticalStep cs =
        dem::critical_step(kOre, kRa, kRa, 1.0, full_spec(false), full_spec(true), 0.05);
    auto eng = dem::make_engine(law("thornton_ning", "mindlin_deresiewicz", roll, "pendular"),
                                full_spec(false), full_spec(true), 0.5 * kRa, bridge_reach(kRb));
    eng->prime(sys, 0.2 * cs.dt_crit);
    for (int s = 0; s < 20000; ++s) {
      eng->step(sys, 0.2 * cs.dt_crit);
      ASSERT_TRUE(finite(sys.p.x[0]) && finite(sys.p.v[0]) && finite(sys.p.f[0]) &&
                  finite(sys.p.t[0]))
          << "step " << s;
    }
    EXPECT_EQ(sys.p.w[0], Vec3::Zero());
    EXPECT_EQ(sys.p.t[0], Vec3::Zero());
    EXPECT_EQ(sys.p.x[0].x(), 0.0);
    EXPECT_EQ(sys.p.x[0].y(), 0.0);
    EXPECT_LT(sys.p.x[0].z(), kRa);  // it sits in the punch face (weight + bridge)
  }
}

// Two spheres exactly touching (delta = 0 exactly), with bridges on and off; and a sphere
// exactly touching a punch and the die wall. The laws at delta = 0 give exactly zero
// contact force (the engine treats delta = 0 as apart); an existing bridge at S = 0 pulls
// with its S_min-clamped force, finite. On the Engine the touching pair at rest stays at
// rest with zero forces (a bridge forms only on overlap); the sphere touching a punch with
// gravity on falls into contact and every force stays finite.
TEST(HardZero, ZeroGap) {
  const dem::ContactGeometry g = pair_geom(kRa + kRb);
  ASSERT_EQ(g.delta, 0.0);
  {  // every composed law, called directly at delta = 0
    LawTN::History h1;
    LawTNInc::History h2;
    LawHertz::History h3;
    LawHertzInc::History h4;
    const dem::PairForce f1 = LawTN::eval(g, LawTN::make(full_spec(false)), h1, 1e-9);
    const dem::PairForce f2 = LawTNInc::eval(g, LawTNInc::make(full_spec(false)), h2, 1e-9);
    const dem::PairForce f3 = LawHertz::eval(g, LawHertz::make(full_spec(false)), h3, 1e-9);
    const dem::PairForce f4 = LawHertzInc::eval(g, LawHertzInc::make(full_spec(false)), h4, 1e-9);
    for (const dem::PairForce* f : {&f1, &f2, &f3, &f4}) {
      EXPECT_TRUE(finite(*f));
      EXPECT_EQ(f->fn, 0.0);
      EXPECT_EQ(f->ft, 0.0);
      EXPECT_EQ(f->f, Vec3::Zero());  // and no bridge formed at delta = 0
    }
  }
  {  // bridges: none yet -> nothing; an existing one at S = 0 -> the S_min force
    const auto p = LawTN::make(full_spec(false));
    LawTN::History h;
    EXPECT_EQ(LawTN::eval_separated(g, p, h).f, Vec3::Zero());
    EXPECT_FALSE(LawTN::bridged(h));
    h.b.volume = dem::CapillaryPendular::bridge_volume(p.b, kRa, kRb, false);
    h.b.s_rup = dem::CapillaryPendular::rupture_gap(p.b, h.b.volume);
    const dem::PairForce f = LawTN::eval_separated(g, p, h);
    EXPECT_TRUE(finite(f));
    const Real rb = 2 * kRa * kRb / (kRa + kRb), smin = 1e-3 * 25e-6;
    const Real ref = 2 * dem::kPi * rb * 0.073 *
                     (1 - 1 / std::sqrt(1 + 2 * h.b.volume / (dem::kPi * rb * smin * smin)));
    EXPECT_NEAR(f.f.x(), ref, 1e-12 * ref);  // towards j (+x)
    EXPECT_EQ(f.ti, Vec3::Zero());
    // walls: S = 0 with an existing bridge, both wall forms
    for (bool exact : {false, true}) {
      dem::InteractionSpec ws = full_spec(true);
      ws.exact_wall_bridge = exact;
      const auto pw = LawTN::make(ws);
      const dem::ContactGeometry gw = dem::sphere_plane(
          0.0, true, Vec3(0, 0, kRa), kRa, Vec3::Zero(), Vec3::Zero(), 0.0, sphere_mass(kRa));
      ASSERT_EQ(gw.delta, 0.0);
      LawTN::History hw;
      EXPECT_EQ(LawTN::eval_separated(gw, pw, hw).f, Vec3::Zero());
      hw.b.volume = dem::CapillaryPendular::bridge_volume(pw.b, kRa, 0, true);
      hw.b.s_rup = dem::CapillaryPendular::rupture_gap(pw.b, hw.b.volume);
      const dem::PairForce fw = LawTN::eval_separated(gw, pw, hw);
      EXPECT_TRUE(finite(fw)) << exact;
      EXPECT_LT(fw.f.z(), 0.0) << exact;  // towards the punch below
    }
  }
  // die wall exactly touching
  {
    const Real rc = 1.0 / 4096;  // 244 um, exact
    const dem::ContactGeometry gd = dem::sphere_inner_cylinder(
        rc, Vec3(rc - kRa, 0, 1e-4), kRa, Vec3::Zero(), Vec3::Zero(), sphere_mass(kRa));
    ASSERT_EQ(gd.delta, 0.0);
    LawTN::History h;
    const dem::PairForce f = LawTN::eval(gd, LawTN::make(full_spec(true)), h, 1e-9);
    EXPECT_TRUE(finite(f));
    EXPECT_EQ(f.f, Vec3::Zero());
  }
  // Engine: touching pair at rest, no gravity, bridges off and on
  for (const char* bridge : {"off", "pendular"}) {
    SCOPED_TRACE(bridge);
    SingleThread one;
    dem::System sys;
    sys.particle = kOre;
    sys.p.resize(2);
    for (int k = 0; k < 2; ++k) sys.p.id[k] = k;
    sys.p.r[0] = kRa;
    sys.p.r[1] = kRb;
    sys.p.x[0] = Vec3(0, 0, 0);
    sys.p.x[1] = Vec3(kRa + kRb, 0, 0);
    sys.p.set_mass(kOre.density, 1.0);
    for (bool& a : sys.walls.active) a = false;
    auto eng =
        dem::make_engine(law("thornton_ning", "mindlin_deresiewicz", "constant_torque", bridge),
                         full_spec(false), full_spec(true), 0.5 * kRa, bridge_reach(kRb));
    eng->prime(sys, 1e-9);
    for (int s = 0; s < 1000; ++s) {
      eng->step(sys, 1e-9);
      for (int k = 0; k < 2; ++k) {
        ASSERT_EQ(sys.p.f[k], Vec3::Zero()) << "step " << s;
        ASSERT_EQ(sys.p.t[k], Vec3::Zero()) << "step " << s;
        ASSERT_EQ(sys.p.v[k], Vec3::Zero()) << "step " << s;
      }
    }
    EXPECT_EQ(sys.p.x[0], Vec3::Zero());
  }
  // Engine: a sphere exactly touching the bottom punch and the die wall, gravity on, every
  // law: falls into contact with the punch, finite throughout, never touches the die
  // (no radial force) and never spins (no tangential force). It does not come to rest:
  // elastic unloading below delta_max has no dissipation, so it oscillates on the punch.
  for (const char* bridge : {"off", "pendular"}) {
    SCOPED_TRACE(bridge);
    SingleThread one;
    const Real rc = 1.0 / 4096;
    dem::System sys;
    sys.particle = kOre;
    sys.p.resize(1);
    sys.p.id[0] = 0;
    sys.p.r[0] = kRa;
    sys.p.x[0] = Vec3(rc - kRa, 0, kRa);
    sys.p.set_mass(kOre.density, 1.0);
    for (bool& a : sys.walls.active) a = false;
    sys.walls.active[dem::Walls::kBottom] = true;
    sys.walls.active[dem::Walls::kDie] = true;
    sys.walls.die_radius = rc;
    sys.walls.bottom_z = 0;
    sys.gravity = Vec3(0, 0, -9.81e3);
    const dem::CriticalStep cs =
        dem::critical_step(kOre, kRa, kRa, 1.0, full_spec(false), full_spec(true), 0.05);
    const Real dt = 0.2 * cs.dt_crit;
    auto eng =
        dem::make_engine(law("thornton_ning", "mindlin_deresiewicz", "constant_torque", bridge),
                         full_spec(false), full_spec(true), 0.5 * kRa, bridge_reach(kRb));
    eng->prime(sys, dt);
    EXPECT_EQ(sys.p.f[0], sys.p.m[0] * sys.gravity);  // nothing but weight at zero gap
    for (int s = 0; s < 20000; ++s) {
      eng->step(sys, dt);
      ASSERT_TRUE(finite(sys.p.x[0]) && finite(sys.p.v[0]) && finite(sys.p.w[0]) &&
                  finite(sys.p.f[0]) && finite(sys.p.t[0]))
          << "step " << s;
    }
    EXPECT_LT(sys.p.x[0].z(), kRa);
    EXPECT_EQ(sys.p.x[0].x(), rc - kRa);
    EXPECT_EQ(sys.p.x[0].y(), 0.0);
    EXPECT_EQ(sys.p.w[0], Vec3::Zero());
  }
}

// Coincident centres: sphere_sphere gives the defined normal +z and the overlap R_i + R_j
// instead of 0/0, and every composed law returns finite forces and torques along it; on the
// Engine two coincident particles get finite, equal and opposite forces along z.
TEST(HardZero, CoincidentCentres) {
  const Vec3 x(1e-4, -2e-5, 3e-5);
  const std::vector<std::pair<Vec3, Vec3>> motions = {{Vec3::Zero(), Vec3::Zero()},
                                                      {Vec3(0.1, -0.2, 0.3), Vec3(1e3, 0, -2e3)}};
  for (const auto& [vi, wi] : motions) {
    const dem::ContactGeometry g =
        dem::sphere_sphere(x, x, kRa, kRb, vi, Vec3::Zero(), wi, Vec3::Zero(), sphere_mass(kRa));
    EXPECT_EQ(g.n, Vec3(0, 0, 1));
    EXPECT_EQ(g.delta, kRa + kRb);
    EXPECT_TRUE(finite(g.vc) && finite(g.vt) && std::isfinite(g.vn));
    LawTN::History h1;
    LawTNInc::History h2;
    LawHertz::History h3;
    LawHertzInc::History h4;
    const dem::PairForce f1 = LawTN::eval(g, LawTN::make(full_spec(false)), h1, 1e-9);
    const dem::PairForce f2 = LawTNInc::eval(g, LawTNInc::make(full_spec(false)), h2, 1e-9);
    const dem::PairForce f3 = LawHertz::eval(g, LawHertz::make(full_spec(false)), h3, 1e-9);
    const dem::PairForce f4 = LawHertzInc::eval(g, LawHertzInc::make(full_spec(false)), h4, 1e-9);
    for (const dem::PairForce* f : {&f1, &f2, &f3, &f4}) {
      EXPECT_TRUE(finite(*f));
      EXPECT_GT(f->fn, 0.0);
      EXPECT_LT(f->f.z(), 0.0);  // i pushed away from j along -n
    }
  }
  for (const char* normal : {"hertz", "thornton_ning"}) {
    SCOPED_TRACE(normal);
    SingleThread one;
    dem::System sys;
    sys.particle = kOre;
    sys.p.resize(2);
    for (int k = 0; k < 2; ++k) {
      sys.p.id[k] = k;
      sys.p.x[k] = x;
    }
    sys.p.r[0] = kRa;
    sys.p.r[1] = kRb;
    sys.p.set_mass(kOre.density, 1.0);
    for (bool& a : sys.walls.active) a = false;
    auto eng = dem::make_engine(law(normal, "mindlin_deresiewicz", "constant_torque", "pendular"),
                                full_spec(false), full_spec(true), 0.5 * kRa, bridge_reach(kRb));
    eng->prime(sys, 1e-10);
    for (int k = 0; k < 2; ++k) {
      EXPECT_TRUE(finite(sys.p.f[k]) && finite(sys.p.t[k])) << k;
      EXPECT_GT(sys.p.f[k].norm(), 0.0) << k;
      EXPECT_EQ(sys.p.f[k].x(), 0.0) << k;
      EXPECT_EQ(sys.p.f[k].y(), 0.0) << k;
    }
    EXPECT_EQ(sys.p.f[0] + sys.p.f[1], Vec3::Zero());
    const dem::Observables o = eng->observe(sys);
    EXPECT_TRUE(std::isfinite(o.elastic_energy) && std::isfinite(o.kinetic_energy));
    EXPECT_EQ(o.n_contacts, 1);
  }
}

}  // namespace
