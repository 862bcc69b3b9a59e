#pragma once
// Engine<Law>, the step: velocity Verlet around one force pass (list build, pairs, gather,
// walls, moments, bonds), the list rebuild that carries the histories through the re-sort,
// and the checkpoint state. Only integrate/engine.hpp includes it.
#ifndef DEM_ENGINE_PARTS
#error "a part of integrate/engine.hpp: include that instead"
#endif

namespace dem {

template <class Law>
inline void Engine<Law>::prime(System& s, Real dt) {
  const std::size_t n = s.p.size();
  moved_ = -1;  // positions may have changed outside a step
  for (int w = 0; w < Walls::kCount; ++w) {
    wall_hist_[w].resize(n);
    wall_active_[w].resize(n, 0);
  }
  forces(s, dt);
}

template <class Law>
inline void Engine<Law>::step(System& s, Real dt) {
  // bonds carry moments: rotation is integrated with them even without a torque law
  const bool rot = Law::kTorque || bonds_;
  if (s.local_damping > 0)
    rot ? step_impl<true, true>(s, dt) : step_impl<true, Law::kTorque>(s, dt);
  else
    rot ? step_impl<false, true>(s, dt) : step_impl<false, Law::kTorque>(s, dt);
}

/// Velocity Verlet: half kick and drift, forces, half kick; in lanes where the target has
/// them (simd::kick_first), the same bits as one by one (integrate/kick.hpp).
template <class Law>
template <bool kDamp, bool kRot>
inline void Engine<Law>::step_impl(System& s, Real dt) {
  Particles& p = s.p;
  const std::size_t n = p.size();
  const Real h = 0.5 * dt;
  const Real alpha = s.local_damping;
  const bool lanes = simd::lanes();
  simd::ParticleArrays pa = arrays(p);
  double t0 = omp_get_wtime();
  // in lanes the drift also makes the list's displacement test (forces() reads moved_)
  const double* xb = lanes ? reinterpret_cast<const double*>(verlet_.build_positions(n)) : nullptr;
  const double lim2 = verlet_.rebuild_limit2();
  // and the tight list's, against its own positions (a margin of a tenth of its skin)
  const bool tight_test = xb && tight_.valid && tight_.x_build.size() == n;
  const double* xt = tight_test ? reinterpret_cast<const double*>(tight_.x_build.data()) : nullptr;
  const double lim2t = 0.2025 * tight_skin_ * tight_skin_;  // (0.45 skin_t)^2
  int moved = 0, moved_t = 0;
  team([&](std::size_t t, std::size_t nt) {
    const auto [i0, i1] = thread_particles(n, nt, t);
    if (lanes) {
      bool mt = false;
      if (simd::kick_first(pa, i0, i1, h, dt, alpha, kDamp, kRot, xb, lim2, xt, lim2t, &mt)) {
#pragma omp atomic write
        moved = 1;
      }
      if (mt) {
#pragma omp atomic write
        moved_t = 1;
      }
    } else {
      kick::first<kDamp, kRot>(p, i0, i1, h, dt, alpha);
    }
  });
  moved_ = xb ? moved : -1;
  tight_moved_ = xt ? moved_t : -1;
  s.walls.top_z += s.walls.top_vz * dt;
  times_.integrate += omp_get_wtime() - t0;
  // Without bonds (which add theirs after the moments) each thread adds its particles' rolling
  // moments in the second kick's region: one region and one pass over the torques less a step,
  // the same additions in order. In lanes the kick adds them itself and kicks the spin from the
  // new torques in registers (moments as they are, or capped per particle); otherwise a
  // cache-sized block at a time goes through moments_range before that block's kick.
  const bool late_moments = Law::kMoments && !bonds_;
  bool capped = false, lanes_moments = false;
  if constexpr (Law::kMoments) {
    capped = Law::moments_capped(pp_);
    lanes_moments = lanes && kRot && (!capped || Law::Rolling::kParticleCap);
  }
  forces(s, dt, !late_moments);
  pa = arrays(p);  // a list build re-sorts the particles into new arrays
  t0 = omp_get_wtime();
  int bad = 0;
  team([&](std::size_t t, std::size_t nt) {
    const auto [i0, i1] = thread_particles(n, nt, t);
    int mine = 0;
    if constexpr (Law::kMoments) {
      if (late_moments && lanes_moments) {  // added in the kick's lanes, kicked from registers
        mine = int(simd::kick_second(pa, i0, i1, h, dt, alpha, kDamp, kRot,
                                     reinterpret_cast<const double*>(roll_.data()), capped));
      } else if (late_moments) {
        for (std::size_t b0 = i0; b0 < i1; b0 += kMomentBlock) {
          const std::size_t b1 = std::min(i1, b0 + kMomentBlock);
          moments_range(s, dt, b0, b1);
          mine |= int(lanes ? simd::kick_second(pa, b0, b1, h, dt, alpha, kDamp, kRot)
                            : kick::second<kDamp, kRot>(p, b0, b1, h, dt, alpha));
        }
      }
    }
    if (!(Law::kMoments && late_moments))
      mine = int(lanes ? simd::kick_second(pa, i0, i1, h, dt, alpha, kDamp, kRot)
                       : kick::second<kDamp, kRot>(p, i0, i1, h, dt, alpha));
    if (mine) {
#pragma omp atomic
      bad |= mine;
    }
  });
  s.time += dt;
  ++s.step;
  times_.integrate += omp_get_wtime() - t0;
  if (bad) report_instability(s, dt);
}

template <class Law>
[[noreturn]] inline void Engine<Law>::report_instability(const System& s, Real dt) const {
  const Particles& p = s.p;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Real dx = p.v[i].norm() * dt;
    if (!(dx < 0.2 * p.r[i]))
      throw InstabilityError(fmt::format(
          "numerical instability at step {} (t = {:.6g} s, dt = {:.6g} s): particle id {} "
          "moved {:.4g} m in one step (> 0.2 of its radius {:.4g} m); |v| = {:.6g} m/s, "
          "|F| = {:.6g} N, position ({:.6g}, {:.6g}, {:.6g}) m",
          s.step, s.time, dt, p.id[i], dx, p.r[i], p.v[i].norm(), p.f[i].norm(), p.x[i].x(),
          p.x[i].y(), p.x[i].z()));
  }
  throw InstabilityError(fmt::format("numerical instability at step {}", s.step));
}

template <class Law>
inline void Engine<Law>::forces(System& s, Real dt, bool moments) {
  double t0 = omp_get_wtime();
  const int moved = moved_;  // the step's drift made the test (step_impl), or -1
  moved_ = -1;
  const int moved_t = tight_moved_;
  tight_moved_ = -1;
  if (!built_once_ || (moved >= 0 ? moved != 0 : verlet_.needs_rebuild(s.p)) || walls_moved(s.walls)) {
    built_once_ = true;
    rebuild(s);
  }
  if (uses_tight()) {
    if (!tight_.valid || moved_t != 0) rebuild_tight(s);
  } else {
    tight_.valid = false;
  }
  double t1 = omp_get_wtime();
  times_.neighbor += t1 - t0;
  pair_pass(s, dt);  // without bridges it gathers the pair forces too
  t0 = omp_get_wtime();
  times_.pairs += t0 - t1;
  if constexpr (Law::kReachesBeyondContact || BridgeLaneKernel<Law>::kAvailable) {
    if (!gathered_) gather(s);  // the scalar one-sweep pass gathers after
  }
  wall_pass(s, dt);
  if constexpr (Law::kMoments) {
    if (moments) apply_moments(s, dt);
  }
  t1 = omp_get_wtime();
  times_.gather_walls += t1 - t0;
  if (bonds_) {
    if constexpr (!Law::kTorque) {
      for (auto& t : s.p.t) t.setZero();
    }
    bonds_->apply(s.p, dt, s.time + dt, s.step + 1, s.walls.top_z);
    times_.bonds += omp_get_wtime() - t1;
  }
}

/// The lane pass of a bridge law sweeps the tight list (a non-zero tight skin).
template <class Law>
inline bool Engine<Law>::uses_tight() const {
  if constexpr (BridgeLaneKernel<Law>::kAvailable) {
    return tight_skin_ > 0 && simd::lanes() && BridgeLaneKernel<Law>::usable(pp_);
  } else {
    return false;
  }
}

/// The tight list from the list: each listed pair within tight_skin_ of touching now, or that
/// acted in the last pass (a bridge may hold it apart), in the list's order.
template <class Law>
inline void Engine<Law>::rebuild_tight(const System& s) {
  const Particles& p = s.p;
  const std::size_t n = p.size(), np = list_.size();
  TightList& T = tight_;
  T.k.clear();
  T.i.clear();
  T.j.clear();
  T.rsum.clear();
  T.first_start.assign(n + 1, 0);
  T.second_start.assign(n + 1, 0);
  for (std::size_t k = 0; k < np; ++k) {
    const Index a = list_.i[k], b = list_.j[k];
    const Real reach = list_.rsum[k] + tight_skin_;
    if (active_[k] || (p.x[b] - p.x[a]).squaredNorm() < reach * reach) {
      T.k.push_back(Index(k));
      T.i.push_back(a);
      T.j.push_back(b);
      T.rsum.push_back(list_.rsum[k]);
      ++T.first_start[std::size_t(a) + 1];
      ++T.second_start[std::size_t(b) + 1];
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    T.first_start[i + 1] += T.first_start[i];
    T.second_start[i + 1] += T.second_start[i];
  }
  T.second_k.resize(T.k.size());
  std::vector<Index> at(T.second_start.begin(), T.second_start.end() - 1);
  for (std::size_t e = 0; e < T.k.size(); ++e) T.second_k[std::size_t(at[std::size_t(T.j[e])]++)] = T.k[e];
  T.x_build = p.x;
  T.valid = true;
  ++tight_builds_;
}

/// Walls moved (or changed) by more than half the skin since the last build.
template <class Law>
inline bool Engine<Law>::walls_moved(const Walls& w) const {
  const Real half = 0.5 * verlet_.skin();
  for (int k = 0; k < Walls::kCount; ++k)
    if (w.active[k] != walls_build_.active[k]) return true;
  return std::abs(w.top_z - walls_build_.top_z) > half ||
         std::abs(w.bottom_z - walls_build_.bottom_z) > half ||
         std::abs(w.die_radius - walls_build_.die_radius) > half;
}

/// Rebuild the pair list and the wall candidates; histories follow their
/// pairs through the re-sort. The re-sort may list a pair's ends the other way round (the
/// first end is the one earlier in the cell order): its history is then seen from the other
/// end (Law::swap_ends), or a tangential spring would push the wrong way.
template <class Law>
inline void Engine<Law>::rebuild(System& s) {
  Particles& p = s.p;
  std::vector<std::pair<std::uint64_t, Index>> old;
  std::vector<std::int64_t> old_first(list_.size());  // the id of each old pair's first end
  for (std::size_t k = 0; k < list_.size(); ++k)
    if (active_[k]) {
      old.emplace_back(key(p.id[list_.i[k]], p.id[list_.j[k]]), Index(k));
      old_first[k] = p.id[list_.i[k]];
    }
  std::sort(old.begin(), old.end());
  std::vector<History> old_hist = std::move(hist_);
  for (int w = 0; w < Walls::kCount; ++w) {  // sized by prime(); also before it
    wall_hist_[w].resize(p.size());
    wall_active_[w].resize(p.size(), 0);
  }
  // With bridges: beyond the skin only the pairs a bridge holds (active ones apart)
  // can act before the next build; the rest of the reach is not listed.
  std::vector<std::uint64_t> sticky;
  if constexpr (Law::kReachesBeyondContact) {
    sticky.reserve(old.size());
    for (const auto& o : old) sticky.push_back(o.first);
  }
  const std::vector<Index> order =
      verlet_.build(p, list_, Law::kReachesBeyondContact ? &sticky : nullptr);
  tight_.valid = false;  // built again from the new list
  if (bonds_) bonds_->remap(order);
  for (int w = 0; w < Walls::kCount; ++w) {
    permute(wall_hist_[w], order);
    permute(wall_active_[w], order);
  }
  const std::size_t np = list_.size();
  hist_.assign(np, History{});
  active_.assign(np, 0);
  fpair_.assign(np, Vec3::Zero());  // a pair out of contact has a zero force (simd::sweep)
  if constexpr (Law::kTorque) arm_.assign(np, Vec3::Zero());
  if constexpr (Law::kMoments) {
    mi_.assign(np, Vec3::Zero());
    mj_.assign(np, Vec3::Zero());
  }
  obs_fn_.assign(np, 0);
  obs_ft_.assign(np, 0);
  obs_ov_.assign(np, 0);
  obs_e_.assign(np, 0);
  if (!old.empty()) {
    parallel_for(np, [&](std::size_t k) {
      const std::uint64_t kk = key(p.id[list_.i[k]], p.id[list_.j[k]]);
      auto it = std::lower_bound(old.begin(), old.end(), std::make_pair(kk, Index(-1)));
      if (it != old.end() && it->first == kk) {
        hist_[k] = old_hist[it->second];
        if (old_first[it->second] != p.id[list_.i[k]]) Law::swap_ends(hist_[k]);
        active_[k] = 1;
      }
    });
  }
  // Wall candidates: particles within the skin of a wall surface, and those a bridge
  // holds to it (active ones: a bridge forms only on contact).
  const Walls& wl = s.walls;
  const Real lim = verlet_.skin();
  for (int w = 0; w < Walls::kCount; ++w) {
    cand_[w].clear();
    if (!wl.active[w]) continue;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Real gap = -wall_geometry(s, w, i).delta;
      if (gap < lim || wall_active_[w][i]) cand_[w].push_back(Index(i));
    }
    wall_f_[w].assign(cand_[w].size(), Vec3::Zero());
    wall_touch_[w].assign(cand_[w].size(), 0);
  }
  punches_apart_ = disjoint(cand_[Walls::kBottom], cand_[Walls::kTop]);
  walls_build_ = wl;
}

template <class Law>
template <class A>
inline void Engine<Law>::state(A& a, const BondSpec& spec) {
  std::string law = Law::name();
  a.io(law);
  if (law != Law::name())
    throw CheckpointError("checkpoint holds contact law " + law + ", the scene builds " + Law::name());
  std::uint64_t hist_size = sizeof(History);
  a.io(hist_size);
  if (hist_size != sizeof(History)) throw CheckpointError("checkpoint history layout differs");
  list_.state(a);
  verlet_.state(a);
  a.io(built_once_);
  a.io(walls_build_);
  a.io(hist_);
  a.io(active_);
  for (int w = 0; w < Walls::kCount; ++w) {
    a.io(wall_hist_[w]);
    a.io(wall_active_[w]);
    a.io(cand_[w]);
  }
  std::uint8_t has_bonds = bonds_ != nullptr;
  a.io(has_bonds);
  if constexpr (A::kLoading) {
    tight_.valid = false;
    const std::size_t np = list_.size();
    fpair_.assign(np, Vec3::Zero());
    if constexpr (Law::kTorque) arm_.assign(np, Vec3::Zero());
    if constexpr (Law::kMoments) {
      mi_.assign(np, Vec3::Zero());
      mj_.assign(np, Vec3::Zero());
    }
    obs_fn_.assign(np, 0);
    obs_ft_.assign(np, 0);
    obs_ov_.assign(np, 0);
    obs_e_.assign(np, 0);
    for (int w = 0; w < Walls::kCount; ++w) {
      wall_f_[w].assign(cand_[w].size(), Vec3::Zero());
      wall_touch_[w].assign(cand_[w].size(), 0);
    }
    punches_apart_ = disjoint(cand_[Walls::kBottom], cand_[Walls::kTop]);
    bonds_.reset();
    if (has_bonds) bonds_ = std::make_unique<BondSet>(spec);
  }
  if (bonds_) bonds_->state(a);
}

}  // namespace dem
