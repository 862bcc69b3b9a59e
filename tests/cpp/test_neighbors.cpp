// Verlet list (solver/neighbors/verlet_list.*): the cell-grid half list must hold
// exactly the pairs of the O(N^2) definition, with consistent CSR gather indices,
// the same list whatever the thread count, and the skin/2 rebuild criterion.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/particles.hpp"
#include "core/rng.hpp"
#include "neighbors/verlet_list.hpp"

namespace {

using dem::Index;
using dem::Particles;
using dem::Real;
using dem::Vec3;
using IdPairs = std::vector<std::pair<std::int64_t, std::int64_t>>;

constexpr Real kRmin = 12.5e-6;  // diameters 25-75 um: size ratio 3
constexpr Real kRmax = 37.5e-6;
constexpr Real kSkin = 0.25 * 2 * kRmin;  // the scene default: 0.25 diameter_min
constexpr Real kDensity = 5170;

/// Restores the OpenMP thread count on scope exit.
struct ThreadGuard {
  int saved = omp_get_max_threads();
  ~ThreadGuard() { omp_set_num_threads(saved); }
};

void finish(Particles& p) {
  for (std::size_t k = 0; k < p.size(); ++k) p.id[k] = static_cast<std::int64_t>(k);
  p.set_mass(kDensity, 1e3);
}

/// Random (overlapping allowed) polydisperse spheres in a cylinder of radius rc about
/// z, 0 <= z <= height, at roughly the given volume fraction. A fraction of them
/// touch the die, the bottom or the top exactly, as particles pressed on walls do.
Particles in_cylinder(std::size_t n, Real phi, std::uint64_t seed) {
  dem::Rng rng(seed);
  Particles p;
  p.resize(n);
  Real vol = 0;
  for (std::size_t k = 0; k < n; ++k) {
    p.r[k] = rng.uniform(kRmin, kRmax);
    vol += 4.0 / 3.0 * dem::kPi * std::pow(p.r[k], 3);
  }
  // aspect height = 2 rc
  const Real rc = std::cbrt(vol / phi / (2 * dem::kPi));
  const Real h = 2 * rc;
  for (std::size_t k = 0; k < n; ++k) {
    const Real r = p.r[k];
    Real rr = (rc - r) * std::sqrt(rng.uniform());
    const Real th = 2 * dem::kPi * rng.uniform();
    Real z = r + (h - 2 * r) * rng.uniform();
    switch (k % 10) {
      case 0: rr = rc - r; break;  // on the die
      case 1: z = r; break;        // on the bottom punch
      case 2: z = h - r; break;    // under the top punch
      case 3: rr = rc - r; z = r; break;  // in the corner
      default: break;
    }
    p.x[k] = Vec3(rr * std::cos(th), rr * std::sin(th), z);
  }
  finish(p);
  return p;
}

/// Random polydisperse spheres in an axis-aligned box, with some exactly on its faces,
/// edges and corners.
Particles in_box(std::size_t n, const Vec3& size, std::uint64_t seed) {
  dem::Rng rng(seed);
  Particles p;
  p.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    p.r[k] = rng.uniform(kRmin, kRmax);
    Vec3 x(size.x() * rng.uniform(), size.y() * rng.uniform(), size.z() * rng.uniform());
    if (k % 7 == 0) x[k % 3] = 0;
    if (k % 11 == 0) x[(k + 1) % 3] = size[(k + 1) % 3];
    if (k % 13 == 0) x = Vec3(rng.uniform() < 0.5 ? 0 : size.x(), rng.uniform() < 0.5 ? 0 : size.y(),
                              rng.uniform() < 0.5 ? 0 : size.z());
    p.x[k] = x;
  }
  finish(p);
  return p;
}

/// The cell grid VerletList::build uses (replicated from verlet_list.cpp: lower
/// corner, cells per axis and their widths >= 2 r_max + skin + reach).
struct Grid {
  Vec3 lo, hi, w;
  std::array<long, 3> nc;
  Real min_width;
};
Grid builder_grid(const Particles& p, Real skin, Real reach) {
  Grid g;
  g.lo = Vec3::Constant(1e300);
  g.hi = Vec3::Constant(-1e300);
  Real rmax = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    g.lo = g.lo.cwiseMin(p.x[k]);
    g.hi = g.hi.cwiseMax(p.x[k]);
    rmax = std::max(rmax, p.r[k]);
  }
  Real cell = 2 * rmax + skin + reach;
  g.min_width = cell;
  const Vec3 ext = (g.hi - g.lo).cwiseMax(cell);
  auto count = [&](Real c) {
    return std::array<long, 3>{std::max(1L, long(ext.x() / c)), std::max(1L, long(ext.y() / c)),
                               std::max(1L, long(ext.z() / c))};
  };
  g.nc = count(cell);
  while (double(g.nc[0]) * g.nc[1] * g.nc[2] > 2.0 * p.size() + 8) {
    cell *= 1.26;
    g.nc = count(cell);
  }
  for (int d = 0; d < 3; ++d) g.w[d] = ext[d] / g.nc[d];
  return g;
}

IdPairs list_ids(const Particles& p, const dem::PairList& l) {
  IdPairs out;
  for (std::size_t k = 0; k < l.size(); ++k) {
    const auto a = p.id[l.i[k]], b = p.id[l.j[k]];
    out.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string describe_diff(const IdPairs& got, const IdPairs& want, const Particles& p, Real skin,
                          Real reach) {
  std::vector<std::size_t> at(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) at[p.id[k]] = k;
  IdPairs missing, extra;
  std::set_difference(want.begin(), want.end(), got.begin(), got.end(), std::back_inserter(missing));
  std::set_difference(got.begin(), got.end(), want.begin(), want.end(), std::back_inserter(extra));
  std::string s = "list " + std::to_string(got.size()) + " pairs, brute force " +
                  std::to_string(want.size()) + "; missing " + std::to_string(missing.size()) +
                  ", extra " + std::to_string(extra.size());
  auto show = [&](const char* what, const IdPairs& v) {
    for (std::size_t k = 0; k < std::min<std::size_t>(v.size(), 5); ++k) {
      const auto a = at[v[k].first], b = at[v[k].second];
      const Real dist = (p.x[a] - p.x[b]).norm(), cut = p.r[a] + p.r[b] + skin + reach;
      s += "\n  " + std::string(what) + " (" + std::to_string(v[k].first) + ", " +
           std::to_string(v[k].second) + "): distance/cutoff - 1 = " + std::to_string(dist / cut - 1);
    }
  };
  show("missing", missing);
  show("extra", extra);
  return s;
}

/// Structural invariants of the list after a build of `p` (already permuted).
void check_csr(const Particles& p, const dem::PairList& l) {
  const Index n = static_cast<Index>(p.size());
  const Index np = static_cast<Index>(l.size());
  ASSERT_EQ(l.j.size(), l.i.size());
  ASSERT_EQ(l.rsum.size(), l.i.size());
  ASSERT_EQ(l.r_star.size(), l.i.size());
  ASSERT_EQ(l.m_star.size(), l.i.size());
  ASSERT_EQ(l.first_start.size(), std::size_t(n) + 1);
  ASSERT_EQ(l.second_start.size(), std::size_t(n) + 1);
  ASSERT_EQ(l.second_pair.size(), l.i.size());
  ASSERT_EQ(l.first_start[0], 0);
  ASSERT_EQ(l.first_start[n], np);
  ASSERT_EQ(l.second_start[0], 0);
  ASSERT_EQ(l.second_start[n], np);
  for (Index a = 0; a < n; ++a) {
    ASSERT_LE(l.first_start[a], l.first_start[a + 1]);
    ASSERT_LE(l.second_start[a], l.second_start[a + 1]);
    for (Index k = l.first_start[a]; k < l.first_start[a + 1]; ++k) {
      ASSERT_EQ(l.i[k], a) << "pair " << k << " lies in row " << a;
      ASSERT_GT(l.j[k], a) << "half list: i < j";
      ASSERT_LT(l.j[k], n);
      if (k > l.first_start[a]) {
        ASSERT_LT(l.j[k - 1], l.j[k]) << "row " << a << " sorted, no duplicates";
      }
    }
  }
  // second_pair: every pair exactly once, under its second particle, ascending.
  std::vector<int> seen(np, 0);
  for (Index b = 0; b < n; ++b)
    for (Index e = l.second_start[b]; e < l.second_start[b + 1]; ++e) {
      const Index k = l.second_pair[e];
      ASSERT_GE(k, 0);
      ASSERT_LT(k, np);
      ASSERT_EQ(l.j[k], b) << "second_pair entry " << e << " filed under particle " << b;
      if (e > l.second_start[b]) {
        ASSERT_LT(l.second_pair[e - 1], k) << "ascending for particle " << b;
      }
      ++seen[k];
    }
  for (Index k = 0; k < np; ++k) ASSERT_EQ(seen[k], 1) << "pair " << k << " in second_pair";
  // per-pair constants
  for (Index k = 0; k < np; ++k) {
    const Index a = l.i[k], b = l.j[k];
    ASSERT_DOUBLE_EQ(l.rsum[k], p.r[a] + p.r[b]);
    ASSERT_DOUBLE_EQ(l.r_star[k], p.r[a] * p.r[b] / (p.r[a] + p.r[b]));
    ASSERT_DOUBLE_EQ(l.m_star[k], 1.0 / (p.inv_m[a] + p.inv_m[b]));
  }
}

/// Build, then compare with brute force and check the permutation and the CSR.
void check_against_brute_force(Particles p, Real skin, Real reach, const std::string& what) {
  SCOPED_TRACE(what);
  const Particles orig = p;
  const IdPairs want = dem::brute_force_pairs(orig, skin, reach);
  dem::VerletList vl(skin, reach);
  dem::PairList l;
  const std::vector<Index> order = vl.build(p, l);
  ASSERT_EQ(vl.builds(), 1);
  // the permutation is the one applied
  ASSERT_EQ(order.size(), orig.size());
  std::vector<Index> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < sorted.size(); ++k) ASSERT_EQ(sorted[k], Index(k)) << "not a permutation";
  for (std::size_t k = 0; k < order.size(); ++k) {
    ASSERT_EQ(p.id[k], orig.id[order[k]]);
    ASSERT_EQ(p.x[k], orig.x[order[k]]);
    ASSERT_EQ(p.r[k], orig.r[order[k]]);
    ASSERT_EQ(p.inv_m[k], orig.inv_m[order[k]]);
  }
  const IdPairs got = list_ids(p, l);
  ASSERT_TRUE(got == want) << describe_diff(got, want, p, skin, reach);
  check_csr(p, l);
  // the same particles as input again: building twice gives the same list
  dem::PairList l2;
  vl.build(p, l2);
  EXPECT_TRUE(list_ids(p, l2) == want);
}

}  // namespace

TEST(NeighborList, MatchesBruteForceDenseCylinder) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Particles p = in_cylinder(2000, 0.6, seed);
    check_against_brute_force(p, kSkin, 0, "dense cylinder seed " + std::to_string(seed));
  }
}

TEST(NeighborList, MatchesBruteForceLooseCylinder) {
  for (std::uint64_t seed : {4u, 5u}) {
    check_against_brute_force(in_cylinder(500, 0.1, seed), kSkin, 0,
                              "loose cylinder seed " + std::to_string(seed));
    // so loose that the builder widens its cells (grid capped at ~2 cells per particle)
    Particles q = in_cylinder(700, 0.002, seed);
    const Grid g = builder_grid(q, kSkin, 0);
    EXPECT_GT(g.w.minCoeff(), 1.25 * g.min_width) << "meant to exercise the widened cells";
    check_against_brute_force(q, kSkin, 0, "very loose cylinder seed " + std::to_string(seed));
  }
}

TEST(NeighborList, MatchesBruteForceBoxWithReachAndSkins) {
  for (std::uint64_t seed : {6u, 7u}) {
    const Particles p = in_box(1500, Vec3(0.6e-3, 0.4e-3, 0.9e-3), seed);
    check_against_brute_force(p, kSkin, 0, "box seed " + std::to_string(seed));
    check_against_brute_force(p, kSkin, 10e-6, "box with reach, seed " + std::to_string(seed));
    check_against_brute_force(p, 3 * kSkin, 0, "box, wide skin, seed " + std::to_string(seed));
    // a flat box: one cell layer in z
    check_against_brute_force(in_box(800, Vec3(1.5e-3, 1.5e-3, 0.05e-3), seed), kSkin, 0,
                              "flat box seed " + std::to_string(seed));
  }
}

// With a sticky set (the pairs bridges hold): every pair within R_i + R_j + skin, and beyond
// it only the sticky pairs within the reach; a sticky pair beyond the reach is not listed.
TEST(NeighborList, StickyPairsAloneBeyondTheSkin) {
  const Real reach = 15e-6;
  for (std::uint64_t seed : {13u, 14u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    Particles p = in_box(1500, Vec3(0.6e-3, 0.4e-3, 0.9e-3), seed);
    const IdPairs skin_pairs = dem::brute_force_pairs(p, kSkin, 0);
    const IdPairs reach_pairs = dem::brute_force_pairs(p, kSkin, reach);
    const IdPairs far_pairs = dem::brute_force_pairs(p, kSkin, 3 * reach);
    ASSERT_GT(reach_pairs.size(), skin_pairs.size() + 50) << "meant to have pairs in the band";
    // every third pair of the wide cutoff is sticky: some within the skin, some in the
    // band, some beyond the reach
    std::vector<std::uint64_t> sticky;
    for (std::size_t k = 0; k < far_pairs.size(); k += 3)
      sticky.push_back(dem::pair_key(far_pairs[k].first, far_pairs[k].second));
    std::sort(sticky.begin(), sticky.end());
    const std::set<IdPairs::value_type> in_skin(skin_pairs.begin(), skin_pairs.end());
    IdPairs want;
    for (const auto& pr : reach_pairs)
      if (in_skin.count(pr) ||
          std::binary_search(sticky.begin(), sticky.end(), dem::pair_key(pr.first, pr.second)))
        want.push_back(pr);
    ASSERT_LT(want.size(), reach_pairs.size());
    ASSERT_GT(want.size(), skin_pairs.size());
    dem::VerletList vl(kSkin, reach);
    dem::PairList l;
    vl.build(p, l, &sticky);
    const IdPairs got = list_ids(p, l);
    ASSERT_TRUE(got == want) << describe_diff(got, want, p, kSkin, reach);
    check_csr(p, l);
  }
}

TEST(NeighborList, ParticlesExactlyOnCellBoundaries) {
  // Positions at the cell faces of the builder's grid, and partners just inside and
  // just outside the cutoff across those faces. Boxes many cells long make the cell
  // width tight (ext / floor(ext / c) close to c), so a grid narrower than the
  // cutoff would lose pairs.
  struct Case {
    int cx, cy, cz;
    Real reach;
    std::uint64_t seed;
  };
  for (const Case cs : {Case{8, 8, 8, 0, 8}, Case{40, 3, 3, 0, 9}, Case{3, 3, 40, 0, 10},
                        Case{8, 8, 8, 10e-6, 11}, Case{3, 40, 3, 10e-6, 12}}) {
    const std::string what = "box " + std::to_string(cs.cx) + "x" + std::to_string(cs.cy) + "x" +
                             std::to_string(cs.cz) + " cells, reach " + std::to_string(cs.reach) +
                             ", seed " + std::to_string(cs.seed);
    SCOPED_TRACE(what);
    // corners at 0 and at exact multiples of the cell width 2 r_max + skin + reach fix
    // lo/hi, so the grid has unenlarged cells of exactly that width
    const Real c = 2 * kRmax + kSkin + cs.reach;
    const Vec3 size(cs.cx * c, cs.cy * c, cs.cz * c);
    Particles p = in_box(1200, size, cs.seed);
    p.r[0] = kRmax;  // r_max present exactly
    p.x[0] = Vec3::Zero();
    p.x[1] = size;
    const Grid g = builder_grid(p, kSkin, cs.reach);
    ASSERT_EQ(g.nc[0], cs.cx);
    ASSERT_EQ(g.nc[1], cs.cy);
    ASSERT_EQ(g.nc[2], cs.cz);
    for (int d = 0; d < 3; ++d) ASSERT_DOUBLE_EQ(g.w[d], c);
    dem::Rng rng(cs.seed * 77);
    std::size_t k = 2;
    auto face = [&](int d) { return g.lo[d] + g.w[d] * std::floor(rng.uniform() * (g.nc[d] + 1)); };
    // single coordinates, edges and corners on faces
    for (; k < 400; ++k) {
      Vec3 x = p.x[k];
      const int d = int(k % 3);
      x[d] = face(d);
      if (k % 4 == 0) x[(d + 1) % 3] = face((d + 1) % 3);
      if (k % 8 == 0) x = Vec3(face(0), face(1), face(2));
      p.x[k] = x.cwiseMax(g.lo).cwiseMin(g.hi);
    }
    // pairs from a face point, across it or along it, at these fractions of their cutoff
    const Real fr[] = {1 - 1e-9, 1 - 1e-12, 1 + 1e-12, 1 - 1e-3, 0.5};
    for (std::size_t q = 0; k + 1 < 1100; k += 2, ++q) {
      const int d = int(q % 3);
      const Vec3 a = Vec3(face(0), face(1), face(2))
                         .cwiseMax(g.lo + Vec3::Constant(c))
                         .cwiseMin(g.hi - Vec3::Constant(c));
      p.r[k] = kRmax;
      p.r[k + 1] = (q / 5) % 2 ? kRmax : rng.uniform(kRmin, kRmax);
      // the builder's cutoff, summed in its order
      const Real cut = p.r[k] + p.r[k + 1] + (kSkin + cs.reach);
      Vec3 b = a;
      const Real sign = rng.uniform() < 0.5 ? -1 : 1;
      b[d] += sign * fr[q % 5] * cut;
      if (b[d] < g.lo[d] || b[d] > g.hi[d]) b[d] = a[d] - sign * fr[q % 5] * cut;  // stay inside
      p.x[k] = a;
      p.x[k + 1] = b;
    }
    p.set_mass(kDensity, 1e3);
    const Grid g2 = builder_grid(p, kSkin, cs.reach);
    ASSERT_EQ(g2.lo, g.lo);
    ASSERT_EQ(g2.w, g.w);
    check_against_brute_force(p, kSkin, cs.reach, what);
  }
}

TEST(NeighborList, DimersJustInsideTheCutoff) {
  // Many pairs of r_max spheres just inside (and a few just outside) their cutoff,
  // axis-aligned at random places in boxes many cells long: a grid finer than the
  // cutoff or a missing neighbour cell would lose some of them.
  for (Real reach : {0.0, 10e-6}) {
    SCOPED_TRACE("reach " + std::to_string(reach));
    const Real c = 2 * kRmax + kSkin + reach;
    const Vec3 size(40 * c, 3 * c, 5 * c);
    dem::Rng rng(40 + std::uint64_t(reach * 1e6));
    Particles p;
    const std::size_t pairs = 1500;
    p.resize(2 * pairs);
    for (std::size_t q = 0; q < pairs; ++q) {
      const std::size_t a = 2 * q, b = a + 1;
      p.r[a] = p.r[b] = kRmax;
      const Real cut = 2 * kRmax + (kSkin + reach);
      const Real dist = (q % 10 == 9 ? 1 + 1e-6 : 1 - 0.02 * rng.uniform()) * cut;
      const int d = int(rng.uniform() * 3);
      p.x[a] = Vec3(size.x() * rng.uniform(), size.y() * rng.uniform(), size.z() * rng.uniform());
      p.x[b] = p.x[a];
      p.x[b][d] += p.x[a][d] + dist < size[d] ? dist : -dist;
    }
    finish(p);
    check_against_brute_force(p, kSkin, reach, "dimers");
  }
}

TEST(NeighborList, LatticeAtTheCellWidth) {
  // Simple cubic lattice whose spacing is the cell width 2 r_max + skin: every
  // particle sits on a cell corner; polydisperse radii, some lattice neighbours
  // just inside the cutoff (the r_max pairs at exactly the cutoff are not pairs).
  const Real c = 2 * kRmax + kSkin;
  Particles p;
  const int m = 10;
  p.resize(m * m * m);
  dem::Rng rng(11);
  std::size_t k = 0;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      for (int z = 0; z < m; ++z, ++k) {
        p.x[k] = Vec3(a * c, b * c, z * c);
        p.r[k] = (k % 3 == 0) ? rng.uniform(kRmin, kRmax) : kRmax;
      }
  finish(p);
  const Grid g = builder_grid(p, kSkin, 0);
  ASSERT_EQ(g.nc[0], m - 1);  // ext = (m-1) c: cells exactly c wide
  check_against_brute_force(p, kSkin, 0, "lattice at cell width");
  // shrink the spacing a hair: now every lattice neighbour pair of r_max spheres is a pair
  for (auto& x : p.x) x *= 1 - 1e-9;
  check_against_brute_force(p, kSkin, 0, "lattice just under cell width");
}

TEST(NeighborList, SmallAndDegenerateInputs) {
  for (std::size_t n : {0u, 1u, 2u, 3u, 17u}) {
    Particles p = in_box(n, Vec3(0.1e-3, 0.1e-3, 0.1e-3), 12 + n);
    check_against_brute_force(p, kSkin, 0, "n = " + std::to_string(n));
  }
  // all particles at one point, and all on one line
  Particles p = in_box(50, Vec3(1e-3, 1e-3, 1e-3), 13);
  Particles q = p;
  for (auto& x : p.x) x = Vec3(1e-4, 2e-4, 3e-4);
  check_against_brute_force(p, kSkin, 0, "coincident");
  for (std::size_t k = 0; k < q.size(); ++k) q.x[k] = Vec3(0, 0, 30e-6 * k);
  check_against_brute_force(q, kSkin, 0, "on a line");
}

TEST(NeighborList, IdenticalWithOneAndTwoThreads) {
  ThreadGuard guard;
  for (std::uint64_t seed : {21u, 22u}) {
    for (Real phi : {0.6, 0.05}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + " phi " + std::to_string(phi));
      const Particles orig = in_cylinder(2000, phi, seed);
      Particles p1 = orig, p2 = orig, p4 = orig;
      dem::PairList l1, l2, l4;
      dem::VerletList v1(kSkin, 0), v2(kSkin, 0), v4(kSkin, 0);
      omp_set_num_threads(1);
      const auto o1 = v1.build(p1, l1);
      omp_set_num_threads(2);
      const auto o2 = v2.build(p2, l2);
      omp_set_num_threads(4);
      const auto o4 = v4.build(p4, l4);
      for (auto* x : {&o2, &o4}) EXPECT_EQ(o1, *x);
      for (auto* p : {&p2, &p4}) {
        EXPECT_EQ(p1.id, p->id);
        EXPECT_EQ(p1.x, p->x);
      }
      for (auto* l : {&l2, &l4}) {
        EXPECT_EQ(l1.i, l->i);
        EXPECT_EQ(l1.j, l->j);
        EXPECT_EQ(l1.rsum, l->rsum);
        EXPECT_EQ(l1.r_star, l->r_star);
        EXPECT_EQ(l1.m_star, l->m_star);
        EXPECT_EQ(l1.first_start, l->first_start);
        EXPECT_EQ(l1.second_start, l->second_start);
        EXPECT_EQ(l1.second_pair, l->second_pair);
      }
      // and needs_rebuild agrees across thread counts
      omp_set_num_threads(1);
      EXPECT_FALSE(v1.needs_rebuild(p1));
      omp_set_num_threads(2);
      EXPECT_FALSE(v1.needs_rebuild(p1));
    }
  }
}

TEST(NeighborList, NeedsRebuildAtHalfTheSkin) {
  ThreadGuard guard;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    SCOPED_TRACE("threads " + std::to_string(threads));
    Particles p = in_cylinder(1000, 0.5, 31);
    dem::VerletList vl(kSkin, 0);
    dem::PairList l;
    EXPECT_TRUE(vl.needs_rebuild(p)) << "never built";
    vl.build(p, l);
    EXPECT_FALSE(vl.needs_rebuild(p)) << "right after build";
    const Particles built = p;
    dem::Rng rng(32);
    auto dir = [&] {
      Vec3 u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
      return Vec3(u.normalized());
    };
    // one particle (several choices, incl. the first and the last index) by > skin/2
    for (std::size_t k : {std::size_t(0), std::size_t(437), p.size() - 1}) {
      p = built;
      p.x[k] += 0.5 * kSkin * 1.01 * dir();
      EXPECT_TRUE(vl.needs_rebuild(p)) << "particle at index " << k << " moved 0.505 skin";
    }
    // all by < skin/2 in random directions
    p = built;
    for (auto& x : p.x) x += 0.5 * kSkin * 0.99 * dir();
    EXPECT_FALSE(vl.needs_rebuild(p)) << "all moved 0.495 skin";
    // the displacement is measured from the last build, not accumulated per call
    for (auto& x : p.x) x += 0.5 * kSkin * 0.02 * Vec3::UnitX();
    const bool far = [&] {
      for (std::size_t k = 0; k < p.size(); ++k)
        if ((p.x[k] - built.x[k]).norm() > 0.5 * kSkin) return true;
      return false;
    }();
    EXPECT_EQ(vl.needs_rebuild(p), far);
    // after a rebuild from the moved state, the criterion restarts from there
    vl.build(p, l);
    EXPECT_FALSE(vl.needs_rebuild(p));
    // and the list is again the brute-force one
    EXPECT_TRUE(list_ids(p, l) == dem::brute_force_pairs(p, kSkin, 0));
    // a change in the number of particles always asks for a rebuild
    Particles fewer = p;
    fewer.resize(p.size() - 1);
    EXPECT_TRUE(vl.needs_rebuild(fewer));
  }
}
