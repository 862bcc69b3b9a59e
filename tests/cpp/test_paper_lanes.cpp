// The lane form of the paper's law between particles (simd/paper_kernels.cpp: Thornton-Ning +
// Mindlin in the paper's form + constant-torque rolling with its spring + pendular bridge), on
// every SIMD target this CPU runs, against the scalar law: the same bits for every output (the
// whole history, pair force, lever arm, both rolling moments, contact flag) on random touching
// pairs that cover every branch of each slot —
//  normal: virgin elastic loading, virgin loading past yield (the cube root), elastic
//          unloading on the yielded curve, unloading a contact that never yielded, a pair
//          inside its plastic dent (no force);
//  tangential: fresh (|xi| = 0), sticking, gross sliding, no normal force;
//  rolling: springs below and past their cap, on both sides;
//  bridge: one forming (the cube root), one held, one whose rupture gap is passed.
// Then the whole engine (bridge-law pair pass) on each target, 1 and 2 threads, against the
// scalar loops alone, through contacts that form, yield, unload and open, bridges that hold
// apart and rupture. Each test runs the paper's law and the same law with rolling off (its lane
// form without the rolling springs) and with EPSD rolling (one moment, turned with the contact);
// and the three dry (no bridge); and each of the six with the Hertz normal (Tsuji's dashpot for
// e = 0.5: damped, and clamped at zero where a barely touching pair separates fast) instead of
// Thornton-Ning, but Hertz + Mindlin alone (test_lanes.cpp); and the incremental Mindlin form
// (a stored force, capped at mu F_n) with either normal, each rolling slot, wet and dry.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <type_traits>
#include <vector>

#include "contact/lane_laws.hpp"
#include "integrate/engine.hpp"
#include "simd/dispatch.hpp"
#include "simd_targets.hpp"

namespace {

using dem::Index;
using dem::Real;
using dem::Vec3;
using dem::test::for_each_lane_target;
using Law = dem::ContactLaw<dem::NormalThorntonNing, dem::TangentialMindlinPaper, dem::RollingConstantTorque,
                            dem::CapillaryPendular>;
using LawNoRolling =
    dem::ContactLaw<dem::NormalThorntonNing, dem::TangentialMindlinPaper, dem::RollingOff, dem::CapillaryPendular>;
using LawEpsd =
    dem::ContactLaw<dem::NormalThorntonNing, dem::TangentialMindlinPaper, dem::RollingEpsd, dem::CapillaryPendular>;
template <class Rolling>
using DryLaw = dem::ContactLaw<dem::NormalThorntonNing, dem::TangentialMindlinPaper, Rolling, dem::BridgeOff>;
template <class Rolling, class Bridge = dem::CapillaryPendular>
using HertzLaw = dem::ContactLaw<dem::NormalHertz, dem::TangentialMindlinPaper, Rolling, Bridge>;
static_assert(dem::BridgeLaneKernel<Law>::kAvailable && dem::BridgeLaneKernel<LawNoRolling>::kAvailable &&
              dem::BridgeLaneKernel<LawEpsd>::kAvailable &&
              dem::BridgeLaneKernel<DryLaw<dem::RollingConstantTorque>>::kAvailable &&
              dem::BridgeLaneKernel<DryLaw<dem::RollingOff>>::kAvailable &&
              dem::BridgeLaneKernel<DryLaw<dem::RollingEpsd>>::kAvailable);
static_assert(dem::BridgeLaneKernel<HertzLaw<dem::RollingConstantTorque>>::kAvailable &&
              dem::BridgeLaneKernel<HertzLaw<dem::RollingOff>>::kAvailable &&
              dem::BridgeLaneKernel<HertzLaw<dem::RollingEpsd>>::kAvailable &&
              dem::BridgeLaneKernel<HertzLaw<dem::RollingConstantTorque, dem::BridgeOff>>::kAvailable &&
              dem::BridgeLaneKernel<HertzLaw<dem::RollingEpsd, dem::BridgeOff>>::kAvailable);
// Hertz + Mindlin alone has the other lane form, not both
static_assert(!dem::BridgeLaneKernel<HertzLaw<dem::RollingOff, dem::BridgeOff>>::kAvailable &&
              dem::LaneKernel<HertzLaw<dem::RollingOff, dem::BridgeOff>>::kAvailable);
template <class L>
constexpr bool kSprings = std::is_same_v<typename L::Rolling, dem::RollingConstantTorque>;
template <class L>
constexpr bool kHertz = std::is_same_v<typename L::Normal, dem::NormalHertz>;
template <class L>
constexpr bool kIncremental = std::is_same_v<typename L::Tangential, dem::TangentialMindlinIncremental>;
/// The tangential slot's stored vector: xi, or the incremental form's force.
template <class H>
auto& tvec(H& h) {
  if constexpr (requires { h.t.ft; })
    return h.t.ft;
  else
    return h.t.xi;
}
/// The incremental Mindlin form with normal N, rolling R and bridge B.
template <class N, class R, class B = dem::CapillaryPendular>
using IncrLaw = dem::ContactLaw<N, dem::TangentialMindlinIncremental, R, B>;
static_assert(dem::BridgeLaneKernel<IncrLaw<dem::NormalThorntonNing, dem::RollingConstantTorque>>::kAvailable &&
              dem::BridgeLaneKernel<IncrLaw<dem::NormalHertz, dem::RollingOff, dem::BridgeOff>>::kAvailable);
// no lane form for a law without a tangential slot
static_assert(!dem::BridgeLaneKernel<dem::ContactLaw<dem::NormalHertz, dem::TangentialOff>>::kAvailable &&
              !dem::LaneKernel<dem::ContactLaw<dem::NormalHertz, dem::TangentialOff>>::kAvailable);

bool same_bits(const void* a, const void* b, std::size_t n) { return std::memcmp(a, b, n) == 0; }

/// The paper's pair interaction (Table 1 values where the kernel's branches do not care).
dem::InteractionSpec paper_spec() {
  const dem::Material mat{5170, 9.0e9, 0.29};
  dem::InteractionSpec s = dem::mix(mat, mat, 0.3, 1.0);
  s.yield_pressure = 300e6;
  s.mu_roll = 0.2;
  s.roll_stiffness = 2.25;
  s.gamma_cos = 0.073;
  s.contact_angle = 0.0;
  s.liquid_fraction = 0.05;
  s.s_min = 25e-9;
  return s;
}

/// The paper's interaction; with the Hertz normal, Tsuji's dashpot for e = 0.5.
template <class L>
dem::InteractionSpec spec_of() {
  dem::InteractionSpec s = paper_spec();
  if constexpr (kHertz<L>) s.restitution = 0.5;
  return s;
}

template <class L>
struct Setup {
  dem::Particles p;
  dem::PairList list;
  std::vector<typename L::History> hist;
};

/// n_pairs disjoint pairs (2k, 2k+1), each slot's branch chosen per pair at random.
template <class L>
Setup<L> make_setup(std::mt19937_64& rng, int n_pairs, const typename L::Params& pp) {
  std::uniform_real_distribution<Real> u(0, 1);
  Setup<L> s;
  s.p.resize(2 * n_pairs);
  s.hist.resize(n_pairs);
  for (int k = 0; k < n_pairs; ++k) {
    const Index a = 2 * k, b = 2 * k + 1;
    const Real ra = 12.5e-6 + 25e-6 * u(rng), rb = 12.5e-6 + 25e-6 * u(rng);
    Real rs = ra * rb / (ra + rb), dy = 0.01 * rs;  // Hertz: an overlap of the same scale
    if constexpr (!kHertz<L>) dy = pp.n.c_y * rs;
    s.p.r[a] = ra;
    s.p.r[b] = rb;
    const Vec3 dir = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized();
    const int normal = int(u(rng) * 5);
    // 0, 1: virgin below / past yield; 2: unloading a yielded contact; 3: unloading, never
    // yielded; 4: inside the dent (Hertz: barely touching, separating fast: F_n clamped at zero)
    Real delta = normal == 0 ? dy * (0.05 + 0.9 * u(rng)) : dy * (1.5 + 20 * u(rng));
    if (kHertz<L> && normal == 4) delta = 1e-4 * dy;
    typename L::History& h = s.hist[k];
    if (!kHertz<L> && normal >= 2) {
      const Real dmax = delta * (1.05 + u(rng)), r_p = normal == 3 ? 0.0 : rs * (1.5 + 3 * u(rng));
      const Real d_p = normal == 4 ? delta * 1.01 : delta * (0.2 + 0.7 * u(rng));
      if constexpr (!kHertz<L>) h.n.delta_max = dmax, h.n.f_max = 1e-3, h.n.r_p = r_p, h.n.delta_p = d_p;
    }
    s.p.x[a] = Vec3(u(rng), u(rng), u(rng)) * 1e-3;
    s.p.x[b] = Vec3(s.p.x[a] + (ra + rb - delta) * dir);
    s.p.v[a] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 0.05;
    s.p.v[b] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 0.05;
    s.p.w[a] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 1e3;
    s.p.w[b] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 1e3;
    if (kHertz<L> && normal == 4) s.p.v[b] = s.p.v[a] + 2.0 * dir;  // separating at 2 m/s
    const Vec3 t = dir.unitOrthogonal();
    const Real f_scale = 4.0 / 3.0 * pp.n.e_star * std::sqrt(rs * delta) * delta;
    // the incremental form stores a force: sticking well below mu F_n, sliding far past it
    const Real t_scale = kIncremental<L> ? pp.t.mu * f_scale : delta;
    const int tangential = int(u(rng) * 3);
    if (tangential == 0 && normal < 2) {  // fresh and at rest: |xi| = 0
      s.p.v[b] = s.p.v[a];
      s.p.w[a].setZero();
      s.p.w[b].setZero();
    } else if (tangential == 1) {
      tvec(h) = 1e-6 * t_scale * t;  // sticking
    } else {
      tvec(h) = 10.0 * t_scale * t;  // far past xi_max (or mu F_n): sliding
    }
    const Real r1 = u(rng), r2 = u(rng), r3 = u(rng), r4 = u(rng), r5 = u(rng), r6 = u(rng), r7 = u(rng),
               r8 = u(rng);  // drawn with or without rolling: the other slots' branches stay the same
    if constexpr (kSprings<L>) {
      const Real cap_i = pp.r.mu_r * ra * f_scale;
      h.r.mi = (r1 < 0.5 ? 0.1 : 3.0) * cap_i * Vec3(r2 - 0.5, r3 - 0.5, r4 - 0.5);
      h.r.mj = (r5 < 0.5 ? 0.1 : 3.0) * cap_i * Vec3(r6 - 0.5, r7 - 0.5, r8 - 0.5);
    } else if constexpr (L::Rolling::kEnabled) {  // EPSD: one moment, off the plane a little
      const Real cap = pp.r.mu_r * rs * f_scale;
      h.r.m = (r1 < 0.5 ? 0.1 : 3.0) * cap * Vec3(r2 - 0.5, r3 - 0.5, r4 - 0.5) + 1e-3 * cap * (r5 - 0.5) * dir;
    }
    const int bridge = int(u(rng) * 3);  // 0: forms; 1: held; 2: rupture gap passed
    const Real r9 = u(rng);
    if constexpr (L::Bridge::kEnabled) {
      if (bridge > 0) {
        h.b.volume = dem::CapillaryPendular::bridge_volume(pp.b, ra, rb, false) * (0.5 + r9);
        h.b.s_rup = bridge == 1 ? dem::CapillaryPendular::rupture_gap(pp.b, h.b.volume) : -2 * delta;
      }
    }
    s.list.i.push_back(a);
    s.list.j.push_back(b);
    s.list.rsum.push_back(ra + rb);
    s.list.r_star.push_back(rs);
    const Real ma = 5170 * 4.0 / 3.0 * dem::kPi * ra * ra * ra, mb = 5170 * 4.0 / 3.0 * dem::kPi * rb * rb * rb;
    s.list.m_star.push_back(ma * mb / (ma + mb));
  }
  return s;
}

template <class L>
void check(std::uint64_t seed) {
  using Kernel = dem::BridgeLaneKernel<L>;
  const typename L::Params pp = L::make(spec_of<L>());
  ASSERT_TRUE(Kernel::usable(pp));
  const Real dt = 1.0349e-8;
  std::mt19937_64 rng(seed);
  constexpr int kPairs = 64;
  Setup<L> s = make_setup<L>(rng, kPairs, pp);
  std::vector<Index> order(kPairs);
  for (int k = 0; k < kPairs; ++k) order[k] = k;
  std::shuffle(order.begin(), order.end(), rng);
  // scalar: the engine's touching-pair body
  std::vector<typename L::History> h_scalar = s.hist;
  std::vector<dem::PairForce> pf_scalar(kPairs);
  for (int k = 0; k < kPairs; ++k) {
    const Index a = s.list.i[k], b = s.list.j[k];
    const dem::ContactGeometry g = dem::sphere_sphere(s.p.x[a], s.p.x[b], s.p.r[a], s.p.r[b], s.p.v[a],
                                                      s.p.v[b], s.p.w[a], s.p.w[b], s.list.m_star[k]);
    pf_scalar[k] = L::eval(g, pp, h_scalar[k], dt);
  }
  // lanes, in shuffled order: the touching list as the first sweep leaves it
  std::vector<Index> tk(order.begin(), order.end()), ti(kPairs + 8), tj(kPairs + 8);
  std::vector<Real> dx(kPairs + 8), dy(kPairs + 8), dz(kPairs + 8);
  tk.resize(kPairs + 8);
  for (int q = 0; q < kPairs; ++q) {
    const Index k = order[q], a = s.list.i[k], b = s.list.j[k];
    ti[q] = a;
    tj[q] = b;
    dx[q] = s.p.x[b].x() - s.p.x[a].x();
    dy[q] = s.p.x[b].y() - s.p.x[a].y();
    dz[q] = s.p.x[b].z() - s.p.x[a].z();
  }
  const dem::simd::Touching touching{tk.data(), ti.data(), tj.data(), dx.data(), dy.data(), dz.data()};
  auto vd = [](std::vector<Vec3>& a) { return reinterpret_cast<double*>(a.data()); };
  const dem::simd::ParticleArrays pa{vd(s.p.x), vd(s.p.v), vd(s.p.w), vd(s.p.f), vd(s.p.t),
                                     s.p.r.data(), s.p.inv_m.data(), s.p.inv_I.data()};
  std::vector<typename L::History> h_lanes = s.hist;
  std::vector<Vec3> f(kPairs, Vec3::Constant(-1)), arm(kPairs, Vec3::Constant(-1)), mi(kPairs), mj(kPairs);
  std::vector<std::uint8_t> active(kPairs, 0);
  // without rolling the kernel writes no moments: no arrays to write them to
  constexpr bool kRolling = L::Rolling::kEnabled;
  const dem::simd::PaperState ps{reinterpret_cast<double*>(h_lanes.data()), vd(f), vd(arm),
                                 kRolling ? vd(mi) : nullptr, kRolling ? vd(mj) : nullptr, active.data(),
                                 s.list.m_star.data()};
  const std::size_t done =
      dem::simd::paper_pairs(touching, 0, kPairs, pa, Kernel::params(pp), Kernel::layout(), ps, dt);
  ASSERT_EQ(done, std::size_t(kPairs)) << "64 pairs are whole batches of every width";
  int yielded = 0, dent = 0, formed = 0, ruptured = 0, sliding = 0, capped = 0;
  for (int k = 0; k < kPairs; ++k) {
    const typename L::History &hs = h_scalar[k], &hl = h_lanes[k], &h0 = s.hist[k];
    EXPECT_EQ(active[k], 1) << k;
    EXPECT_TRUE(same_bits(&hl, &hs, sizeof(typename L::History))) << "pair " << k << ": the history";
    EXPECT_TRUE(same_bits(f[k].data(), pf_scalar[k].f.data(), sizeof(Vec3)))
        << "pair " << k << ": F " << f[k].transpose() << " vs " << pf_scalar[k].f.transpose();
    EXPECT_TRUE(same_bits(arm[k].data(), pf_scalar[k].arm.data(), sizeof(Vec3))) << "pair " << k;
    if constexpr (kRolling) {
      EXPECT_TRUE(same_bits(mi[k].data(), pf_scalar[k].mi.data(), sizeof(Vec3))) << "pair " << k;
      EXPECT_TRUE(same_bits(mj[k].data(), pf_scalar[k].mj.data(), sizeof(Vec3))) << "pair " << k;
      if constexpr (kSprings<L>)
        capped += hs.r.mi.norm() < 0.999 * h0.r.mi.norm();
      else
        capped += hs.r.m.norm() < 0.999 * h0.r.m.norm();
    }
    if constexpr (!kHertz<L>) yielded += hs.n.delta_p > 0 && h0.n.delta_max == 0;
    dent += pf_scalar[k].fn == 0;
    if constexpr (L::Bridge::kEnabled) {
      formed += h0.b.volume == 0 && hs.b.volume > 0;
      ruptured += h0.b.volume > 0 && hs.b.volume == 0;
    }
    sliding += tvec(hs).norm() < 0.999 * tvec(h0).norm();
  }
  if constexpr (!kHertz<L>) {
    EXPECT_GT(yielded, 0);
  }
  EXPECT_GT(dent, 0) << (kHertz<L> ? "a pair whose F_n is clamped at zero" : "a pair inside its dent");
  if constexpr (L::Bridge::kEnabled) {
    EXPECT_GT(formed, 0);
    EXPECT_GT(ruptured, 0);
  }
  EXPECT_GT(sliding, 0);
  if constexpr (kRolling) {
    EXPECT_GT(capped, 0);
  }
}

}  // namespace

TEST(PaperLanes, SameBitsAsScalarOnEveryBranch) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) check<Law>(seed);
  });
}

TEST(PaperLanes, WithoutRollingSameBitsAsScalarOnEveryBranch) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) check<LawNoRolling>(seed);
  });
}

TEST(PaperLanes, EpsdRollingSameBitsAsScalarOnEveryBranch) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) check<LawEpsd>(seed);
  });
}

TEST(PaperLanes, DryLawsSameBitsAsScalarOnEveryBranch) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      check<DryLaw<dem::RollingConstantTorque>>(seed);
      check<DryLaw<dem::RollingOff>>(seed);
      check<DryLaw<dem::RollingEpsd>>(seed);
    }
  });
}

// ---- pairs apart: a bridge that holds, one that ruptures, a pair without one ---------------------

namespace {

template <class L>
void check_apart(std::uint64_t seed) {
  using Kernel = dem::BridgeLaneKernel<L>;
  const typename L::Params pp = L::make(spec_of<L>());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<Real> u(0, 1);
  constexpr int kPairs = 64;
  Setup<L> s = make_setup<L>(rng, kPairs, pp);  // then pulled apart
  int kinds[3] = {0, 0, 0};
  for (int k = 0; k < kPairs; ++k) {
    const Index a = s.list.i[k], b = s.list.j[k];
    typename L::History& h = s.hist[k];
    // 0: held; 1: past its rupture gap; 2: no bridge (a dry law: always)
    const int kind = L::Bridge::kEnabled ? int(u(rng) * 3) : 2;
    ++kinds[kind];
    Real s_rup = 0;
    if constexpr (L::Bridge::kEnabled) {
      h.b.volume = kind == 2 ? 0.0 : dem::CapillaryPendular::bridge_volume(pp.b, s.p.r[a], s.p.r[b], false);
      h.b.s_rup = s_rup = kind == 2 ? 0.0 : dem::CapillaryPendular::rupture_gap(pp.b, h.b.volume);
    }
    const Real gap = kind == 0 ? s_rup * u(rng) : kind == 1 ? s_rup * (1 + u(rng)) : 1e-6 * u(rng);
    const Vec3 dir = (s.p.x[b] - s.p.x[a]).normalized();
    s.p.x[b] = s.p.x[a] + (s.p.r[a] + s.p.r[b] + gap) * dir;
  }
  // scalar: the engine's apart_pair for an active pair
  std::vector<typename L::History> h_scalar = s.hist;
  std::vector<Vec3> f_scalar(kPairs);
  std::vector<std::uint8_t> act_scalar(kPairs);
  for (int k = 0; k < kPairs; ++k) {
    const Index a = s.list.i[k], b = s.list.j[k];
    if (L::bridged(h_scalar[k])) {
      const dem::ContactGeometry g = dem::sphere_sphere(s.p.x[a], s.p.x[b], s.p.r[a], s.p.r[b], s.p.v[a],
                                                        s.p.v[b], s.p.w[a], s.p.w[b], s.list.m_star[k]);
      f_scalar[k] = L::eval_separated(g, pp, h_scalar[k]).f;
      act_scalar[k] = L::bridged(h_scalar[k]);
    } else {
      h_scalar[k] = typename L::History{};
      f_scalar[k].setZero();
      act_scalar[k] = 0;
    }
  }
  std::vector<Index> order(kPairs + 8);
  for (int k = 0; k < kPairs; ++k) order[k] = k;
  std::shuffle(order.begin(), order.begin() + kPairs, rng);
  auto vd = [](std::vector<Vec3>& a) { return reinterpret_cast<double*>(a.data()); };
  const dem::simd::ParticleArrays pa{vd(s.p.x), vd(s.p.v), vd(s.p.w), vd(s.p.f), vd(s.p.t),
                                     s.p.r.data(), s.p.inv_m.data(), s.p.inv_I.data()};
  const dem::simd::PairArrays pl{s.list.i.data(), s.list.j.data(), s.list.rsum.data(), s.list.m_star.data()};
  std::vector<typename L::History> h_lanes = s.hist;
  std::vector<Vec3> f(kPairs, Vec3::Constant(-1)), arm(kPairs, Vec3::Constant(-1)), mi(kPairs, Vec3::Constant(-1)),
      mj(kPairs, Vec3::Constant(-1));
  std::vector<std::uint8_t> active(kPairs, 1);
  constexpr bool kRolling = L::Rolling::kEnabled;
  if (!kRolling) mi.assign(kPairs, Vec3::Zero()), mj.assign(kPairs, Vec3::Zero());  // not written
  const dem::simd::PaperState ps{reinterpret_cast<double*>(h_lanes.data()), vd(f), vd(arm),
                                 kRolling ? vd(mi) : nullptr, kRolling ? vd(mj) : nullptr, active.data(),
                                 s.list.m_star.data()};
  ASSERT_EQ(dem::simd::paper_apart(order.data(), 0, kPairs, pa, pl, Kernel::params(pp), Kernel::layout(), ps),
            std::size_t(kPairs));
  for (int k = 0; k < kPairs; ++k) {
    EXPECT_EQ(active[k], act_scalar[k]) << k;
    EXPECT_TRUE(same_bits(&h_lanes[k], &h_scalar[k], sizeof(typename L::History)))
        << "pair " << k << ": the history";
    EXPECT_TRUE(same_bits(f[k].data(), f_scalar[k].data(), sizeof(Vec3)))
        << "pair " << k << ": F " << f[k].transpose() << " vs " << f_scalar[k].transpose();
    for (const Vec3* z : {&arm[k], &mi[k], &mj[k]}) EXPECT_TRUE(same_bits(z->data(), Vec3::Zero().eval().data(), sizeof(Vec3)));
  }
  if constexpr (L::Bridge::kEnabled) {
    EXPECT_GT(kinds[0] * kinds[1] * kinds[2], 0) << "every kind of apart pair";
  }
}

}  // namespace

TEST(PaperLanes, ApartPairsSameBitsAsScalar) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      check_apart<Law>(seed);
      check_apart<LawNoRolling>(seed);
      check_apart<LawEpsd>(seed);
      check_apart<DryLaw<dem::RollingConstantTorque>>(seed);
      check_apart<DryLaw<dem::RollingEpsd>>(seed);
    }
  });
}

// ---- the whole bridge-law pair pass: lanes + scalar tails against the scalar law alone ----------

namespace {

// The same law under another name: no BridgeLaneKernel specialisation, so the engine runs it
// through the scalar loop only.
template <class L>
struct ScalarOf : L {};

/// A jittered cubic lattice of polydisperse spheres squeezed to overlap, moving and spinning at
/// random: contacts form, yield, unload and open during the run, bridges hold apart and break.
dem::System lattice(int side, Real spacing) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<Real> u(0, 1);
  dem::System s;
  const int n = side * side * side;
  s.p.resize(n);
  for (int q = 0; q < n; ++q) {
    s.p.id[q] = q;
    s.p.r[q] = 22e-6 + 6e-6 * u(rng);
    s.p.x[q] = Vec3(q % side, (q / side) % side, q / (side * side)) * spacing +
               Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 4e-6;
    s.p.v[q] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 0.5;
    s.p.w[q] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 2e4;
  }
  s.p.set_mass(5170, 1.0);
  for (bool& a : s.walls.active) a = false;
  return s;
}

/// The lattice centred on the axis of a die of radius 150 um that cuts through its outer
/// columns: the particles reaching more than 1.5 um into the wall are left out, the rest press
/// on it, stick to it by bridges and move off it. Only the die is active.
dem::System lattice_in_die() {
  const dem::System l = lattice(8, 48e-6);
  const Real rd = 150e-6, c = 3.5 * 48e-6;
  dem::System s;
  std::vector<std::size_t> keep;
  for (std::size_t q = 0; q < l.p.size(); ++q) {
    const Vec3 x = l.p.x[q] - Vec3(c, c, 0);
    if (std::hypot(x.x(), x.y()) + l.p.r[q] <= rd + 1.5e-6) keep.push_back(q);
  }
  s.p.resize(keep.size());
  for (std::size_t q = 0; q < keep.size(); ++q) {
    s.p.id[q] = std::int64_t(q);
    s.p.r[q] = l.p.r[keep[q]];
    s.p.x[q] = l.p.x[keep[q]] - Vec3(c, c, 0);
    s.p.v[q] = l.p.v[keep[q]];
    s.p.w[q] = l.p.w[keep[q]];
  }
  s.p.set_mass(5170, 1.0);
  for (bool& a : s.walls.active) a = false;
  s.walls.active[dem::Walls::kDie] = true;
  s.walls.die_radius = rd;
  return s;
}

/// spacing 0: the lattice in the die (exact_wall: the exact sphere-plate bridge).
/// What a run's tight list did (the lane pass of a bridge law): its builds, and the fewest
/// and most pairs it held against the list's.
struct TightStats {
  long builds = 0;
  std::size_t fewest = ~std::size_t(0), most = 0, listed = 0;
};

template <class L>
dem::System run_engine(int threads, int steps, Real spacing, bool exact_wall = false, long* most_on_die = nullptr,
                       double split = 0, TightStats* tight = nullptr) {
  omp_set_num_threads(threads);
  dem::System s = spacing > 0 ? lattice(8, spacing) : lattice_in_die();
  const auto pp = L::make(spec_of<L>());
  dem::InteractionSpec ws = spec_of<L>();
  ws.wall = true;
  ws.exact_wall_bridge = exact_wall;
  ws.mu = 0.2;
  const auto pw = L::make(ws);
  Real reach = 0;
  if constexpr (L::Bridge::kEnabled) reach = dem::CapillaryPendular::reach(pp.b, pw.b, 28e-6);
  dem::Engine<L> eng(pp, pw, 12.5e-6, reach);
  if (split > 0) eng.pair_split().fix({split});  // else the split follows the threads' times
  const Real dt = 1.0e-8;
  eng.prime(s, dt);
  for (int k = 0; k < steps; ++k) {
    eng.step(s, dt);
    if (most_on_die) *most_on_die = std::max(*most_on_die, s.loads.n_die);
    if (tight) {
      tight->fewest = std::min(tight->fewest, eng.tight_pairs());
      tight->most = std::max(tight->most, eng.tight_pairs());
      tight->listed = std::max(tight->listed, eng.list_pairs());
    }
  }
  if (tight) tight->builds = eng.tight_builds();
  return s;
}

bool same_state(const dem::System& a, const dem::System& b) {
  auto v3 = [](const Vec3& x, const Vec3& y) { return same_bits(x.data(), y.data(), sizeof(Vec3)); };
  for (std::size_t q = 0; q < a.p.size(); ++q)
    if (a.p.id[q] != b.p.id[q] || !v3(a.p.x[q], b.p.x[q]) || !v3(a.p.v[q], b.p.v[q]) ||
        !v3(a.p.w[q], b.p.w[q]) || !v3(a.p.f[q], b.p.f[q]) || !v3(a.p.t[q], b.p.t[q]))
      return false;
  return true;
}

}  // namespace

namespace {

template <class L>
void check_engine_pairs() {
  // 48 um: a squeezed bed, most listed pairs act (rows and a fused gather on 2 threads);
  // 57 um: a loose one, few act (the gather reads the acting pairs only)
  for (Real spacing : {48e-6, 57e-6}) {
    dem::simd::force(dem::simd::Target::kScalar);
    const dem::System ref = run_engine<ScalarOf<L>>(1, 600, spacing);
    EXPECT_TRUE(same_state(run_engine<L>(2, 600, spacing), ref)) << "scalar path, 2 threads";
    for_each_lane_target([&] {
      EXPECT_TRUE(same_state(run_engine<L>(1, 600, spacing), ref)) << "1 thread, spacing " << spacing;
      EXPECT_TRUE(same_state(run_engine<L>(2, 600, spacing), ref)) << "2 threads, spacing " << spacing;
    });
  }
}

}  // namespace

TEST(PaperLanes, EnginePairPassSameBitsAsScalarLoopWithOneAndTwoThreads) { check_engine_pairs<Law>(); }

// The rows each thread takes follow the threads' measured times: under a fixed uneven split
// (a tenth of the pairs to one thread, then to the other) the bits stay the reference's, in a
// squeezed bed and a loose one.
TEST(PaperLanes, EnginePairPassSameBitsUnderAnUnevenSplit) {
  for (Real spacing : {48e-6, 57e-6}) {
    dem::simd::force(dem::simd::Target::kScalar);
    const dem::System ref = run_engine<ScalarOf<Law>>(1, 600, spacing);
    for (double split : {0.1, 0.9}) {
      EXPECT_TRUE(same_state(run_engine<Law>(2, 600, spacing, false, nullptr, split), ref))
          << "scalar path, spacing " << spacing << ", split " << split;
      for_each_lane_target([&] {
        EXPECT_TRUE(same_state(run_engine<Law>(2, 600, spacing, false, nullptr, split), ref))
            << "spacing " << spacing << ", split " << split;
      });
    }
  }
}

// The lane pass sweeps and gathers the tight list (the pairs within a quarter skin of touching,
// or acting): in the runs above it holds fewer pairs than the list and is rebuilt as the
// particles move (86 builds in the squeezed bed, 16 in the loose one), so the same-bits checks
// cover its rebuilds; the scalar path has none.
TEST(PaperLanes, EnginePairPassSweepsTheTightListAndRebuildsIt) {
  const dem::simd::Target before = dem::simd::active();
  for (Real spacing : {48e-6, 57e-6}) {
    for_each_lane_target([&] {
      TightStats st;
      run_engine<Law>(2, 600, spacing, false, nullptr, 0, &st);
      EXPECT_GE(st.builds, 3) << "spacing " << spacing;
      EXPECT_GT(st.fewest, 0u) << "spacing " << spacing;
      EXPECT_LT(st.most, st.listed) << "spacing " << spacing;
    });
    dem::simd::force(dem::simd::Target::kScalar);
    TightStats st;
    run_engine<Law>(2, 600, spacing, false, nullptr, 0, &st);
    EXPECT_EQ(st.builds, 0) << "the scalar path keeps the list";
    EXPECT_EQ(st.most, 0u);
  }
  dem::simd::force(before);
}

TEST(PaperLanes, WithoutRollingEnginePairPassSameBitsAsScalarLoop) { check_engine_pairs<LawNoRolling>(); }

TEST(PaperLanes, EpsdRollingEnginePairPassSameBitsAsScalarLoop) { check_engine_pairs<LawEpsd>(); }

TEST(PaperLanes, DryLawsEnginePairPassSameBitsAsScalarLoop) {
  check_engine_pairs<DryLaw<dem::RollingConstantTorque>>();
  check_engine_pairs<DryLaw<dem::RollingOff>>();
  check_engine_pairs<DryLaw<dem::RollingEpsd>>();
}

namespace {

template <class L>
void check_engine_die() {
  // the die's candidates in lanes and scalar tails against the scalar law alone: particle
  // state and the die loads, bit for bit, with the short and the exact wall bridge
  auto same_loads = [](const dem::System& a, const dem::System& b) {
    return same_bits(&a.loads.die_radial, &b.loads.die_radial, sizeof(Real)) &&
           same_bits(&a.loads.die_axial, &b.loads.die_axial, sizeof(Real)) && a.loads.n_die == b.loads.n_die;
  };
  for (bool exact : {false, true}) {
    long most = 0;
    dem::simd::force(dem::simd::Target::kScalar);
    const dem::System ref = run_engine<ScalarOf<L>>(1, 600, 0.0, exact, &most);
    ASSERT_GE(most, 24) << "the die must carry contacts for this test to mean anything";
    for_each_lane_target([&] {
      for (int threads : {1, 2}) {
        const dem::System lanes = run_engine<L>(threads, 600, 0.0, exact);
        EXPECT_TRUE(same_state(lanes, ref)) << threads << " thread(s), exact wall bridge " << exact;
        EXPECT_TRUE(same_loads(lanes, ref)) << threads << " thread(s), exact wall bridge " << exact;
      }
    });
  }
}

}  // namespace

TEST(PaperLanes, EngineDieSameBitsAsScalarLoopWithOneAndTwoThreads) { check_engine_die<Law>(); }

TEST(PaperLanes, WithoutRollingEngineDieSameBitsAsScalarLoop) { check_engine_die<LawNoRolling>(); }

TEST(PaperLanes, EpsdRollingEngineDieSameBitsAsScalarLoop) { check_engine_die<LawEpsd>(); }

TEST(PaperLanes, DryLawsEngineDieSameBitsAsScalarLoop) {
  check_engine_die<DryLaw<dem::RollingConstantTorque>>();
  check_engine_die<DryLaw<dem::RollingOff>>();
}

// ---- the same law with the Hertz normal ----------------------------------------------------------

TEST(PaperLanes, HertzSameBitsAsScalarOnEveryBranch) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      check<HertzLaw<dem::RollingConstantTorque>>(seed);
      check<HertzLaw<dem::RollingOff>>(seed);
      check<HertzLaw<dem::RollingEpsd>>(seed);
      check<HertzLaw<dem::RollingConstantTorque, dem::BridgeOff>>(seed);
      check<HertzLaw<dem::RollingEpsd, dem::BridgeOff>>(seed);
    }
  });
}

TEST(PaperLanes, HertzApartPairsSameBitsAsScalar) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      check_apart<HertzLaw<dem::RollingConstantTorque>>(seed);
      check_apart<HertzLaw<dem::RollingOff>>(seed);
      check_apart<HertzLaw<dem::RollingEpsd, dem::BridgeOff>>(seed);
    }
  });
}

TEST(PaperLanes, HertzEnginePairPassSameBitsAsScalarLoop) {
  check_engine_pairs<HertzLaw<dem::RollingConstantTorque>>();
  check_engine_pairs<HertzLaw<dem::RollingOff>>();
  check_engine_pairs<HertzLaw<dem::RollingEpsd>>();
  check_engine_pairs<HertzLaw<dem::RollingConstantTorque, dem::BridgeOff>>();
  check_engine_pairs<HertzLaw<dem::RollingEpsd, dem::BridgeOff>>();
}

TEST(PaperLanes, HertzEngineDieSameBitsAsScalarLoop) {
  check_engine_die<HertzLaw<dem::RollingConstantTorque>>();
  check_engine_die<HertzLaw<dem::RollingEpsd>>();
  check_engine_die<HertzLaw<dem::RollingConstantTorque, dem::BridgeOff>>();
}

// ---- the incremental Mindlin form ----------------------------------------------------------------

namespace {

/// f(Law) for the incremental form with each normal, each rolling slot, wet and dry (12 laws).
template <class F>
void for_each_incremental_law(F&& f) {
  auto with_normal = [&]<class N>() {
    f.template operator()<IncrLaw<N, dem::RollingConstantTorque>>();
    f.template operator()<IncrLaw<N, dem::RollingOff>>();
    f.template operator()<IncrLaw<N, dem::RollingEpsd>>();
    f.template operator()<IncrLaw<N, dem::RollingConstantTorque, dem::BridgeOff>>();
    f.template operator()<IncrLaw<N, dem::RollingOff, dem::BridgeOff>>();
    f.template operator()<IncrLaw<N, dem::RollingEpsd, dem::BridgeOff>>();
  };
  with_normal.template operator()<dem::NormalThorntonNing>();
  with_normal.template operator()<dem::NormalHertz>();
}

}  // namespace

TEST(PaperLanes, IncrementalSameBitsAsScalarOnEveryBranch) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed)
      for_each_incremental_law([&]<class L>() {
        check<L>(seed);
        check_apart<L>(seed);
      });
  });
}

TEST(PaperLanes, IncrementalEnginePairPassSameBitsAsScalarLoop) {
  check_engine_pairs<IncrLaw<dem::NormalThorntonNing, dem::RollingConstantTorque>>();
  check_engine_pairs<IncrLaw<dem::NormalHertz, dem::RollingEpsd>>();
  check_engine_pairs<IncrLaw<dem::NormalHertz, dem::RollingOff, dem::BridgeOff>>();
}

TEST(PaperLanes, IncrementalEngineDieSameBitsAsScalarLoop) {
  check_engine_die<IncrLaw<dem::NormalThorntonNing, dem::RollingConstantTorque>>();
  check_engine_die<IncrLaw<dem::NormalHertz, dem::RollingOff, dem::BridgeOff>>();
}
