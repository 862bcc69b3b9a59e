// The parallel bonds' lane kernel (simd/bond_kernels.cpp) and BondSet's array state, against
// a reference: the bond update as it was written with one Vec3 per bond (RefBonds below, the
// same operations in the same order), bit for bit. A bonded block of particles with random
// motions that cover every branch — fresh bonds (zero loads kept as they are), spins of exactly
// zero (no turn), half turns of 1e-3 rad or more (std::cos and std::sin), axes that turn by
// more than ~0.2 degrees in a step (the root branch of rotate_into_plane), breaks in tension
// and in shear, a re-sort of the particles — runs on every SIMD target this CPU has and on the
// scalar path, with 1, 2 and 3 threads (blocks that split batches differently, and a scalar
// tail). Compared after every step: the forces and torques on the particles, every bond's
// loads and state; at the end the break log and the counts. A checkpoint of the bonds written
// mid-run holds the reference's fields in the same bytes (the layout of one Vec3 per bond), and
// the run resumed from it continues to the same bits.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bonds/parallel_bond.hpp"
#include "contact/tangential_mindlin_deresiewicz.hpp"
#include "io/archive.hpp"
#include "simd/dispatch.hpp"
#include "simd_targets.hpp"

namespace {

using dem::BreakMode;
using dem::Index;
using dem::Real;
using dem::Vec3;

template <class T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}
bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(Vec3)) == 0; }

/// The bond update with one Vec3 per bond, one bond at a time: the reference the array state
/// and the lanes must reproduce bit for bit.
struct RefBonds {
  dem::BondSpec spec;
  std::vector<Index> a, b;
  std::vector<std::int64_t> id_a, id_b;
  std::vector<Real> rb, l0, fn, mt;
  std::vector<Vec3> fs, mb;
  std::vector<BreakMode> state;
  std::vector<Vec3> f, ma, mb_end;
  std::vector<std::uint8_t> now;
  std::vector<Real> sig, tau;
  std::vector<Index> first, list, second, list2;
  std::size_t indexed_n = 0;
  long intact = 0, n_tension = 0, n_shear = 0;
  std::vector<dem::BondBreak> breaks;

  void add(const dem::Particles& p, Index i, Index j, Real r) {
    a.push_back(i);
    b.push_back(j);
    id_a.push_back(p.id[i]);
    id_b.push_back(p.id[j]);
    rb.push_back(r);
    l0.push_back((p.x[j] - p.x[i]).norm());
    fn.push_back(0);
    mt.push_back(0);
    fs.push_back(Vec3::Zero());
    mb.push_back(Vec3::Zero());
    state.push_back(BreakMode::Intact);
    f.push_back(Vec3::Zero());
    ma.push_back(Vec3::Zero());
    mb_end.push_back(Vec3::Zero());
    sig.push_back(0);
    tau.push_back(0);
    ++intact;
    indexed_n = 0;
  }
  void remap(const std::vector<Index>& order) {
    std::vector<Index> inv(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) inv[order[k]] = Index(k);
    for (std::size_t k = 0; k < a.size(); ++k) {
      a[k] = inv[a[k]];
      b[k] = inv[b[k]];
    }
    indexed_n = 0;
  }
  void index() {
    std::size_t n = 0;
    for (std::size_t k = 0; k < a.size(); ++k) n = std::max<std::size_t>(n, std::max(a[k], b[k]) + 1);
    auto csr = [&](const std::vector<Index>& end, std::vector<Index>& start, std::vector<Index>& l) {
      start.assign(n + 1, 0);
      for (Index e : end) ++start[e + 1];
      for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
      l.resize(end.size());
      std::vector<Index> fill(start.begin(), start.end() - 1);
      for (std::size_t k = 0; k < end.size(); ++k) l[fill[end[k]]++] = Index(k);
    };
    csr(a, first, list);
    csr(b, second, list2);
    indexed_n = n;
  }
  void apply(dem::Particles& p, Real dt, Real time, long step, Real top_z) {
    const std::size_t nb = a.size();
    if (nb == 0) return;
    if (indexed_n == 0) index();
    const Real sb = spec.strength, psi = spec.stiffness_ratio, yb = spec.youngs;
    now.assign(nb, 0);
    for (std::size_t k = 0; k < nb; ++k) {
      if (state[k] != BreakMode::Intact) continue;
      const Index i = a[k], j = b[k];
      const Vec3 d = p.x[j] - p.x[i];
      const Real len = d.norm();
      const Vec3 n = d / len;
      const Vec3 dm = d - (0.5 * dt) * (p.v[j] - p.v[i]);
      const Real len_m = dm.norm();
      const Vec3 nm = dm / len_m;
      Vec3 s = dem::detail::rotate_into_plane(fs[k], nm);
      Vec3 m_b = dem::detail::rotate_into_plane(mb[k], nm);
      const Real half = 0.25 * (p.w[i] + p.w[j]).dot(nm) * dt;
      Real c, sn;
      if (std::abs(half) < 1e-3) {
        const Real h2 = half * half;
        c = 1 - h2 * (0.5 - h2 * (1.0 / 24));
        sn = half * (1 - h2 * (1.0 / 6 - h2 * (1.0 / 120)));
      } else {
        c = std::cos(half);
        sn = std::sin(half);
      }
      auto spin = [&](Vec3& v) { v = c * v + sn * nm.cross(v); };
      if (half != 0) {
        spin(s);
        spin(m_b);
      }
      const Vec3 vrel = p.v[i] - p.v[j] + (p.w[i] + p.w[j]).cross(0.5 * len_m * nm);
      const Real vn = vrel.dot(nm);
      const Vec3 vs = vrel - vn * nm;
      const Vec3 wrel = p.w[i] - p.w[j];
      const Real wn = wrel.dot(nm);
      const Vec3 wt = wrel - wn * nm;
      const Real r = rb[k], r2 = r * r;
      const Real area = dem::kPi * r2, inertia = 0.25 * dem::kPi * r2 * r2, polar = 2 * inertia;
      const Real kn = yb / l0[k], kt = kn / psi;
      Real fnk = fn[k] + kn * area * vn * dt;
      s -= kt * area * vs * dt;
      const Real mtk = mt[k] - kt * polar * wn * dt;
      m_b -= kn * inertia * wt * dt;
      if (half != 0) {
        spin(s);
        spin(m_b);
      }
      s = dem::detail::rotate_into_plane(s, n);
      m_b = dem::detail::rotate_into_plane(m_b, n);
      const Real sigma = -fnk / area + m_b.norm() * r / inertia;
      const Real shear = s.norm() / area + std::abs(mtk) * r / polar;
      if (sigma >= sb || shear >= sb) {
        state[k] = sigma >= shear ? BreakMode::Tension : BreakMode::Shear;
        now[k] = 1;
        sig[k] = sigma;
        tau[k] = shear;
        fn[k] = mt[k] = 0;
        fs[k] = mb[k] = f[k] = ma[k] = mb_end[k] = Vec3::Zero();
        continue;
      }
      fn[k] = fnk;
      fs[k] = s;
      mt[k] = mtk;
      mb[k] = m_b;
      const Vec3 lever = (0.5 * len) * n.cross(s);
      const Vec3 m = mtk * n + m_b;
      f[k] = s - fnk * n;
      ma[k] = m + lever;
      mb_end[k] = lever - m;
    }
    for (std::size_t k = 0; k < nb; ++k) {
      if (!now[k]) continue;
      --intact;
      (state[k] == BreakMode::Tension ? n_tension : n_shear)++;
      const Vec3 d = p.x[b[k]] - p.x[a[k]];
      const Real cz = std::min<Real>(1, std::abs(d.z()) / d.norm());
      breaks.push_back({time, step, id_a[k], id_b[k], state[k], std::acos(cz) * 180 / dem::kPi, top_z, sig[k],
                        tau[k]});
    }
    const std::size_t n = std::min(indexed_n, p.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (first[i] == first[i + 1] && second[i] == second[i + 1]) continue;
      Vec3 fi = Vec3::Zero(), t = Vec3::Zero();
      for (Index q = first[i]; q < first[i + 1]; ++q) {
        fi += f[list[q]];
        t += ma[list[q]];
      }
      for (Index q = second[i]; q < second[i + 1]; ++q) {
        fi -= f[list2[q]];
        t += mb_end[list2[q]];
      }
      p.f[i] += fi;
      p.t[i] += t;
    }
  }
  /// The checkpoint's fields in BondSet::state's order, up to the break log (whose records
  /// are written with their padding bytes: compared field by field instead).
  std::string checkpoint_before_breaks() {
    dem::ArchiveOut o;
    o.io(a); o.io(b); o.io(id_a); o.io(id_b); o.io(rb); o.io(l0); o.io(fn); o.io(mt);
    o.io(fs); o.io(mb); o.io(state); o.io(f); o.io(ma); o.io(mb_end); o.io(sig); o.io(tau);
    o.io(intact); o.io(n_tension); o.io(n_shear);
    return o.bytes();
  }
  /// Whether a BondSet checkpoint holds this state: the same bytes up to the break log, then
  /// the log's length and size.
  bool same_checkpoint(const std::string& bytes) {
    const std::string head = checkpoint_before_breaks();
    std::uint64_t count = 0;
    if (bytes.size() < head.size() + sizeof count) return false;
    std::memcpy(&count, bytes.data() + head.size(), sizeof count);
    return bytes.compare(0, head.size(), head) == 0 && count == breaks.size() &&
           bytes.size() == head.size() + sizeof count + count * sizeof(dem::BondBreak);
  }
};

constexpr Real kDt = 1e-7;
constexpr Real kR = 25e-6;
constexpr int kNx = 7, kNy = 6, kNz = 5;  // 210 particles, 533 bonds: not a multiple of 8
constexpr long kSteps = 160;

/// A jittered cubic block of touching particles, bonded to their lattice neighbours, with
/// motions chosen per particle to reach every branch of the update.
struct Scene {
  dem::Particles p;
  std::vector<std::pair<Index, Index>> pairs;
  std::vector<Real> radii;
};

Scene make_scene(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<Real> u(-1, 1);
  Scene s;
  const int n = kNx * kNy * kNz;
  const Vec3 fast_spin = 1.5e5 * Vec3(0.3, -0.8, 0.5);  // shared: bonds between two of them turn rigidly
  s.p.resize(n);
  auto at = [](int x, int y, int z) { return Index((z * kNy + y) * kNx + x); };
  for (int z = 0; z < kNz; ++z)
    for (int y = 0; y < kNy; ++y)
      for (int x = 0; x < kNx; ++x) {
        const Index i = at(x, y, z);
        s.p.id[i] = 1000 + i;
        s.p.r[i] = kR * (1 + 0.05 * u(rng));
        s.p.x[i] = 2 * kR * Vec3(x, y, z) + 0.05 * kR * Vec3(u(rng), u(rng), u(rng));
        const int kind = int(8 * (0.5 + 0.5 * u(rng)));
        Vec3 v = 0.02 * Vec3(u(rng), u(rng), u(rng)), w = 500 * Vec3(u(rng), u(rng), u(rng));
        if (kind == 0) w.setZero();                               // with a still partner: no turn
        if (kind == 1) w = fast_spin;                             // half turns >= 1e-3 rad
        if (kind == 2) v = 4.0 * Vec3(u(rng), u(rng), u(rng));    // axes turning fast: the root
        if (kind == 3) v = 0.3 * Vec3(u(rng), u(rng), u(rng));    // loads that break soon
        s.p.v[i] = v;
        s.p.w[i] = w;
      }
  // several still particles side by side (spin exactly zero on their bonds)
  for (int x = 0; x < kNx; ++x) s.p.w[at(x, 0, 0)].setZero();
  s.p.set_mass(5170, 1);
  for (int z = 0; z < kNz; ++z)
    for (int y = 0; y < kNy; ++y)
      for (int x = 0; x < kNx; ++x) {
        const Index i = at(x, y, z);
        auto bond = [&](Index j) {
          s.pairs.push_back({i, j});
          s.radii.push_back(0.68 * std::min(s.p.r[i], s.p.r[j]));
        };
        if (x + 1 < kNx) bond(at(x + 1, y, z));
        if (y + 1 < kNy) bond(at(x, y + 1, z));
        if (z + 1 < kNz) bond(at(x, y, z + 1));
        if (x + 1 < kNx && y + 1 < kNy && (x + y + z) % 3 == 0) bond(at(x + 1, y + 1, z));  // diagonals
      }
  return s;
}

dem::BondSpec spec() {
  dem::BondSpec s;
  s.youngs = 200e6;
  s.stiffness_ratio = 2.5;
  s.strength = 2.0e6;  // weak: bonds break in both modes within the run
  s.radius_reading = "min_radius";
  return s;
}

struct Threads {
  int saved = omp_get_max_threads();
  explicit Threads(int n) { omp_set_num_threads(n); }
  ~Threads() { omp_set_num_threads(saved); }
};

/// One step of the scene's motion: positions drift by v dt, forces and torques start at zero.
void drift(dem::Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] += kDt * p.v[i];
    p.f[i].setZero();
    p.t[i].setZero();
  }
}

/// The scene run with BondSet and with the reference side by side, compared after every step;
/// at step `resort` the particles are reversed and both bond sets remapped; at step `ckpt` the
/// bonds' checkpoint is compared with the reference's and the rest of the run continues from
/// a BondSet restored from it.
void compare_run(int threads, long resort = 70, long ckpt = 110) {
  SCOPED_TRACE("threads " + std::to_string(threads));
  const Threads use(threads);
  Scene s = make_scene(11);
  dem::Particles pa = s.p, pb = s.p;
  dem::BondSet bonds(spec());
  RefBonds ref;
  ref.spec = spec();
  for (std::size_t q = 0; q < s.pairs.size(); ++q) {
    bonds.add(pa, s.pairs[q].first, s.pairs[q].second, s.radii[q]);
    ref.add(pb, s.pairs[q].first, s.pairs[q].second, s.radii[q]);
  }
  ASSERT_NE(bonds.size() % 8, 0u) << "the scene must leave a scalar tail";
  bool far_turn = false, no_turn = false;
  for (long step = 1; step <= kSteps; ++step) {
    if (step == resort) {
      std::vector<Index> order(pa.size());
      for (std::size_t k = 0; k < order.size(); ++k) order[k] = Index(order.size() - 1 - k);
      pa.permute(order);
      pb.permute(order);
      bonds.remap(order);
      ref.remap(order);
    }
    if (step == ckpt) {
      dem::ArchiveOut o;
      bonds.state(o);
      ASSERT_TRUE(ref.same_checkpoint(o.bytes())) << "the checkpoint's bytes at step " << step;
      dem::BondSet restored(spec());
      dem::ArchiveIn in(o.bytes());
      restored.state(in);
      ASSERT_TRUE(in.done());
      bonds = restored;
    }
    for (std::size_t k = 0; k < ref.a.size(); ++k) {
      if (ref.state[k] != BreakMode::Intact) continue;
      const Index i = ref.a[k], j = ref.b[k];
      const Vec3 dm = (pb.x[j] + kDt * pb.v[j]) - (pb.x[i] + kDt * pb.v[i]);
      const Real half = 0.25 * (pb.w[i] + pb.w[j]).dot(dm.normalized()) * kDt;
      far_turn |= std::abs(half) >= 1e-3;
      no_turn |= half == 0;
    }
    drift(pa);
    drift(pb);
    bonds.apply(pa, kDt, step * kDt, step, 1e-3 + step * 1e-9);
    ref.apply(pb, kDt, step * kDt, step, 1e-3 + step * 1e-9);
    for (std::size_t i = 0; i < pa.size(); ++i) {
      ASSERT_TRUE(same_bits(pa.f[i], pb.f[i])) << "force on particle " << i << " at step " << step;
      ASSERT_TRUE(same_bits(pa.t[i], pb.t[i])) << "torque on particle " << i << " at step " << step;
    }
    const dem::BondSet& cb = bonds;
    for (std::size_t k = 0; k < ref.a.size(); ++k) {
      ASSERT_EQ(cb.state(k), ref.state[k]) << "bond " << k << " at step " << step;
      ASSERT_TRUE(same_bits(bonds.fn(k), ref.fn[k])) << "F_n of bond " << k << " at step " << step;
      ASSERT_TRUE(same_bits(bonds.mt(k), ref.mt[k])) << "M_t of bond " << k << " at step " << step;
      ASSERT_TRUE(same_bits(bonds.fs(k), ref.fs[k])) << "F_s of bond " << k << " at step " << step;
      ASSERT_TRUE(same_bits(bonds.mb(k), ref.mb[k])) << "M_b of bond " << k << " at step " << step;
    }
  }
  EXPECT_TRUE(far_turn) << "no half turn of 1e-3 rad or more: the libm branch is not covered";
  EXPECT_TRUE(no_turn) << "no bond without a turn";
  EXPECT_EQ(bonds.intact(), ref.intact);
  EXPECT_EQ(bonds.broken(BreakMode::Tension), ref.n_tension);
  EXPECT_EQ(bonds.broken(BreakMode::Shear), ref.n_shear);
  EXPECT_GT(ref.n_tension, 0) << "no bond broke in tension";
  EXPECT_GT(ref.n_shear, 0) << "no bond broke in shear";
  EXPECT_GT(ref.intact, long(ref.a.size() / 4)) << "most bonds should survive to keep the lanes busy";
  ASSERT_EQ(bonds.breaks().size(), ref.breaks.size());
  for (std::size_t q = 0; q < ref.breaks.size(); ++q) {
    const dem::BondBreak &x = bonds.breaks()[q], &y = ref.breaks[q];
    EXPECT_TRUE(same_bits(x.time, y.time) && x.step == y.step && x.i == y.i && x.j == y.j && x.mode == y.mode &&
                same_bits(x.angle_deg, y.angle_deg) && same_bits(x.top_z, y.top_z) && same_bits(x.sigma, y.sigma) &&
                same_bits(x.tau, y.tau))
        << "break record " << q;
  }
  {
    dem::ArchiveOut o;
    bonds.state(o);
    EXPECT_TRUE(ref.same_checkpoint(o.bytes())) << "the checkpoint's bytes at the end";
  }
  EXPECT_TRUE(same_bits(bonds.energy(), [&] {
    dem::ArchiveOut o;
    bonds.state(o);
    dem::BondSet again(spec());
    dem::ArchiveIn in(o.bytes());
    again.state(in);
    return again.energy();
  }()));
}

TEST(BondLanes, EveryTargetMatchesTheReferenceBitForBit) {
  dem::test::for_each_lane_target([] {
    for (int threads : {1, 2, 3}) compare_run(threads);
  });
}

TEST(BondLanes, ScalarPathMatchesTheReferenceBitForBit) {
  const dem::simd::Target before = dem::simd::active();
  dem::simd::force(dem::simd::Target::kScalar);
  for (int threads : {1, 2, 3}) compare_run(threads);
  dem::simd::force(before);
}

}  // namespace
