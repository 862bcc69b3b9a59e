// The lane form of Hertz + Mindlin (simd/kernels.cpp), on every SIMD target this CPU runs,
// against the scalar law:
// the same bits for every output (history xi, pair force, lever arm, contact flag) on random
// touching pairs that cover every branch — fresh contacts (xi = 0, no sliding velocity:
// |xi| = 0), sticking, gross sliding (u >= 1), a dashpot that cancels the normal force
// (F_n = 0: no tangential force), histories along n (dropped), histories nearly along n
// (the root branch of rotate_into_plane), coincident centres (n = +z) — with and without a
// dashpot. Batches take pairs in scattered, non-sorted list positions. Then the whole engine
// (pair pass, die, kicks) on each target against the scalar loops alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "contact/lane_laws.hpp"
#include "core/particles.hpp"
#include "geometry/contact_geometry.hpp"
#include "neighbors/verlet_list.hpp"
#include "simd/dispatch.hpp"
#include "simd_targets.hpp"

namespace {

using dem::test::for_each_lane_target;

using dem::Index;
using dem::Real;
using dem::Vec3;
using Law = dem::ContactLaw<dem::NormalHertz, dem::TangentialMindlinPaper>;

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(Vec3)) == 0; }
bool same_bits(Real a, Real b) { return std::memcmp(&a, &b, sizeof(Real)) == 0; }

struct Setup {
  dem::Particles p;
  dem::PairList list;
  std::vector<Law::History> hist;
};

/// n_pairs disjoint pairs (2k, 2k+1), kind chosen per pair from the branch list.
Setup make_setup(std::mt19937_64& rng, int n_pairs) {
  std::uniform_real_distribution<Real> u(0, 1);
  Setup s;
  s.p.resize(2 * n_pairs);
  s.hist.resize(n_pairs);
  for (int k = 0; k < n_pairs; ++k) {
    const Index a = 2 * k, b = 2 * k + 1;
    const Real ra = 12.5e-6 + 25e-6 * u(rng), rb = 12.5e-6 + 25e-6 * u(rng);
    s.p.r[a] = ra;
    s.p.r[b] = rb;
    const Vec3 dir = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized();
    const Real delta = (ra + rb) * (1e-4 + 5e-3 * u(rng));
    const int kind = int(u(rng) * 8);
    s.p.x[a] = Vec3(u(rng), u(rng), u(rng)) * 1e-3;
    s.p.x[b] = kind == 7 ? s.p.x[a] : Vec3(s.p.x[a] + (ra + rb - delta) * dir);  // 7: coincident
    const Real vs = kind == 4 ? 5.0 : 0.05;  // 4: fast separation, dashpot cancels F_n
    s.p.v[a] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * vs;
    s.p.v[b] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * vs;
    if (kind == 4) s.p.v[b] += 10.0 * dir, s.p.v[a] -= 10.0 * dir;
    s.p.w[a] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 1e3;
    s.p.w[b] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 1e3;
    Vec3 xi = Vec3::Zero();
    const Vec3 t = dir.unitOrthogonal();
    if (kind == 0) {  // fresh and at rest: |xi| = 0
      s.p.v[b] = s.p.v[a];
      s.p.w[a].setZero();
      s.p.w[b].setZero();
    } else if (kind == 2) {
      xi = 1e-6 * delta * t;  // sticking
    } else if (kind == 3) {
      xi = 10.0 * delta * t;  // far past xi_max: sliding
    } else if (kind == 5) {
      xi = 1e-9 * dir;  // along n: dropped
    } else if (kind == 6) {
      xi = 1e-9 * (dir + 0.01 * t);  // nearly along n: the root branch
    } else {
      xi = delta * 0.05 * u(rng) * Vec3(u(rng), u(rng), u(rng));
    }
    s.hist[k].t.xi = xi;
    s.list.i.push_back(a);
    s.list.j.push_back(b);
    s.list.rsum.push_back(ra + rb);
    s.list.r_star.push_back(ra * rb / (ra + rb));
    const Real ma = 5170.0 * 4.0 / 3.0 * dem::kPi * ra * ra * ra, mb = 5170.0 * 4.0 / 3.0 * dem::kPi * rb * rb * rb;
    s.list.m_star.push_back(ma * mb / (ma + mb) * (u(rng) < 0.5 ? 1.0 : 1e10));
  }
  return s;
}

void check(Real restitution, std::uint64_t seed) {
  const dem::Material mat{5170, 9.0e9, 0.29};
  const Law::Params pp = Law::make(dem::mix(mat, mat, 0.3, restitution));
  const Real dt = 1.0349e-8;
  std::mt19937_64 rng(seed);
  constexpr int kPairs = 64;
  Setup s = make_setup(rng, kPairs);
  std::vector<Index> order(kPairs);
  for (int k = 0; k < kPairs; ++k) order[k] = k;
  std::shuffle(order.begin(), order.end(), rng);
  // scalar: the engine's touching-pair body
  std::vector<Law::History> h_scalar = s.hist;
  std::vector<Vec3> f_scalar(kPairs), arm_scalar(kPairs);
  for (int k = 0; k < kPairs; ++k) {
    const Index a = s.list.i[k], b = s.list.j[k];
    const dem::ContactGeometry g = dem::sphere_sphere(s.p.x[a], s.p.x[b], s.p.r[a], s.p.r[b], s.p.v[a],
                                                      s.p.v[b], s.p.w[a], s.p.w[b], s.list.m_star[k]);
    const dem::PairForce pf = Law::eval(g, pp, h_scalar[k], dt);
    f_scalar[k] = pf.f;
    arm_scalar[k] = pf.arm;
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
  const dem::simd::PairArrays pl{s.list.i.data(), s.list.j.data(), s.list.rsum.data(), s.list.m_star.data()};
  std::vector<Law::History> h_lanes = s.hist;
  std::vector<Vec3> f_lanes(kPairs, Vec3::Constant(-1)), arm_lanes(kPairs, Vec3::Constant(-1));
  std::vector<std::uint8_t> active(kPairs, 0);
  const dem::simd::PairState ps{reinterpret_cast<double*>(h_lanes.data()), vd(f_lanes), vd(arm_lanes),
                                active.data()};
  const std::size_t done = dem::simd::hertz_mindlin_pairs(touching, 0, kPairs, pa, pl,
                                                          dem::LaneKernel<Law>::params(pp), ps, dt);
  ASSERT_EQ(done, std::size_t(kPairs)) << "64 pairs are whole batches of every width";
  int sliding = 0, no_force = 0, sticking = 0;
  for (int k = 0; k < kPairs; ++k) {
    EXPECT_EQ(active[k], 1) << k;
    EXPECT_TRUE(same_bits(h_lanes[k].t.xi, h_scalar[k].t.xi))
        << "pair " << k << ": xi " << h_lanes[k].t.xi.transpose() << " vs " << h_scalar[k].t.xi.transpose();
    EXPECT_TRUE(same_bits(f_lanes[k], f_scalar[k]))
        << "pair " << k << ": F " << f_lanes[k].transpose() << " vs " << f_scalar[k].transpose();
    EXPECT_TRUE(same_bits(arm_lanes[k], arm_scalar[k])) << "pair " << k;
    const Real xi_len = h_scalar[k].t.xi.norm();
    if (arm_scalar[k].norm() == 0)
      ++no_force;
    else if (xi_len < (s.hist[k].t.xi.norm() + 1e-30) * 0.999)
      ++sliding;  // the stored displacement was capped
    else
      ++sticking;
  }
  EXPECT_GT(sliding, 0);
  EXPECT_GT(no_force, 0);
  EXPECT_GT(sticking, 0);
}

}  // namespace

TEST(Lanes, HertzMindlinSameBitsAsScalarWithoutDashpot) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) check(1.0, seed);
  });
}
TEST(Lanes, HertzMindlinSameBitsAsScalarWithDashpot) {
  for_each_lane_target([] {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) check(0.5, seed);
  });
}
TEST(Lanes, EveryX86TargetAtLeastSse4) {
  // the targets this CPU reports, widest first, scalar last; any x86-64 CPU of the last 15
  // years runs SSE4, so the lane tests above ran at least once
  const std::vector<dem::simd::Target> t = dem::simd::supported();
  ASSERT_GE(t.size(), 2u);
  EXPECT_EQ(t.back(), dem::simd::Target::kScalar);
  const char* env = std::getenv("DEM_SIMD");  // the suite may run with a target forced
  const dem::simd::Target expect = dem::simd::active();
  if (env == nullptr || *env == '\0' || std::string(env) == "auto")
    EXPECT_EQ(expect, t.front()) << "the default is the widest target";
  else
    EXPECT_STREQ(dem::simd::name(expect), env) << "DEM_SIMD chooses the target";
  EXPECT_THROW(dem::simd::force("avx1024"), std::invalid_argument);
  EXPECT_EQ(dem::simd::active(), expect) << "a refused target changes nothing";
}

// ---- the whole pair pass: lanes + scalar tails against the scalar law alone --------------------

#include <omp.h>

#include "integrate/engine.hpp"

namespace {

// The same law under another name: no LaneKernel specialisation, so the engine runs it through
// the scalar loop only.
struct ScalarHertzMindlin : dem::ContactLaw<dem::NormalHertz, dem::TangentialMindlinPaper> {};

/// A jittered cubic lattice of polydisperse spheres squeezed to overlap, moving and spinning at
/// random: contacts form, stick, slide and open during the run. No walls, no gravity.
dem::System lattice(int side) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<Real> u(0, 1);
  dem::System s;
  const int n = side * side * side;
  s.p.resize(n);
  const Real spacing = 48e-6;
  for (int q = 0; q < n; ++q) {
    s.p.id[q] = q;
    s.p.r[q] = 22e-6 + 6e-6 * u(rng);
    s.p.x[q] = Vec3(q % side, (q / side) % side, q / (side * side)) * spacing +
               Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 4e-6;
    s.p.v[q] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 0.2;
    s.p.w[q] = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 2e4;
  }
  s.p.set_mass(5170, 1.0);
  for (bool& a : s.walls.active) a = false;
  return s;
}

/// The lattice centred on the axis of a die of radius 150 um that cuts through its outer
/// columns: the particles reaching more than 1.5 um into the wall are left out, the rest press
/// on it or move into it and off it again. Only the die is active.
dem::System lattice_in_die() {
  const dem::System l = lattice(8);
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

/// The lattice between the two punches, both pressing 1 um into its outermost particles: the
/// whole lattice (punches apart) or its lowest layer alone (every particle a candidate of both).
dem::System lattice_between_punches(bool one_layer) {
  const dem::System l = lattice(8);
  std::vector<std::size_t> keep;
  for (std::size_t q = 0; q < l.p.size(); ++q)
    if (!one_layer || q < 64) keep.push_back(q);
  dem::System s;
  s.p.resize(keep.size());
  Real lo = 1, hi = -1;
  for (std::size_t q = 0; q < keep.size(); ++q) {
    s.p.id[q] = std::int64_t(q);
    s.p.r[q] = l.p.r[keep[q]];
    s.p.x[q] = l.p.x[keep[q]];
    s.p.v[q] = l.p.v[keep[q]];
    s.p.w[q] = l.p.w[keep[q]];
    lo = std::min(lo, s.p.x[q].z() - s.p.r[q]);
    hi = std::max(hi, s.p.x[q].z() + s.p.r[q]);
  }
  s.p.set_mass(5170, 1.0);
  for (bool& a : s.walls.active) a = false;
  s.walls.active[dem::Walls::kBottom] = s.walls.active[dem::Walls::kTop] = true;
  s.walls.bottom_z = lo + 1e-6;
  s.walls.top_z = hi - 1e-6;
  s.walls.top_vz = -0.05;
  return s;
}

template <class L>
dem::System run_engine(int threads, int steps, Real restitution, bool die = false,
                       long* most_on_die = nullptr, double split = 0, int side = 8,
                       std::size_t* listed = nullptr) {
  omp_set_num_threads(threads);
  dem::System s = die ? lattice_in_die() : lattice(side);
  const dem::Material mat{5170, 9.0e9, 0.29};
  const auto pp = L::make(dem::mix(mat, mat, 0.3, restitution));
  dem::Engine<L> eng(pp, pp, 12.5e-6, 0.0);
  if (split > 0) eng.pair_split().fix({split});  // else the split follows the threads' times
  const Real dt = 1.0e-8;
  eng.prime(s, dt);
  for (int k = 0; k < steps; ++k) {
    eng.step(s, dt);
    if (most_on_die) *most_on_die = std::max(*most_on_die, s.loads.n_die);
  }
  if (listed) *listed = eng.list_pairs();
  return s;
}

bool same_state(const dem::System& a, const dem::System& b) {
  for (std::size_t q = 0; q < a.p.size(); ++q)
    if (a.p.id[q] != b.p.id[q] || !same_bits(a.p.x[q], b.p.x[q]) || !same_bits(a.p.v[q], b.p.v[q]) ||
        !same_bits(a.p.w[q], b.p.w[q]) || !same_bits(a.p.f[q], b.p.f[q]) || !same_bits(a.p.t[q], b.p.t[q]))
      return false;
  return true;
}

bool same_loads(const dem::System& a, const dem::System& b) {
  return same_bits(a.loads.die_radial, b.loads.die_radial) &&
         same_bits(a.loads.die_axial, b.loads.die_axial) && a.loads.n_die == b.loads.n_die;
}

}  // namespace

// The scalar law on the scalar path is the reference; the lane law on every target, with 1
// and 2 threads, must match it bit for bit.
TEST(Lanes, EnginePairPassSameBitsAsScalarLoopWithOneAndTwoThreads) {
  // 512 particles, 600 steps: a few list rebuilds, contacts opening (history resets in the
  // lane sweep) and closing; both thread counts split the blocks into other lane/tail parts.
  for (Real e : {1.0, 0.5}) {
    dem::simd::force(dem::simd::Target::kScalar);
    const dem::System ref = run_engine<ScalarHertzMindlin>(1, 600, e);
    EXPECT_TRUE(same_state(run_engine<Law>(2, 600, e), ref)) << "scalar path, 2 threads, e = " << e;
    for_each_lane_target([&] {
      EXPECT_TRUE(same_state(run_engine<Law>(1, 600, e), ref)) << "1 thread, e = " << e;
      EXPECT_TRUE(same_state(run_engine<Law>(2, 600, e), ref)) << "2 threads, e = " << e;
    });
  }
}

// The rows each thread takes follow the threads' measured times: under a fixed uneven split
// (a tenth of the pairs to one thread, then to the other) the bits stay the reference's.
// A lattice of 16^3 particles: several chunks of the pass's kChunk pairs a thread, so particles
// are gathered while later pairs of their thread's rows are still to come (the 8^3 lattice's
// pairs fit in one chunk).
TEST(Lanes, EnginePairPassSameBitsOverSeveralChunks) {
  dem::simd::force(dem::simd::Target::kScalar);
  std::size_t listed = 0;
  const dem::System ref = run_engine<ScalarHertzMindlin>(1, 300, 0.5, false, nullptr, 0, 16, &listed);
  EXPECT_GT(listed, 5 * 1024u);  // kChunk = 2048: more than two chunks at one thread
  for_each_lane_target([&] {
    EXPECT_TRUE(same_state(run_engine<Law>(1, 300, 0.5, false, nullptr, 0, 16), ref)) << "1 thread";
    EXPECT_TRUE(same_state(run_engine<Law>(2, 300, 0.5, false, nullptr, 0, 16), ref)) << "2 threads";
  });
}

TEST(Lanes, EnginePairPassSameBitsUnderAnUnevenSplit) {
  dem::simd::force(dem::simd::Target::kScalar);
  const dem::System ref = run_engine<ScalarHertzMindlin>(1, 600, 0.5);
  for (double split : {0.1, 0.9}) {
    EXPECT_TRUE(same_state(run_engine<Law>(2, 600, 0.5, false, nullptr, split), ref)) << "scalar path, split " << split;
    for_each_lane_target([&] {
      EXPECT_TRUE(same_state(run_engine<Law>(2, 600, 0.5, false, nullptr, split), ref)) << "split " << split;
    });
  }
}

TEST(Lanes, EngineDieWallSameBitsAsScalarLoopWithOneAndTwoThreads) {
  // the die's candidates in lanes and scalar tails against the scalar law alone:
  // particle state and the die loads, bit for bit
  for (Real e : {1.0, 0.5}) {
    long most = 0;
    dem::simd::force(dem::simd::Target::kScalar);
    const dem::System ref = run_engine<ScalarHertzMindlin>(1, 600, e, true, &most);
    ASSERT_GE(most, 24) << "the die must carry contacts for this test to mean anything";
    for_each_lane_target([&] {
      for (int threads : {1, 2}) {
        const dem::System lanes = run_engine<Law>(threads, 600, e, true);
        EXPECT_TRUE(same_state(lanes, ref)) << threads << " thread(s), e = " << e;
        EXPECT_TRUE(same_loads(lanes, ref)) << threads << " thread(s), e = " << e;
      }
    });
  }
}

// With no particle a candidate of both punches their contacts run at the same time, each on
// the thread of its particles; with one layer between them every particle touches both and
// they run one after the other. Either way the bits and the punch loads are the scalar
// reference's, with 1 and 2 threads.
TEST(Lanes, EnginePunchesSameBitsWithOneAndTwoThreads) {
  for (bool one_layer : {false, true}) {
    auto run = [&](auto law, int threads, bool* apart) {
      using L = decltype(law);
      omp_set_num_threads(threads);
      dem::System s = lattice_between_punches(one_layer);
      const dem::Material mat{5170, 9.0e9, 0.29};
      const auto pp = L::make(dem::mix(mat, mat, 0.3, 0.5));
      dem::Engine<L> eng(pp, pp, 12.5e-6, 0.0);
      const Real dt = 1.0e-8;
      eng.prime(s, dt);
      long most = 0;
      for (int k = 0; k < 400; ++k) {
        eng.step(s, dt);
        most = std::max(most, std::min(s.loads.n_top, s.loads.n_bottom));  // the top moves at top_vz
      }
      EXPECT_GE(most, 8) << "both punches must carry contacts";
      if (apart) *apart = eng.punches_apart();
      return s;
    };
    auto same_punch_loads = [](const dem::System& a, const dem::System& b) {
      return same_bits(a.loads.top, b.loads.top) && same_bits(a.loads.bottom, b.loads.bottom) &&
             a.loads.n_top == b.loads.n_top && a.loads.n_bottom == b.loads.n_bottom;
    };
    dem::simd::force(dem::simd::Target::kScalar);
    bool apart = !one_layer;
    const dem::System ref = run(ScalarHertzMindlin{}, 1, &apart);
    EXPECT_EQ(apart, !one_layer) << (one_layer ? "one layer" : "whole lattice");
    const dem::System two = run(ScalarHertzMindlin{}, 2, nullptr);
    EXPECT_TRUE(same_state(two, ref) && same_punch_loads(two, ref)) << "scalar path, 2 threads, one layer " << one_layer;
    for_each_lane_target([&] {
      for (int threads : {1, 2}) {
        const dem::System lanes = run(Law{}, threads, nullptr);
        EXPECT_TRUE(same_state(lanes, ref) && same_punch_loads(lanes, ref))
            << threads << " thread(s), one layer " << one_layer;
      }
    });
  }
}
