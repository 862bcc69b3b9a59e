// The particles of a run: read from a file (particles.from_file) or generated in the die (fill).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>

#include "core/rng.hpp"
#include "stages/simulation.hpp"

namespace dem {

void Simulation::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SceneError("cannot read particle file " + path);
  std::string line;
  Particles& p = sys_.p;
  p.resize(0);
  std::vector<std::int64_t> ids;
  std::vector<Vec3> xs;
  std::vector<Real> rs;
  long lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::int64_t id;
    double x, y, z, d;
    if (!(ss >> id >> x >> y >> z >> d))
      throw SceneError(fmt::format("{}:{}: expected 'id x y z d'", path, lineno));
    if (!(d > 0) || d < scene_.d_min * (1 - 1e-9) || d > scene_.d_max * (1 + 1e-9))
      throw SceneError(fmt::format("{}:{}: diameter {:g} m outside particles.diameter_min..max "
                                   "[{:g}, {:g}]", path, lineno, d, scene_.d_min, scene_.d_max));
    ids.push_back(id);
    xs.emplace_back(x, y, z);
    rs.push_back(0.5 * d);
  }
  p.resize(xs.size());
  for (std::size_t k = 0; k < xs.size(); ++k) {
    p.id[k] = ids[k];
    p.x[k] = xs[k];
    p.r[k] = rs[k];
  }
  p.set_mass(scene_.particle.density, 1.0);
  volume_ = sys_.total_volume();
  Real top = 0, dsum = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    top = std::max(top, p.x[k].z() + p.r[k]);
    dsum += 2 * p.r[k];
  }
  d_mean_ = dsum / std::max<std::size_t>(1, p.size());
  sys_.walls.bottom_z = 0;
  sys_.walls.top_z = scene_.lid_z > 0 ? scene_.lid_z : top;
}

Real Simulation::generate(Real packing_target) {
  Rng rng(scene_.seed);
  const long n = scene_.count;
  std::vector<Real> d(n);
  for (auto& x : d) x = rng.uniform(scene_.d_min, scene_.d_max);
  // Largest first: the small ones fill the gaps the large ones leave.
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return d[a] > d[b]; });
  Real vol = 0;
  for (Real x : d) vol += kPi / 6 * x * x * x;
  const Real rc = sys_.walls.die_radius;
  Real height = vol / (packing_target * kPi * rc * rc);
  const Real cell = scene_.d_max;
  std::unordered_map<long, std::vector<Index>> grid;
  auto key = [&](long a, long b, long c) { return (c * 4096 + (b + 2048)) * 4096 + (a + 2048); };
  auto cell_of = [&](Real v) { return long(std::floor(v / cell)); };
  Particles& p = sys_.p;
  p.resize(n);
  for (Index idx : order) {
    const Real r = 0.5 * d[idx];
    Vec3 x;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 0 && attempt % 500 == 0) height *= 1.05;  // crowded: the bed grows
      const Real rr = (rc - r) * std::sqrt(rng.uniform());
      const Real th = 2 * kPi * rng.uniform();
      x = Vec3(rr * std::cos(th), rr * std::sin(th), r + (height - 2 * r) * rng.uniform());
      bool ok = true;
      const long cx = cell_of(x.x()), cy = cell_of(x.y()), cz = cell_of(x.z());
      for (long a = cx - 1; a <= cx + 1 && ok; ++a)
        for (long b = cy - 1; b <= cy + 1 && ok; ++b)
          for (long c = cz - 1; c <= cz + 1 && ok; ++c) {
            auto it = grid.find(key(a, b, c));
            if (it == grid.end()) continue;
            for (Index o : it->second) {
              const Real s = r + p.r[o];
              if ((p.x[o] - x).squaredNorm() < s * s) {
                ok = false;
                break;
              }
            }
          }
      if (ok) break;
    }
    p.id[idx] = idx;
    p.x[idx] = x;
    p.r[idx] = r;
    grid[key(cell_of(x.x()), cell_of(x.y()), cell_of(x.z()))].push_back(idx);
  }
  p.set_mass(scene_.particle.density, 1.0);
  volume_ = sys_.total_volume();
  d_mean_ = 0;
  for (Real x : d) d_mean_ += x / n;
  sys_.walls.bottom_z = 0;
  sys_.walls.top_z = height;
  return height;
}

}  // namespace dem
