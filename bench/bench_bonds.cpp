// Parallel-bond throughput: BondSet::apply alone on a bonded dense packing.
//
// The packing (../shared/bench/dense10k.txt by default: 10,000 particles of the paper's size
// distribution at packing 0.657) is sorted into cells as the engine sorts it, and every pair
// with a gap below --gap (in mean diameters) gets a bond of radius lambda min(R_i, R_j). Each
// particle moves with a random velocity and spin (--speed m/s, --spin rad/s); a step drifts the
// positions by v dt (untimed) and times apply (the bond update, the failure check, the break log
// and the gather onto the particles). Prints ns per bond per step, best of --repeat, at each
// thread count, in wall time and in the process's CPU time (all threads; on a shared machine the
// CPU time of one thread is the steadier figure), and a hash of the bonds' and particles' final state (forces, torques, bond loads,
// break log), so two builds can be compared bit for bit. Not a test: it asserts nothing.
#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "bonds/parallel_bond.hpp"
#include "simd/dispatch.hpp"

namespace {

using dem::Index;
using dem::Real;
using dem::Vec3;

dem::Particles read_packing(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  dem::Particles p;
  std::vector<std::int64_t> ids;
  std::vector<Vec3> xs;
  std::vector<Real> rs;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::int64_t id;
    Real x, y, z, d;
    if (s >> id >> x >> y >> z >> d) {
      ids.push_back(id);
      xs.emplace_back(x, y, z);
      rs.push_back(0.5 * d);
    }
  }
  p.resize(xs.size());
  for (std::size_t k = 0; k < xs.size(); ++k) {
    p.id[k] = ids[k];
    p.x[k] = xs[k];
    p.r[k] = rs[k];
  }
  p.set_mass(5170, 1);
  return p;
}

/// Particles sorted by cell (z, y, x) of size c: neighbours close in memory, as after the
/// engine's re-sort.
void sort_cells(dem::Particles& p, Real c) {
  std::vector<std::int64_t> key(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto q = [&](Real v) { return std::int64_t(std::floor(v / c)) + 1000; };
    key[k] = (q(p.x[k].z()) * 4096 + q(p.x[k].y())) * 4096 + q(p.x[k].x());
  }
  std::vector<Index> order(p.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = Index(k);
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return key[a] < key[b]; });
  p.permute(order);
}

/// Bonds between the pairs with gap <= gap_abs (a cell grid of cell size c), in (i, j > i) order.
void bond_pairs(const dem::Particles& p, dem::BondSet& b, Real c, Real gap_abs, Real lambda) {
  std::vector<std::int64_t> key(p.size());
  std::vector<std::array<int, 3>> cell(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    for (int a = 0; a < 3; ++a) cell[k][a] = int(std::floor(p.x[k][a] / c));
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if (std::abs(cell[i][0] - cell[j][0]) > 1 || std::abs(cell[i][1] - cell[j][1]) > 1 ||
          std::abs(cell[i][2] - cell[j][2]) > 1)
        continue;
      const Real gap = (p.x[j] - p.x[i]).norm() - (p.r[i] + p.r[j]);
      if (gap <= gap_abs) b.add(p, Index(i), Index(j), lambda * std::min(p.r[i], p.r[j]));
    }
}

std::uint64_t fnv(std::uint64_t h, const void* data, std::size_t n) {
  const auto* c = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < n; ++k) h = (h ^ c[k]) * 1099511628211ull;
  return h;
}

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

struct Result {
  double ns_per_bond_step = 1e300;
  double cpu_ns_per_bond_step = 1e300;
  std::uint64_t hash = 0;
  long intact = 0;
  std::size_t breaks = 0;
};

Result run_once(const dem::Particles& p0, const dem::BondSet& b0, int threads, long warm, long steps,
                Real dt) {
  omp_set_num_threads(threads);
  dem::Particles p = p0;
  dem::BondSet b = b0;
  double t = 0, cpu = 0;
  for (long s = 0; s < warm + steps; ++s) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] += dt * p.v[i];
      p.f[i].setZero();
      p.t[i].setZero();
    }
    const double c0 = cpu_seconds(), t0 = omp_get_wtime();
    b.apply(p, dt, dt * Real(s + 1), s + 1, 1.2e-3);
    if (s >= warm) {
      t += omp_get_wtime() - t0;
      cpu += cpu_seconds() - c0;
    }
  }
  Result r;
  r.ns_per_bond_step = 1e9 * t / (double(b.size()) * double(steps));
  r.cpu_ns_per_bond_step = 1e9 * cpu / (double(b.size()) * double(steps));
  std::uint64_t h = 1469598103934665603ull;
  h = fnv(h, p.f.data(), p.f.size() * sizeof(Vec3));
  h = fnv(h, p.t.data(), p.t.size() * sizeof(Vec3));
  const dem::BondSet& cb = b;
  for (std::size_t k = 0; k < cb.size(); ++k) {
    const Real fn = cb.fn(k), mt = cb.mt(k);
    const Vec3 fs = cb.fs(k), mb = cb.mb(k);
    const auto st = std::uint8_t(cb.state(k));
    h = fnv(h, &fn, sizeof fn);
    h = fnv(h, &mt, sizeof mt);
    h = fnv(h, fs.data(), sizeof(Vec3));
    h = fnv(h, mb.data(), sizeof(Vec3));
    h = fnv(h, &st, 1);
  }
  for (const dem::BondBreak& e : b.breaks()) {
    h = fnv(h, &e.time, sizeof e.time);
    h = fnv(h, &e.step, sizeof e.step);
    h = fnv(h, &e.i, sizeof e.i);
    h = fnv(h, &e.j, sizeof e.j);
    h = fnv(h, &e.mode, sizeof e.mode);
    h = fnv(h, &e.angle_deg, sizeof e.angle_deg);
    h = fnv(h, &e.sigma, sizeof e.sigma);
    h = fnv(h, &e.tau, sizeof e.tau);
  }
  r.hash = h;
  r.intact = b.intact();
  r.breaks = b.breaks().size();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Parallel-bond update throughput (BondSet::apply)"};
  std::string packing = std::string(DEM_SOURCE_DIR) + "/../shared/bench/dense10k.txt";
  long warm = 50, steps = 500;
  int repeat = 3;
  std::vector<int> thread_counts{1, 2};
  Real gap = 0.05, speed = 0.05, spin = 2000, strength = 15e6, dt = 1.0349e-8;
  app.add_option("--packing", packing, "id x y z d file");
  app.add_option("--warmup", warm, "untimed steps");
  app.add_option("--steps", steps, "timed steps");
  app.add_option("--repeat", repeat, "runs per row; the best is reported");
  app.add_option("--threads", thread_counts, "thread counts of the rows");
  app.add_option("--gap", gap, "pairs with a gap up to this many mean diameters are bonded");
  app.add_option("--speed", speed, "particle speeds uniform in [-speed, speed] per axis [m/s]");
  app.add_option("--spin", spin, "particle spins uniform in [-spin, spin] per axis [rad/s]");
  app.add_option("--strength", strength, "bond strength sigma_b [Pa] (low: bonds break)");
  app.add_option("--dt", dt, "time step [s]");
  CLI11_PARSE(app, argc, argv);
  if (!std::filesystem::exists(packing)) {
    fmt::print(stderr, "packing file {} not found (--packing)\n", packing);
    return 1;
  }
  dem::Particles p = read_packing(packing);
  Real dmean = 0;
  for (Real r : p.r) dmean += 2 * r;
  dmean /= Real(p.size());
  Real rmax = 0;
  for (Real r : p.r) rmax = std::max(rmax, r);
  const Real cell = 2 * rmax + gap * dmean;
  sort_cells(p, cell);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<Real> u(-1, 1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[i] = speed * Vec3(u(rng), u(rng), u(rng));
    p.w[i] = spin * Vec3(u(rng), u(rng), u(rng));
  }
  dem::BondSpec spec;
  spec.strength = strength;
  spec.radius_reading = "min_radius";
  dem::BondSet bonds(spec);
  bond_pairs(p, bonds, cell, gap * dmean, spec.lambda);
  fmt::print("bond benchmark: {} particles, {} bonds ({:.2f} per particle), {} warm-up + {} timed steps, "
             "best of {}, SIMD target {}\n",
             p.size(), bonds.size(), 2.0 * bonds.size() / p.size(), warm, steps, repeat,
             dem::simd::name(dem::simd::active()));
  fmt::print("{:>7} {:>14} {:>14} {:>8} {:>8} {:>18}\n", "threads", "ns/bond/step", "cpu ns/b/st", "intact",
             "breaks", "state hash");
  for (int th : thread_counts) {
    Result best;
    for (int k = 0; k < repeat; ++k) {
      const Result r = run_once(p, bonds, th, warm, steps, dt);
      const double cpu_best = std::min(best.cpu_ns_per_bond_step, r.cpu_ns_per_bond_step);
      if (r.ns_per_bond_step < best.ns_per_bond_step) best = r;
      best.cpu_ns_per_bond_step = cpu_best;  // each column its own best
    }
    fmt::print("{:>7} {:>14.2f} {:>14.2f} {:>8} {:>8} {:>18x}\n", th, best.ns_per_bond_step,
               best.cpu_ns_per_bond_step, best.intact, best.breaks, best.hash);
    std::fflush(stdout);
  }
  return 0;
}
