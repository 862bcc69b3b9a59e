#pragma once
// The solver's parallel loops, on its own team of threads. A step has half a dozen parallel
// regions and barriers; libgomp wakes its threads for each with a futex system call, even when
// they are spinning, and a system call costs microseconds on these virtual machines: in the
// paper's fill at two threads a sixth of the cores' time went to waiting (perf). The team's
// threads wait on an atomic (core/team.cpp: spin, then yield the core, then sleep on it), so a
// region starts and a barrier passes without a system call. With one thread a loop runs
// directly on the calling thread. Either way thread t of nt does the same work in the same
// order, so the bits are the same. The thread count is OpenMP's (omp_set_num_threads,
// OMP_NUM_THREADS), which is all that the solver takes from OpenMP besides its clock.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace dem {

/// Threads of the solver's loops: omp_get_max_threads().
inline std::size_t team_size() { return std::size_t(std::max(1, omp_get_max_threads())); }

/// Whether the solver's loops run as teams (the run has more than one thread).
inline bool threaded() { return team_size() > 1; }

namespace detail {
using TeamFn = void (*)(void*, std::size_t, std::size_t);
/// fn(ctx, t, nt) on every thread t of a team of nt > 1 (t = 0 the caller); returns when all are done.
void team_run(std::size_t nt, TeamFn fn, void* ctx);
}  // namespace detail

/// f(t, nt) on every thread t of a team of nt, or f(0, 1) on the calling thread. Teams do not
/// nest: f may call team_barrier(), not team().
template <class F>
inline void team(F&& f) {
  const std::size_t nt = team_size();
  if (nt == 1) {
    f(std::size_t(0), std::size_t(1));
    return;
  }
  using G = std::remove_reference_t<F>;
  detail::team_run(nt, [](void* c, std::size_t t, std::size_t n) { (*static_cast<G*>(c))(t, n); },
                   static_cast<void*>(&f));
}

/// Inside a team body: wait until every thread of the team has reached it. Writes before it
/// are seen by every thread after it. Nothing to wait for outside a team or with one thread.
void team_barrier();

/// f(i) for i in [0, n): thread t of nt takes the t-th of nt contiguous blocks, the first
/// n % nt of them one longer (OpenMP's schedule(static)).
template <class I, class F>
inline void parallel_for(I n, F&& f) {
  if (!threaded()) {
    for (I i = 0; i < n; ++i) f(i);
    return;
  }
  team([&](std::size_t t, std::size_t nt) {
    const std::size_t m = n > I(0) ? std::size_t(n) : 0, q = m / nt, r = m % nt;
    const std::size_t lo = t * q + std::min(t, r), hi = lo + q + (t < r ? 1 : 0);
    for (std::size_t i = lo; i < hi; ++i) f(I(i));
  });
}

/// f(i) for i in [0, n), chunks of `chunk` indices to whichever thread is free (OpenMP's
/// schedule(dynamic, chunk)); for loops whose result does not depend on the thread of an index.
template <class I, class F>
inline void parallel_for_dynamic(I n, int chunk, F&& f) {
  if (!threaded()) {
    for (I i = 0; i < n; ++i) f(i);
    return;
  }
  const std::size_t m = n > I(0) ? std::size_t(n) : 0, c = std::size_t(std::max(1, chunk));
  alignas(64) std::atomic<std::size_t> next{0};
  team([&](std::size_t, std::size_t) {
    for (std::size_t lo; (lo = next.fetch_add(c, std::memory_order_relaxed)) < m;) {
      const std::size_t hi = std::min(m, lo + c);
      for (std::size_t i = lo; i < hi; ++i) f(I(i));
    }
  });
}

}  // namespace dem
