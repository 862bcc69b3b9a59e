#include "neighbors/verlet_list.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numeric>

#include "core/team.hpp"

namespace dem {

bool VerletList::needs_rebuild(const Particles& p) const {
  if (x_build_.size() != p.size()) return true;
  const Real lim2 = rebuild_limit2();
  const std::size_t n = p.size();
  std::atomic<int> any{0};  // team() runs one thread on the caller
  team([&](std::size_t t, std::size_t nt) {
    int flag = 0;
    for (std::size_t k = n * t / nt, end = n * (t + 1) / nt; k < end; ++k)
      flag |= (p.x[k] - x_build_[k]).squaredNorm() > lim2;
    if (flag) any.store(1, std::memory_order_relaxed);
  });
  return any.load(std::memory_order_relaxed) != 0;
}

void VerletList::refresh_masses(const Particles& p, PairList& out) {
  const std::size_t np = out.size();
  for (std::size_t k = 0; k < np; ++k) out.m_star[k] = 1.0 / (p.inv_m[out.i[k]] + p.inv_m[out.j[k]]);
}

std::vector<Index> VerletList::build(Particles& p, PairList& out,
                                     const std::vector<std::uint64_t>* sticky) {
  ++builds_;
  const Index n = static_cast<Index>(p.size());
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  Real rmax = 0;
  for (Index k = 0; k < n; ++k) {
    lo = lo.cwiseMin(p.x[k]);
    hi = hi.cwiseMax(p.x[k]);
    rmax = std::max(rmax, p.r[k]);
  }
  if (n == 0) {
    lo.setZero();
    hi.setZero();
  }
  // Cells at least as wide as the largest cutoff; capped at ~2 cells per particle.
  Real cell = 2 * rmax + skin_ + reach_;
  const Vec3 ext = (hi - lo).cwiseMax(cell);
  auto count = [&](Real c) {
    return std::array<long, 3>{std::max(1L, long(ext.x() / c)), std::max(1L, long(ext.y() / c)),
                               std::max(1L, long(ext.z() / c))};
  };
  auto nc = count(cell);
  while (double(nc[0]) * nc[1] * nc[2] > 2.0 * n + 8) {
    cell *= 1.26;
    nc = count(cell);
  }
  const Vec3 inv_w(nc[0] / ext.x(), nc[1] / ext.y(), nc[2] / ext.z());
  auto cell_of = [&](const Vec3& x, long c[3]) {
    for (int d = 0; d < 3; ++d) {
      long v = long((x[d] - lo[d]) * inv_w[d]);
      c[d] = std::clamp(v, 0L, nc[d] - 1);
    }
  };
  const long ncell = nc[0] * nc[1] * nc[2];
  std::vector<long> cid(n);
  std::vector<Index> cstart(ncell + 1, 0);
  for (Index k = 0; k < n; ++k) {
    long c[3];
    cell_of(p.x[k], c);
    cid[k] = (c[2] * nc[1] + c[1]) * nc[0] + c[0];
    ++cstart[cid[k] + 1];
  }
  for (long c = 0; c < ncell; ++c) cstart[c + 1] += cstart[c];
  // Counting sort, stable: the order is a function of the positions only.
  std::vector<Index> order(n);
  {
    std::vector<Index> fill(cstart.begin(), cstart.end() - 1);
    for (Index k = 0; k < n; ++k) order[fill[cid[k]]++] = k;
  }
  p.permute(order);

  // Rows: count, then fill, each row in the same order whatever the threads.
  std::vector<Index> row_count(n + 1, 0);
  const Real extra = skin_ + reach_;
  auto visit = [&](Index a, auto&& emit) {
    long c[3];
    cell_of(p.x[a], c);
    for (long dz = -1; dz <= 1; ++dz) {
      const long z = c[2] + dz;
      if (z < 0 || z >= nc[2]) continue;
      for (long dy = -1; dy <= 1; ++dy) {
        const long y = c[1] + dy;
        if (y < 0 || y >= nc[1]) continue;
        for (long dx = -1; dx <= 1; ++dx) {
          const long x = c[0] + dx;
          if (x < 0 || x >= nc[0]) continue;
          const long cc = (z * nc[1] + y) * nc[0] + x;
          for (Index b = std::max(cstart[cc], a + 1); b < cstart[cc + 1]; ++b) {
            const Real cut = p.r[a] + p.r[b] + extra;
            const Real d2 = (p.x[b] - p.x[a]).squaredNorm();
            if (!(d2 < cut * cut)) continue;
            if (sticky) {  // beyond the skin: only a pair that a bridge holds
              const Real cut_skin = p.r[a] + p.r[b] + skin_;
              if (!(d2 < cut_skin * cut_skin) &&
                  !std::binary_search(sticky->begin(), sticky->end(), pair_key(p.id[a], p.id[b])))
                continue;
            }
            emit(b);
          }
        }
      }
    }
  };
  parallel_for_dynamic(n, 256, [&](Index a) {
    Index cnt = 0;
    visit(a, [&](Index) { ++cnt; });
    row_count[a + 1] = cnt;
  });
  out.first_start.assign(n + 1, 0);
  for (Index a = 0; a < n; ++a) out.first_start[a + 1] = out.first_start[a] + row_count[a + 1];
  const Index np = out.first_start[n];
  out.i.resize(np);
  out.j.resize(np);
  out.rsum.resize(np);
  out.r_star.resize(np);
  out.m_star.resize(np);
  parallel_for_dynamic(n, 256, [&](Index a) {
    Index k = out.first_start[a];
    visit(a, [&](Index b) {
      out.i[k] = a;
      out.j[k] = b;
      ++k;
    });
    std::sort(out.j.begin() + out.first_start[a], out.j.begin() + k);
  });
  parallel_for(np, [&](Index k) {
    const Index a = out.i[k], b = out.j[k];
    out.rsum[k] = p.r[a] + p.r[b];
    out.r_star[k] = p.r[a] * p.r[b] / (p.r[a] + p.r[b]);
    out.m_star[k] = 1.0 / (p.inv_m[a] + p.inv_m[b]);
  });
  // Second-occurrence index (counting sort by j, pairs ascending).
  out.second_start.assign(n + 1, 0);
  for (Index k = 0; k < np; ++k) ++out.second_start[out.j[k] + 1];
  for (Index a = 0; a < n; ++a) out.second_start[a + 1] += out.second_start[a];
  out.second_pair.resize(np);
  {
    std::vector<Index> fill(out.second_start.begin(), out.second_start.end() - 1);
    for (Index k = 0; k < np; ++k) out.second_pair[fill[out.j[k]]++] = k;
  }
  x_build_ = p.x;
  return order;
}

std::vector<std::pair<std::int64_t, std::int64_t>> brute_force_pairs(const Particles& p, Real skin,
                                                                     Real reach) {
  std::vector<std::pair<std::int64_t, std::int64_t>> out;
  for (std::size_t a = 0; a < p.size(); ++a)
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      const Real cut = p.r[a] + p.r[b] + skin + reach;
      if ((p.x[b] - p.x[a]).squaredNorm() < cut * cut)
        out.emplace_back(std::min(p.id[a], p.id[b]), std::max(p.id[a], p.id[b]));
    }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace dem
