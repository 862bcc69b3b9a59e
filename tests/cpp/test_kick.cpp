// The velocity-Verlet kicks in lanes (simd::kick_first, simd::kick_second) on every SIMD
// target this CPU runs, against the one-by-one form (integrate/kick.hpp): the same bits for
// position, velocity and angular velocity, with and without local damping and rotation, on
// values that take every branch of the damping sign (v > 0, v < 0, v = 0, -0) and both signs
// of the force; and the instability flag raised by any one lane.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "contact/rolling_friction.hpp"
#include "integrate/kick.hpp"
#include "simd/dispatch.hpp"
#include "simd_targets.hpp"

namespace {

using dem::test::for_each_lane_target;

dem::simd::ParticleArrays arrays(dem::Particles& p) {
  auto d = [](std::vector<dem::Vec3>& a) { return reinterpret_cast<double*>(a.data()); };
  return {d(p.x), d(p.v), d(p.w), d(p.f), d(p.t), p.r.data(), p.inv_m.data(), p.inv_I.data()};
}

using dem::Particles;
using dem::Real;

Particles make(std::mt19937_64& rng, std::size_t n) {
  std::uniform_real_distribution<Real> u(-1, 1);
  Particles p;
  p.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    p.r[i] = 12.5e-6 + 25e-6 * (0.5 * (u(rng) + 1));
    p.m[i] = 5170 * 4.0 / 3.0 * M_PI * p.r[i] * p.r[i] * p.r[i];
    p.inv_m[i] = 1 / p.m[i];
    p.inv_I[i] = 1 / (0.4 * p.m[i] * p.r[i] * p.r[i]);
    for (int k = 0; k < 3; ++k) {
      p.x[i][k] = 1e-3 * u(rng);
      // a quarter of the components exactly zero (and some -0): the damping's third branch
      const Real pick = u(rng);
      p.v[i][k] = pick < -0.5 ? 0.0 : (pick < -0.4 ? -0.0 : 1e-2 * u(rng));
      p.w[i][k] = pick > 0.6 ? 0.0 : 1e2 * u(rng);
      p.f[i][k] = 1e-6 * u(rng);
      p.t[i][k] = 1e-12 * u(rng);
    }
  }
  return p;
}

bool same_bits(const Particles& a, const Particles& b) {
  const std::size_t bytes = a.size() * sizeof(dem::Vec3);
  return std::memcmp(a.x.data(), b.x.data(), bytes) == 0 && std::memcmp(a.v.data(), b.v.data(), bytes) == 0 &&
         std::memcmp(a.w.data(), b.w.data(), bytes) == 0;
}

template <bool kDamp, bool kRot>
void check_same_bits() {
  for_each_lane_target([] {
    std::mt19937_64 rng(17);
    const std::size_t n = 8 * 40 + 5;  // full batches and a short last one
    const Particles start = make(rng, n);
    Particles lanes = start;
    Particles scalar = start;
    const Real dt = 1.0349e-8, h = 0.5 * dt, alpha = 0.7;
    for (int step = 0; step < 3; ++step) {
      // ranges that start and end off a batch boundary, as a thread's share may
      for (std::size_t b : {std::size_t(0), std::size_t(13), std::size_t(171)}) {
        const std::size_t e = b == 0 ? 13 : (b == 13 ? 171 : n);
        dem::simd::kick_first(arrays(lanes), b, e, h, dt, alpha, kDamp, kRot);
      }
      dem::kick::first<kDamp, kRot>(scalar, 0, n, h, dt, alpha);
      ASSERT_TRUE(same_bits(lanes, scalar)) << "after the first kick of step " << step;
      ASSERT_FALSE(dem::simd::kick_second(arrays(lanes), 0, n, h, dt, alpha, kDamp, kRot));
      ASSERT_FALSE((dem::kick::second<kDamp, kRot>(scalar, 0, n, h, dt, alpha)));
      ASSERT_TRUE(same_bits(lanes, scalar)) << "after the second kick of step " << step;
    }
    // the kicks moved something: a test of nothing would pass too
    int moved = 0;
    for (std::size_t i = 0; i < n; ++i) moved += lanes.x[i] != start.x[i] && lanes.v[i] != start.v[i];
    EXPECT_GT(moved, int(n) / 2);
    const bool w_same = std::memcmp(lanes.w.data(), start.w.data(), n * sizeof(dem::Vec3)) == 0;
    EXPECT_EQ(w_same, !kRot) << "w changes exactly when rotation is integrated";
  });
}

TEST(Kick, LanesSameBitsAsScalarUndamped) { check_same_bits<false, true>(); }
TEST(Kick, LanesSameBitsAsScalarDamped) { check_same_bits<true, true>(); }
TEST(Kick, LanesSameBitsAsScalarWithoutRotation) { check_same_bits<false, false>(); }
TEST(Kick, LanesSameBitsAsScalarDampedWithoutRotation) { check_same_bits<true, false>(); }

TEST(Kick, EveryLaneRaisesTheInstabilityFlag) {
  for_each_lane_target([] {
    const Real dt = 1.0349e-8, h = 0.5 * dt;
    for (int lane = 0; lane < 8; ++lane)
      for (int kind = 0; kind < 4; ++kind) {
        std::mt19937_64 rng(3);
        Particles p = make(rng, 8);
        const int k = kind % 3;
        // 0.2 r per step is the limit: a velocity of 0.25 r / dt along one axis, or NaN
        p.v[lane][k] = kind == 3 ? std::numeric_limits<Real>::quiet_NaN() : 0.25 * p.r[lane] / dt;
        Particles q = p;
        EXPECT_TRUE(dem::simd::kick_second(arrays(p), 0, 8, h, dt, 0.0, false, true)) << "lane " << lane;
        EXPECT_TRUE((dem::kick::second<false, true>(q, 0, 8, h, dt, 0.0))) << "lane " << lane;
      }
    // just inside the limit: not raised
    std::mt19937_64 rng(3);
    Particles p = make(rng, 8);
    p.v[5] = dem::Vec3(0.19 * p.r[5] / dt, 0, 0);
    EXPECT_FALSE(dem::simd::kick_second(arrays(p), 0, 8, h, dt, 0.0, false, true));
    // along the diagonal, where every component is near a third of the limit's square (the
    // kernel's componentwise bound): raised just past the limit, not just inside it
    for (int lane = 0; lane < 8; ++lane)
      for (const Real f : {1.001, 0.999}) {
        std::mt19937_64 rd(5);
        Particles q = make(rd, 8);
        const Real c = f * 0.2 * q.r[lane] / dt / std::sqrt(3.0);
        q.v[lane] = dem::Vec3(c, -c, c);
        Particles ref = q;
        const bool want = dem::kick::second<false, true>(ref, 0, 8, h, dt, 0.0);
        EXPECT_EQ(want, f > 1) << "lane " << lane;
        EXPECT_EQ(dem::simd::kick_second(arrays(q), 0, 8, h, dt, 0.0, false, true), want) << "lane " << lane;
      }
  });
}

// The drift's displacement test (kick_first with the list's build positions) against the
// list's own (VerletList::needs_rebuild's expression), per lane and in the tail: each particle
// in turn put just past the limit, then exactly on it (not past: >), on every target.
TEST(Kick, DriftMakesTheListsDisplacementTest) {
  for_each_lane_target([] {
    const std::size_t n = 8 * 3 + 5;
    const Real dt = 1.0349e-8, h = 0.5 * dt, lim2 = 0.25 * 12.5e-6 * 12.5e-6;
    std::mt19937_64 rng(11);
    const Particles start = make(rng, n);
    auto list_test = [&](const Particles& q, const std::vector<dem::Vec3>& xb) {
      bool any = false;
      for (std::size_t k = 0; k < n; ++k) any |= (q.x[k] - xb[k]).squaredNorm() > lim2;
      return any;
    };
    int raised = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (int kind = 0; kind < 5; ++kind) {
        Particles q = start;
        // the build positions: where the drift will take each particle, minus a small offset
        Particles probe = start;
        dem::kick::first<true, true>(probe, 0, n, h, dt, 0.7);
        std::vector<dem::Vec3> xb(probe.x);
        const Real d = std::sqrt(lim2);
        if (kind == 0) xb[i].x() -= 1.01 * d;  // past the limit
        if (kind == 1) xb[i].y() -= d;         // on it, as rounding gives it
        if (kind == 2) xb[i].z() -= 0.99 * d;  // inside
        // along a diagonal, each component near a third of lim2 (the kernel's componentwise
        // bound): past the limit, and inside it
        if (kind == 3) xb[i] -= dem::Vec3(1.001, -1.001, 1.001) * (d / std::sqrt(3.0));
        if (kind == 4) xb[i] -= dem::Vec3(-0.999, 0.999, 0.999) * (d / std::sqrt(3.0));
        const bool want = list_test(probe, xb);
        const bool got = dem::simd::kick_first(arrays(q), 0, n, h, dt, 0.7, true, true,
                                               reinterpret_cast<const double*>(xb.data()), lim2);
        EXPECT_EQ(got, want) << "particle " << i << ", kind " << kind;
        EXPECT_EQ(std::memcmp(q.x.data(), probe.x.data(), n * sizeof(dem::Vec3)), 0);
        raised += got;
      }
    EXPECT_GE(raised, 2 * int(n));  // every particle raised it when past the limit
    Particles q = start;
    EXPECT_FALSE(dem::simd::kick_first(arrays(q), 0, n, h, dt, 0.7, true, true));  // no build positions
  });
}

// The same drift makes the tight list's test too, against its own positions and limit, apart
// from the list's: each particle in turn just past the tight limit, on it and inside it, while
// the list's test is not raised, and the list's raised while the tight one is not.
TEST(Kick, DriftMakesTheTightListsDisplacementTest) {
  for_each_lane_target([] {
    const std::size_t n = 8 * 3 + 5;
    const Real dt = 1.0349e-8, h = 0.5 * dt, lim2 = 0.25 * 12.5e-6 * 12.5e-6;
    const Real lim2t = 0.2025 * 3.125e-6 * 3.125e-6;
    std::mt19937_64 rng(12);
    const Particles start = make(rng, n);
    Particles probe = start;
    dem::kick::first<true, true>(probe, 0, n, h, dt, 0.7);
    auto test = [&](const std::vector<dem::Vec3>& xr, Real l2) {
      bool any = false;
      for (std::size_t k = 0; k < n; ++k) any |= (probe.x[k] - xr[k]).squaredNorm() > l2;
      return any;
    };
    const std::vector<dem::Vec3> xb(probe.x);  // the list's: nobody moved
    int raised = 0;
    for (std::size_t i = 0; i < n; ++i)
      for (int kind = 0; kind < 5; ++kind) {
        Particles q = start;
        std::vector<dem::Vec3> xt(probe.x);
        const Real d = std::sqrt(lim2t);
        if (kind == 0) xt[i].x() -= 1.01 * d;
        if (kind == 1) xt[i].y() -= d;
        if (kind == 2) xt[i].z() -= 0.99 * d;
        if (kind == 3) xt[i] -= dem::Vec3(1.001, -1.001, 1.001) * (d / std::sqrt(3.0));
        if (kind == 4) xt[i] -= dem::Vec3(-0.999, 0.999, 0.999) * (d / std::sqrt(3.0));
        const bool want = test(xt, lim2t);
        bool got = !want;
        const bool list = dem::simd::kick_first(arrays(q), 0, n, h, dt, 0.7, true, true,
                                                reinterpret_cast<const double*>(xb.data()), lim2,
                                                reinterpret_cast<const double*>(xt.data()), lim2t, &got);
        EXPECT_EQ(got, want) << "particle " << i << ", kind " << kind;
        EXPECT_FALSE(list) << "particle " << i << ", kind " << kind;
        EXPECT_EQ(std::memcmp(q.x.data(), probe.x.data(), n * sizeof(dem::Vec3)), 0);
        raised += got;
      }
    EXPECT_GE(raised, 2 * int(n));
    // the list's test raised, the tight one not (its positions where the drift takes them)
    std::vector<dem::Vec3> far(probe.x);
    far[n - 1].x() -= 1.01 * std::sqrt(lim2);
    far[3].y() -= 1.01 * std::sqrt(lim2);
    Particles q = start;
    bool got = true;
    EXPECT_TRUE(dem::simd::kick_first(arrays(q), 0, n, h, dt, 0.7, true, true,
                                      reinterpret_cast<const double*>(far.data()), lim2,
                                      reinterpret_cast<const double*>(probe.x.data()), lim2t, &got));
    EXPECT_FALSE(got);
  });
}

}  // namespace

namespace {

// The particle-level cap of the paper's rolling moment (RollingConstantTorque::limit, added to
// the torque) eight particles at a time against one by one: the same bits, on moments that are
// capped, not capped, zero, and on particles at rest (cap 0).
TEST(Kick, CappedRollingMomentsInLanesSameBitsAsScalar) {
  using Rolling = dem::RollingConstantTorque;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<Real> u(-1, 1);
  const std::size_t n = 8 * 30;
  const Real dt = 1.0349e-8;
  Particles p = make(rng, n);
  std::vector<dem::Vec3> roll(n);
  int capped = 0, kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int kind = int(i % 5);
    if (kind == 0) p.w[i].setZero();  // at rest: cap 0
    // |M| against the cap I |w| / dt: from far below to far above it
    const Real cap = std::sqrt(p.w[i].squaredNorm()) / (p.inv_I[i] * dt);
    const Real scale = kind == 1 ? 0.0 : cap * std::pow(10.0, 2 * u(rng));
    const dem::Vec3 dir(u(rng), u(rng), u(rng));
    roll[i] = kind == 0 ? dir * 1e-12 : dir.normalized() * scale;
    capped += roll[i].norm() > cap;
    kept += roll[i].norm() <= cap;
  }
  ASSERT_GT(capped, 50);
  ASSERT_GT(kept, 50);
  const Particles before = p;
  Particles scalar = p;
  for (std::size_t i = 0; i < n; ++i)
    scalar.t[i] += Rolling::limit(roll[i], scalar.w[i], scalar.inv_I[i], dt);
  for_each_lane_target([&] {
    Particles lanes = before;
    const double* m = reinterpret_cast<const double*>(roll.data());
    dem::simd::add_capped_moments(m, arrays(lanes).w, lanes.inv_I.data(), arrays(lanes).t, 0, 37, dt);
    dem::simd::add_capped_moments(m, arrays(lanes).w, lanes.inv_I.data(), arrays(lanes).t, 37, n, dt);
    EXPECT_EQ(std::memcmp(lanes.t.data(), scalar.t.data(), n * sizeof(dem::Vec3)), 0);
    // what was added: the moment itself below the cap, cut to the cap above it
    for (std::size_t i = 0; i < n; ++i) {
      const Real added = (lanes.t[i] - before.t[i]).norm();
      const Real cap = std::sqrt(lanes.w[i].squaredNorm()) / (lanes.inv_I[i] * dt);
      const Real expect = std::min(roll[i].norm(), cap);
      EXPECT_NEAR(added, expect, 1e-9 * std::max(expect, 1e-30) + 1e-6 * std::abs(before.t[i].norm()))
          << "particle " << i;
    }
  });
}

// The second kick that adds the rolling moments itself (as they are, or capped per particle)
// against the moments added one by one and then the one-by-one kick: the same torques, spins
// and velocities, bit for bit, damped and undamped, on ranges that start and end off a batch.
TEST(Kick, SecondKickWithTheMomentsSameBitsAsMomentsThenKick) {
  using Rolling = dem::RollingConstantTorque;
  const Real dt = 1.0349e-8, h = 0.5 * dt, alpha = 0.7;
  for (bool capped : {false, true}) {
    for (bool damp : {false, true}) {
      std::mt19937_64 rng(23);
      std::uniform_real_distribution<Real> u(-1, 1);
      const std::size_t n = 8 * 30 + 5;
      Particles start = make(rng, n);
      std::vector<dem::Vec3> roll(n);
      int cut = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (i % 7 == 0) start.w[i].setZero();  // at rest: cap 0
        const Real cap = std::sqrt(start.w[i].squaredNorm()) / (start.inv_I[i] * dt);
        const dem::Vec3 dir(u(rng), u(rng), u(rng));
        roll[i] = i % 7 == 0 ? dir * 1e-12 : dir.normalized() * (cap * std::pow(10.0, 2 * u(rng)));
        cut += roll[i].norm() > cap;
      }
      ASSERT_GT(cut, 40);
      Particles scalar = start;
      for (std::size_t i = 0; i < n; ++i)
        scalar.t[i] += capped ? Rolling::limit(roll[i], scalar.w[i], scalar.inv_I[i], dt) : roll[i];
      damp ? dem::kick::second<true, true>(scalar, 0, n, h, dt, alpha)
           : dem::kick::second<false, true>(scalar, 0, n, h, dt, alpha);
      for_each_lane_target([&] {
        Particles lanes = start;
        const double* m = reinterpret_cast<const double*>(roll.data());
        for (std::size_t b : {std::size_t(0), std::size_t(13), std::size_t(171)}) {
          const std::size_t e = b == 0 ? 13 : (b == 13 ? 171 : n);
          EXPECT_FALSE(dem::simd::kick_second(arrays(lanes), b, e, h, dt, alpha, damp, true, m, capped));
        }
        EXPECT_TRUE(same_bits(lanes, scalar)) << "capped " << capped << ", damped " << damp;
        EXPECT_EQ(std::memcmp(lanes.t.data(), scalar.t.data(), n * sizeof(dem::Vec3)), 0)
            << "the torques, capped " << capped << ", damped " << damp;
        EXPECT_NE(std::memcmp(lanes.t.data(), start.t.data(), n * sizeof(dem::Vec3)), 0) << "the moments were added";
      });
    }
  }
}

}  // namespace
