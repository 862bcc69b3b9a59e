#pragma once
// Engine<Law>, the gather: weight + pair forces, torques and rolling moments per particle in
// the list's fixed order, and the capped moments after the walls. Only integrate/engine.hpp
// includes it.
#ifndef DEM_ENGINE_PARTS
#error "a part of integrate/engine.hpp: include that instead"
#endif

namespace dem {

/// Per particle, in the list's fixed order: weight + pair forces and torques. Only the scalar
/// one-sweep pass of a law with bridges needs it (no lane form, or DEM_SIMD=scalar); the lane
/// passes gather as they go. Its pairs are shared out in dynamic chunks; the gather keeps the
/// static split of the kicks, so each particle's force stays in the cache of the core that
/// kicks it (a dynamic gather slowed the dense stages).
template <class Law>
inline void Engine<Law>::gather(System& s) {
  const std::size_t n = s.p.size();
  if constexpr (Law::kMoments) roll_.resize(n);
  parallel_for(n, [&](std::size_t i) { gather_one<false>(s, i); });
}

/// Weight + pair forces (and torques, rolling moments) of particle i: its pairs as first,
/// then as second, each ascending. The order is the list's alone, never the threads'.
/// kSkipIdle: leave out the pairs that do not act (active_ 0). That saves reading their slots
/// where most pairs are idle (early in a fill: 15 % of a one-thread step) and costs a
/// mispredicted branch a pair where about half act (the dense benchmark: 28 % slower), hence
/// the pass's choice (sparse_); a particle none of whose pairs acts (busy_) reads none of them.
/// Their slots hold zeros (a pair zeroes them the step it stops
/// acting, a build zeroes all), and adding a zero never changes a sum that starts at the
/// weight or at +0 (the weight has no -0: System::gravity is built as 0 - g): in
/// round-to-nearest only -0 + -0 (or -0 - +0) gives -0, so these sums are never -0 and
/// x + (+-0) = x. The same bits either way.
/// kMapped: g is the tight list's rows (its entries name the list's pairs); the pairs it
/// leaves out do not act, so their zeros are left out as kSkipIdle leaves them out.
template <class Law>
template <bool kSkipIdle, bool kMapped>
[[gnu::always_inline]] inline void Engine<Law>::gather_one(System& s, std::size_t i, const GatherRows& g) {
  Particles& p = s.p;
  if constexpr (kSkipIdle) {
    // none of its pairs acts (busy_, the bridge lane pass): the weight plus nothing, r x +0 = +0
    if (!busy_[i]) {
      p.f[i] = p.m[i] * s.gravity;
      if constexpr (Law::kTorque) p.t[i].setZero();
      if constexpr (Law::kMoments) roll_[i].setZero();
      return;
    }
  }
  Vec3 f = p.m[i] * s.gravity;
  Vec3 arm = Vec3::Zero(), mom = Vec3::Zero();
  for (Index e = g.first_start[i]; e < g.first_start[i + 1]; ++e) {
    const Index k = kMapped ? g.first_k[e] : e;
    if constexpr (kSkipIdle) {
      if (!active_[k]) continue;
    }
    f += fpair_[k];
    if constexpr (Law::kTorque) arm += arm_[k];
    if constexpr (Law::kMoments) mom += mi_[k];
  }
  for (Index q = g.second_start[i]; q < g.second_start[i + 1]; ++q) {
    const Index k = g.second_k[q];
    if constexpr (kSkipIdle) {
      if (!active_[k]) continue;
    }
    f -= fpair_[k];
    if constexpr (Law::kTorque) arm += arm_[k];
    if constexpr (Law::kMoments) mom += mj_[k];
  }
  p.f[i] = f;
  if constexpr (Law::kTorque) p.t[i] = p.r[i] * arm;
  if constexpr (Law::kMoments) roll_[i] = mom;
}

/// After the barrier of a pass by rows: thread t of nt gathers its even share of the particles
/// every thread deferred (those with a pair in another thread's rows).
template <class Law>
template <bool kSkipIdle, bool kMapped>
inline void Engine<Law>::gather_deferred(System& s, std::size_t t, std::size_t nt, const GatherRows& g) {
  std::size_t total = 0;
  for (std::size_t u = 0; u < nt; ++u) total += deferred_[u].size();
  std::size_t from = total * t / nt, to = total * (t + 1) / nt, base = 0;
  for (std::size_t u = 0; u < nt && from < to; ++u) {
    const std::vector<Index>& d = deferred_[u];
    for (; from < to && from - base < d.size(); ++from) gather_one<kSkipIdle, kMapped>(s, std::size_t(d[from - base]), g);
    base += d.size();
  }
}

/// Moment laws act after the walls added theirs, limited per particle.
template <class Law>
inline void Engine<Law>::apply_moments(System& s, Real dt) {
  team([&](std::size_t t, std::size_t nt) {
    const auto [i0, i1] = thread_particles(s.p.size(), nt, t);
    moments_range(s, dt, i0, i1);
  });
}

/// The moments of particles [i0, i1): each particle's own, so any split gives the same bits.
template <class Law>
inline void Engine<Law>::moments_range(System& s, Real dt, std::size_t i0, std::size_t i1) {
  Particles& p = s.p;
  const bool capped = Law::moments_capped(pp_);
  const bool lanes = Law::Rolling::kParticleCap && capped && simd::lanes();
  if (lanes) {  // the same bits
    simd::add_capped_moments(reinterpret_cast<const double*>(roll_.data()),
                             reinterpret_cast<const double*>(p.w.data()), p.inv_I.data(),
                             reinterpret_cast<double*>(p.t.data()), i0, i1, dt);
  } else if (capped) {
    for (std::size_t i = i0; i < i1; ++i) p.t[i] += Law::limit_moments(roll_[i], p.w[i], p.inv_I[i], dt);
  } else {
    for (std::size_t i = i0; i < i1; ++i) p.t[i] += roll_[i];
  }
}

}  // namespace dem
