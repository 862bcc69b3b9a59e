#pragma once
// Engine<Law>, the pair pass: every listed pair's force, lever arm and moments for one step,
// one sweep (laws with bridges) or two (without), in lanes where the law has a lane form,
// and the per-pair helpers. Only integrate/engine.hpp includes it.
#ifndef DEM_ENGINE_PARTS
#error "a part of integrate/engine.hpp: include that instead"
#endif

namespace dem {

/// Without bridges: two sweeps over each thread's block of the list. The first settles
/// every pair that does not touch and collects the touching ones, the second evaluates
/// the contact law on those back to back: without the ~50/50 branch on touching in the
/// contact loop, consecutive contacts overlap in the pipeline (+6 % on the dense
/// Hertz-Mindlin benchmark). With bridges, a third of the listed pairs touch and many
/// more act apart: one sweep was 10 % faster there (measured), so they keep it. The
/// arithmetic per pair is the same either way.
/// The two-sweep pass runs chunk by chunk (kChunk pairs) and gathers each particle's forces
/// as soon as its pairs are done (gather_one), while they are still in cache; each thread
/// takes whole rows. The gather's order is the list's, so neither the chunks nor the threads
/// change a bit.
template <class Law>
inline void Engine<Law>::pair_pass(System& s, Real dt) {
  const Particles& p = s.p;
  const std::size_t np = list_.size();
  // the paper's law and its variants in lanes, dry ones too: one sweep
  if constexpr (BridgeLaneKernel<Law>::kAvailable) {
    if (simd::lanes() && BridgeLaneKernel<Law>::usable(pp_)) {
      bridge_lane_pass(s, dt);
      gathered_ = true;
      return;
    }
  }
  if constexpr (Law::kReachesBeyondContact) {
    gathered_ = false;
    sparse_ = false;
    parallel_for_dynamic(np, 1024, [&](std::size_t k) {
      if (touching(p, k))
        contact_pair(p, k, dt);
      else if (active_[k])
        apart_pair(p, k);
    });
  } else {
    gathered_ = true;
    const std::size_t nthreads = team_size();
    if (touching_.size() < nthreads) touching_.resize(nthreads);
    if (deferred_.size() < nthreads) deferred_.resize(nthreads);
    if constexpr (Law::kMoments) roll_.resize(p.size());
    const bool lanes = LaneKernel<Law>::kAvailable && simd::lanes();
    const simd::ParticleArrays pa = arrays(s.p);
    const simd::PairArrays pl{list_.i.data(), list_.j.data(), list_.rsum.data(), list_.m_star.data()};
    const simd::PairState ps{reinterpret_cast<double*>(hist_.data()), reinterpret_cast<double*>(fpair_.data()),
                             reinterpret_cast<double*>(arm_.data()), active_.data()};
    pair_split_.begin(nthreads);
    team([&](std::size_t t, std::size_t nt) {
      const double t_start = omp_get_wtime();
      // each thread a run of whole rows (particles [plo, phi)), its share of the pairs
      const std::size_t plo = t == 0 ? 0 : row_split(pair_split_.start(t, nt, np));
      const std::size_t phi = t + 1 == nt ? p.size() : row_split(pair_split_.start(t + 1, nt, np));
      const std::size_t lo = list_.first_start[plo], hi = list_.first_start[phi];
      const simd::Touching tb = touching_[t].fit(hi - lo);
      Index* const touch = tb.k;  // a local cursor: no shared line written per pair
      std::vector<Index>& later = deferred_[t];
      later.clear();
      std::size_t n_touch = 0;  // touch[0, n_touch): touching, not yet evaluated
      std::size_t next = plo;   // particles [plo, next) are gathered or deferred
      // Gathers particle i as soon as its pairs are done, while they are still in cache:
      // its pairs as first are its row, those as second lie in earlier rows (i < j). A
      // particle with a pair in another thread's rows waits for the barrier.
      auto gather_done = [&](std::size_t done) {
        for (; next < phi && std::size_t(list_.first_start[next + 1]) <= done; ++next) {
          const Index s0 = list_.second_start[next];
          // its earliest pair as second (the smallest k) is in this thread's rows
          if (s0 == list_.second_start[next + 1] || std::size_t(list_.second_pair[s0]) >= lo)
            gather_one(s, next);
          else
            later.push_back(Index(next));
        }
      };
      for (std::size_t k = lo; k < hi;) {
        const std::size_t end = std::min(hi, k + kChunk);
        if constexpr (LaneKernel<Law>::kAvailable) {  // the target's width at a time
          static_assert(Law::kTorque && !Law::kMoments, "a lane law has a lever arm and no moments");
          static_assert(sizeof(History) == sizeof(Vec3), "the history must be the Mindlin xi alone");
          if (lanes) {
            n_touch = simd::sweep(k, end, pa.x, pl, ps, tb, n_touch);
            k = end;
          }
        }
        for (; k < end; ++k) {
          if (touching(p, k))
            touch[n_touch++] = Index(k);
          else
            apart_pair(p, k);
        }
        std::size_t q = 0;
        if (lanes) {  // full batches; the rest waits for the next chunk
          if constexpr (LaneKernel<Law>::kAvailable)
            q = simd::hertz_mindlin_pairs(tb, 0, n_touch, pa, pl, LaneKernel<Law>::params(pp_), ps, dt);
          if (k == hi)
            for (; q < n_touch; ++q) contact_pair(p, std::size_t(touch[q]), dt);
        } else {
          for (; q < n_touch; ++q) contact_pair(p, std::size_t(touch[q]), dt);
        }
        // every pair below `done` is settled: those not yet evaluated are the last few
        const std::size_t done = q < n_touch ? std::size_t(touch[q]) : k;
        if (q > 0 && q < n_touch) {
          std::copy(tb.k + q, tb.k + n_touch, tb.k);
          if (lanes) {
            std::copy(tb.i + q, tb.i + n_touch, tb.i);
            std::copy(tb.j + q, tb.j + n_touch, tb.j);
            std::copy(tb.dx + q, tb.dx + n_touch, tb.dx);
            std::copy(tb.dy + q, tb.dy + n_touch, tb.dy);
            std::copy(tb.dz + q, tb.dz + n_touch, tb.dz);
          }
        }
        n_touch -= q;
        gather_done(done);
      }
      gather_done(hi);
      pair_split_.record(t, omp_get_wtime() - t_start, hi - lo);
      team_barrier();
      gather_deferred(s, t, nt, list_rows());
    });
    pair_split_.update();
  }
}

/// The pair pass of a law with bridges in lanes. Each thread takes a run of whole rows (about
/// np/nt listed pairs, the particles of its rows), sweeps it chunk by chunk of kBridgeChunk
/// pairs (touching / apart but active), puts each chunk's touching pairs through the lane kernel
/// in full batches and the rest through the scalar law, its apart ones likewise, and gathers
/// each particle as soon as its pairs are done (the pair forces, lever arms and moments are
/// still in cache); a particle with a pair in another thread's rows is gathered after the
/// barrier. Each pair writes its own slot and the gather's order is the list's: neither the
/// chunks nor the threads change a bit. Whole rows also in a loose or forming bed, whose
/// contacts sit in a few rows: sharing the chunks out dynamically instead balanced the contacts
/// but sent each chunk's particles to whichever core took it, and was slower at every stage of
/// the paper's fill (docs/performance.md).
template <class Law>
inline void Engine<Law>::bridge_lane_pass(System& s, Real dt) {
  const bool tight = tight_.valid;  // sweep and gather the tight list's pairs (forces() built it)
  if (tight) {
    bridge_lane_rows<true>(s, dt);
  } else {
    bridge_lane_rows<false>(s, dt);
  }
}

/// kTight: the pass over the tight list's pairs (tight_), else over the list's.
template <class Law>
template <bool kTight>
inline void Engine<Law>::bridge_lane_rows(System& s, Real dt) {
  const Particles& p = s.p;
  const std::size_t np = kTight ? tight_.k.size() : list_.size();
  const std::vector<Index>& first_start = kTight ? tight_.first_start : list_.first_start;
  const GatherRows rows = kTight ? tight_rows() : list_rows();
  const std::size_t nthreads = team_size();
  if (touching_.size() < nthreads) touching_.resize(nthreads);
  if (deferred_.size() < nthreads) deferred_.resize(nthreads);
  if (apart_.size() < nthreads) apart_.resize(nthreads);
  if (acting_.size() < nthreads) acting_.resize(nthreads);
  if constexpr (Law::kMoments) roll_.resize(p.size());
  const simd::ParticleArrays pa = arrays(s.p);
  const simd::PairArrays pl{list_.i.data(), list_.j.data(), list_.rsum.data(), list_.m_star.data()};
  // the pairs the sweep reads: the tight list's copies of their ends and R_i + R_j
  const simd::PairArrays ps_list =
      kTight ? simd::PairArrays{tight_.i.data(), tight_.j.data(), tight_.rsum.data(), nullptr} : pl;
  const Index* const kmap = kTight ? tight_.k.data() : nullptr;
  const simd::PaperParams kp = BridgeLaneKernel<Law>::params(pp_);
  const simd::PaperLayout layout = BridgeLaneKernel<Law>::layout();
  const simd::PaperState ps{reinterpret_cast<double*>(hist_.data()), reinterpret_cast<double*>(fpair_.data()),
                            reinterpret_cast<double*>(arm_.data()), reinterpret_cast<double*>(mi_.data()),
                            reinterpret_cast<double*>(mj_.data()), active_.data(), list_.m_star.data()};
  // the pairs that acted last step, against the listed ones, choose the gather's form
  std::size_t acted = 0;
  for (std::size_t u = 0; u < nthreads; ++u) acted += acting_[u], acting_[u] = 0;
  sparse_ = 4 * acted < np;  // the gather reads the acting pairs only (gather_one<true>)
  const bool sparse = sparse_;
  // where at least half the particles have no acting pair (a falling bed), the gather skips
  // those (busy_): 6 % of a step of the paper's fill in its first 2 ms; in a formed loose bed
  // nearly every particle has one, and marking them cost 1-2 %
  const bool idle = sparse && 4 * acted < p.size();
  if (sparse) busy_.assign(p.size(), std::uint8_t(idle ? 0 : 1));  // 1: every particle reads its pairs
  // a particle of a pair in another thread's rows is gathered after the barrier: two threads
  // may mark it, nobody reads it before then
  auto mark = [&](Index a) { std::atomic_ref<std::uint8_t>(busy_[std::size_t(a)]).store(1, std::memory_order_relaxed); };
  auto chunk = [&](std::size_t t, std::size_t k0, std::size_t k1, const simd::Touching& tb, Index* apart) {
    std::size_t n_apart = 0;
    const std::size_t n_touch = simd::sweep_bridged(k0, k1, pa.x, ps_list, active_.data(), tb, 0, apart, n_apart, kmap);
    if (idle) {  // only these pairs can act this step (an idle one stays idle)
      for (std::size_t q = 0; q < n_touch; ++q) mark(tb.i[q]), mark(tb.j[q]);
      for (std::size_t q = 0; q < n_apart; ++q) mark(list_.i[std::size_t(apart[q])]), mark(list_.j[std::size_t(apart[q])]);
    }
    std::size_t q = simd::paper_pairs(tb, 0, n_touch, pa, kp, layout, ps, dt);
    for (; q < n_touch; ++q) contact_pair(p, std::size_t(tb.k[q]), dt);
    std::size_t a = simd::paper_apart(apart, 0, n_apart, pa, pl, kp, layout, ps);
    for (; a < n_apart; ++a) apart_pair(p, std::size_t(apart[a]));
    acting_[t] += n_touch + n_apart;
  };
  pair_split_.begin(nthreads);
  team([&](std::size_t t, std::size_t nt) {
    const double t_start = omp_get_wtime();
    const simd::Touching tb = touching_[t].fit(kBridgeChunk);
    std::vector<Index>& apart = apart_[t];
    apart.resize(kBridgeChunk + simd::kMaxWidth);  // the sweep writes a batch past the last
    // each thread a run of whole rows (particles [plo, phi)), its share of the pairs
    const std::size_t plo = t == 0 ? 0 : row_split(pair_split_.start(t, nt, np), first_start);
    const std::size_t phi = t + 1 == nt ? p.size() : row_split(pair_split_.start(t + 1, nt, np), first_start);
    const std::size_t lo = first_start[plo], hi = first_start[phi];
    const std::size_t lo_pair = list_.first_start[plo];  // the list's first pair of these rows
    std::vector<Index>& later = deferred_[t];
    later.clear();
    std::size_t next = plo;  // particles [plo, next) are gathered or deferred
    for (std::size_t k = lo; k < hi; k += kBridgeChunk) {
      const std::size_t end = std::min(hi, k + kBridgeChunk);
      chunk(t, k, end, tb, apart.data());
      // particle i is done when its row is: its pairs as second lie in earlier rows
      for (; next < phi && std::size_t(first_start[next + 1]) <= end; ++next) {
        const Index s0 = rows.second_start[next];
        if (s0 == rows.second_start[next + 1] || std::size_t(rows.second_k[s0]) >= lo_pair)
          sparse ? gather_one<true, kTight>(s, next, rows) : gather_one<false, kTight>(s, next, rows);
        else
          later.push_back(Index(next));
      }
    }
    for (; next < phi; ++next) later.push_back(Index(next));  // rows without pairs past hi
    pair_split_.record(t, omp_get_wtime() - t_start, hi - lo);
    team_barrier();
    sparse ? gather_deferred<true, kTight>(s, t, nt, rows) : gather_deferred<false, kTight>(s, t, nt, rows);
  });
  pair_split_.update();
}

/// The first particle whose row starts at or after pair k (rows are contiguous, by i).
template <class Law>
inline std::size_t Engine<Law>::row_split(std::size_t k, const std::vector<Index>& fs) {
  return std::size_t(std::lower_bound(fs.begin(), fs.end() - 1, Index(k)) - fs.begin());
}

template <class Law>
[[gnu::always_inline]] inline bool Engine<Law>::touching(const Particles& p, std::size_t k) const {
  const Vec3 d = p.x[list_.j[k]] - p.x[list_.i[k]];
  const Real rs = list_.rsum[k];
  return d.squaredNorm() < rs * rs;
}

/// A listed pair whose surfaces are apart: a bridge that holds until S_rup, or nothing.
template <class Law>
[[gnu::always_inline]] inline void Engine<Law>::apart_pair(const Particles& p, std::size_t k) {
  if constexpr (Law::kReachesBeyondContact) {
    if (Law::bridged(hist_[k])) {
      const Index a = list_.i[k], b = list_.j[k];
      const ContactGeometry g = sphere_sphere(p.x[a], p.x[b], p.r[a], p.r[b], p.v[a], p.v[b],
                                              p.w[a], p.w[b], list_.m_star[k]);
      fpair_[k] = Law::eval_separated(g, pp_, hist_[k]).f;
      active_[k] = Law::bridged(hist_[k]);
      if constexpr (Law::kTorque) arm_[k].setZero();
      if constexpr (Law::kMoments) {
        mi_[k].setZero();
        mj_[k].setZero();
      }
      return;
    }
  }
  // a pair that neither touches nor holds a bridge has zero forces from the step it left
  // (or from the build on): only that step stores them
  if (active_[k]) {
    hist_[k] = History{};
    active_[k] = 0;
    fpair_[k].setZero();
    if constexpr (Law::kTorque) arm_[k].setZero();
    if constexpr (Law::kMoments) {
      mi_[k].setZero();
      mj_[k].setZero();
    }
  }
}

template <class Law>
[[gnu::always_inline]] inline void Engine<Law>::contact_pair(const Particles& p, std::size_t k, Real dt) {
  const Index a = list_.i[k], b = list_.j[k];
  const ContactGeometry g = sphere_sphere(p.x[a], p.x[b], p.r[a], p.r[b], p.v[a], p.v[b],
                                          p.w[a], p.w[b], list_.m_star[k]);
  const PairForce pf = Law::eval(g, pp_, hist_[k], dt);
  active_[k] = 1;
  fpair_[k] = pf.f;
  if constexpr (Law::kTorque) arm_[k] = pf.arm;
  if constexpr (Law::kMoments) {
    mi_[k] = pf.mi;
    mj_[k] = pf.mj;
  }
}

}  // namespace dem
