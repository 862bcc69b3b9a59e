#pragma once
// The solver's parallel loops. With more than one OpenMP thread they are OpenMP constructs; with
// one they run directly on the calling thread. libgomp enters even a one-thread team (and an
// `if(false)` region) through a futex system call, 1.8 us a region on these virtual machines
// (measured): at 300 particles, nine regions a step were a quarter of the run time. Either way a
// thread t of nt does the same work in the same order, so the bits are the same.
#include <omp.h>

#include <cstddef>

namespace dem {

/// Whether the solver's loops run as OpenMP teams (the run has more than one thread).
inline bool threaded() { return omp_get_max_threads() > 1; }

/// f(t, nt) on every thread t of a team of nt, or f(0, 1) on the calling thread. Worksharing
/// and barrier directives inside f bind to the team, or, without one, to the calling thread alone.
template <class F>
inline void team(F&& f) {
  if (!threaded()) {
    f(std::size_t(0), std::size_t(1));
    return;
  }
#pragma omp parallel
  f(std::size_t(omp_get_thread_num()), std::size_t(omp_get_num_threads()));
}

/// f(i) for i in [0, n), schedule(static) across the team.
template <class I, class F>
inline void parallel_for(I n, F&& f) {
  if (!threaded()) {
    for (I i = 0; i < n; ++i) f(i);
    return;
  }
#pragma omp parallel for schedule(static)
  for (I i = 0; i < n; ++i) f(i);
}

/// f(i) for i in [0, n), schedule(dynamic, chunk) across the team.
template <class I, class F>
inline void parallel_for_dynamic(I n, int chunk, F&& f) {
  if (!threaded()) {
    for (I i = 0; i < n; ++i) f(i);
    return;
  }
#pragma omp parallel for schedule(dynamic, chunk)
  for (I i = 0; i < n; ++i) f(i);
}

}  // namespace dem
