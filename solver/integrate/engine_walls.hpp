#pragma once
// Engine<Law>, the walls: the contacts of the die and the two punches with their candidates,
// in fixed blocks, and the wall loads. Only integrate/engine.hpp includes it.
#ifndef DEM_ENGINE_PARTS
#error "a part of integrate/engine.hpp: include that instead"
#endif

namespace dem {

template <class Law>
inline ContactGeometry Engine<Law>::wall_geometry(const System& s, int w, std::size_t i) const {
  const Particles& p = s.p;
  const Walls& wl = s.walls;
  if (w == Walls::kDie)
    return sphere_inner_cylinder(wl.die_radius, p.x[i], p.r[i], p.v[i], p.w[i], 1.0 / p.inv_m[i]);
  return sphere_plane(w == Walls::kBottom ? wl.bottom_z : wl.top_z, w == Walls::kBottom, p.x[i],
                      p.r[i], p.v[i], p.w[i], w == Walls::kTop ? wl.top_vz : 0.0,
                      1.0 / p.inv_m[i]);
}

/// Walls one after another (a particle may touch two), all in one parallel region. Each
/// wall's candidates go in kWallBlocks fixed blocks; the loads are summed per block and the
/// blocks in order, so the sums do not depend on the thread count. A block goes to the
/// thread whose kicks hold its first particle (the kicks' static split), so the particle's
/// lines stay in that core's cache: the bottom's candidates are the lowest cells, the
/// first particles of the cell order, and an even split of them sent half to the other core.
/// A particle's wall forces add in the walls' order (bottom, top, die), each wall after a
/// barrier; where no particle is a candidate of both punches (any bed taller than a particle)
/// the top needs none after the bottom: the bottom's blocks (the first particles, the first
/// thread's) and the top's (the last, the last thread's) run at the same time.
template <class Law>
inline void Engine<Law>::wall_pass(System& s, Real dt) {
  static_assert(Walls::kBottom == 0 && Walls::kTop == 1, "the punches are the first two walls");
  WallAcc part[Walls::kCount][kWallBlocks];
  const std::size_t n = s.p.size();
  const std::size_t nb = (n + kBatch - 1) / kBatch;  // the kicks' batches
  team([&](std::size_t t, std::size_t nt) {
    // schedule(static): the first nb % nt threads take one batch more
    const std::size_t per = nb / nt, extra = nb % nt;
    auto owner = [&](std::size_t i) {
      const std::size_t b = i / kBatch, cut = extra * (per + 1);
      return b < cut ? b / (per + 1) : extra + (b - cut) / std::max<std::size_t>(per, 1);
    };
    for (int w = 0; w < Walls::kCount; ++w) {
      const std::size_t nc = cand_[w].size();
      if (nc == 0) continue;
      // a multiple of the widest lane count: every batch in a block is full but the last
      const std::size_t bs = ((nc + kWallBlocks - 1) / kWallBlocks + simd::kMaxWidth - 1) /
                             simd::kMaxWidth * simd::kMaxWidth;
      for (std::size_t b = 0; b < kWallBlocks; ++b) {
        const std::size_t q0 = std::min(nc, b * bs), q1 = std::min(nc, (b + 1) * bs);
        if (std::min(nt - 1, owner(std::size_t(cand_[w][std::min(q0, nc - 1)]))) != t) continue;
        part[w][b] = w == Walls::kDie      ? wall_block<Walls::kDie>(s, q0, q1, dt)
                     : w == Walls::kBottom ? wall_block<Walls::kBottom>(s, q0, q1, dt)
                                           : wall_block<Walls::kTop>(s, q0, q1, dt);
      }
      if (w != Walls::kBottom || !punches_apart_) team_barrier();
    }
  });
  WallLoads loads;
  for (int w = 0; w < Walls::kCount; ++w) {
    WallAcc a;
    if (!cand_[w].empty())
      for (std::size_t b = 0; b < kWallBlocks; ++b) {
        a.axial += part[w][b].axial;
        a.radial += part[w][b].radial;
        a.n += part[w][b].n;
      }
    // force on the wall = - force on the particles, positive when compressive
    if (w == Walls::kBottom) {
      loads.bottom = a.axial;
      loads.n_bottom = a.n;
    } else if (w == Walls::kTop) {
      loads.top = -a.axial;
      loads.n_top = a.n;
    } else {
      loads.die_radial = a.radial;
      loads.die_axial = a.axial;
      loads.n_die = a.n;
    }
  }
  s.loads = loads;
}

/// The candidates [q0, q1) of wall W: their contacts, and the block's share of the loads.
template <class Law>
template <int W>
[[gnu::flatten]] inline auto Engine<Law>::wall_block(System& s, std::size_t q0, std::size_t q1, Real dt)
    -> WallAcc {
  Particles& p = s.p;
  const Walls& wl = s.walls;
  std::vector<History>& hist = wall_hist_[W];
  std::vector<std::uint8_t>& act = wall_active_[W];
  WallAcc acc;
  std::size_t q = q0;
  if constexpr (W == Walls::kDie && BridgeLaneKernel<Law>::kAvailable) {  // the target's width at a time
    if (simd::lanes() && BridgeLaneKernel<Law>::usable_wall(pw_)) {
      simd::WallLoadSums sums;
      q = simd::paper_die(cand_[W].data(), q, q1, wl.die_radius, arrays(p), BridgeLaneKernel<Law>::params(pw_),
                          BridgeLaneKernel<Law>::exact_wall(pw_), BridgeLaneKernel<Law>::layout(), reinterpret_cast<double*>(hist.data()),
                          act.data(), reinterpret_cast<double*>(roll_.data()),
                          reinterpret_cast<double*>(wall_f_[W].data()), wall_touch_[W].data(), sums, dt);
      acc.axial = sums.axial;
      acc.radial = sums.radial;
      acc.n = sums.n;
    }
  }
  if constexpr (W == Walls::kDie && LaneKernel<Law>::kAvailable) {  // the target's width at a time
    if (simd::lanes()) {
      simd::WallLoadSums sums;
      q = simd::hertz_mindlin_die(cand_[W].data(), q, q1, wl.die_radius, arrays(p), LaneKernel<Law>::params(pw_),
                                  reinterpret_cast<double*>(hist.data()), act.data(),
                                  reinterpret_cast<double*>(wall_f_[W].data()), wall_touch_[W].data(), sums, dt);
      acc.axial = sums.axial;
      acc.radial = sums.radial;
      acc.n = sums.n;
    }
  }
  for (; q < q1; ++q) {
    const Index i = cand_[W][q];
    if constexpr (!Law::kReachesBeyondContact) {
      // apart (the geometry's own gap, same bits): no contact geometry, nothing to add
      const Real gap = W == Walls::kDie
                           ? wl.die_radius - std::sqrt(p.x[i].x() * p.x[i].x() + p.x[i].y() * p.x[i].y()) - p.r[i]
                       : W == Walls::kBottom ? (p.x[i].z() - wl.bottom_z) - p.r[i]
                                             : (wl.top_z - p.x[i].z()) - p.r[i];
      if (-gap <= 0) {
        if (act[i]) {
          hist[i] = History{};
          act[i] = 0;
        }
        wall_f_[W][q].setZero();
        wall_touch_[W][q] = 0;
        continue;  // its loads are zeros
      }
    }
    const ContactGeometry cg =
        W == Walls::kDie
            ? sphere_inner_cylinder(wl.die_radius, p.x[i], p.r[i], p.v[i], p.w[i], 1.0 / p.inv_m[i])
            : sphere_plane(W == Walls::kBottom ? wl.bottom_z : wl.top_z, W == Walls::kBottom,
                           p.x[i], p.r[i], p.v[i], p.w[i], W == Walls::kTop ? wl.top_vz : 0.0,
                           1.0 / p.inv_m[i]);
    Vec3 f = Vec3::Zero();
    std::uint8_t touch = 0;
    if (cg.delta <= 0) {
      if constexpr (Law::kReachesBeyondContact) {
        if (Law::bridged(hist[i])) {
          f = Law::eval_separated(cg, pw_, hist[i]).f;
          act[i] = Law::bridged(hist[i]);
          p.f[i] += f;
        } else if (act[i]) {
          hist[i] = History{};
          act[i] = 0;
        }
      } else if (act[i]) {
        hist[i] = History{};
        act[i] = 0;
      }
    } else {
      touch = 1;
      const PairForce pf = Law::eval(cg, pw_, hist[i], dt);
      act[i] = 1;
      f = pf.f;
      p.f[i] += pf.f;
      if constexpr (Law::kTorque) p.t[i] += p.r[i] * pf.arm;
      if constexpr (Law::kMoments) roll_[i] += pf.mi;
    }
    wall_f_[W][q] = f;
    wall_touch_[W][q] = touch;
    acc.n += touch;
    acc.axial += f.z();
    Real radial = 0;
    if constexpr (W == Walls::kDie) {
      const Real rho = std::sqrt(p.x[i].x() * p.x[i].x() + p.x[i].y() * p.x[i].y());
      if (rho > 0) radial = -(f.x() * p.x[i].x() + f.y() * p.x[i].y()) / rho;
    }
    acc.radial += radial;
  }
  return acc;
}

}  // namespace dem
