#include "core/team.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include <chrono>
#include <exception>
#include <thread>
#include <vector>

namespace dem {
namespace {

inline void relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

/// How a thread waits for an atomic to change: it spins (pause) for kSpin, long enough to span
/// the serial code between two regions of a step; then it yields its core for up to kYield, so
/// that where more threads than cores want to run (two runs side by side) the thread it waits
/// for gets the core; only then does it sleep on the atomic (a futex). A sleeping thread costs a
/// system call and a scheduler's wake-up each time: with a shorter wait before sleeping, two
/// two-thread tests side by side ran 10x slower than libgomp's (measured).
constexpr auto kSpin = std::chrono::microseconds(50);
constexpr auto kYield = std::chrono::milliseconds(5);

/// Pause instructions in kSpin, measured once (a pause takes ~10 to ~150 cycles by CPU).
long spin_iterations() {
  static const long n = [] {
    using clock = std::chrono::steady_clock;
    constexpr long kProbe = 20000;
    const auto t0 = clock::now();
    for (long i = 0; i < kProbe; ++i) relax();
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    const double per = s > 0 ? s / kProbe : 1e-8;
    return std::max(1000L, long(std::chrono::duration<double>(kSpin).count() / per));
  }();
  return n;
}

/// Until a != old: spin, yield, then sleep on it. Acquire: what was written before the change
/// is seen.
void await_change(const std::atomic<int>& a, int old) {
  const long spins = spin_iterations();
  for (long i = 0; i < spins; ++i) {
    if (a.load(std::memory_order_acquire) != old) return;
    relax();
  }
  const auto until = std::chrono::steady_clock::now() + kYield;
  while (a.load(std::memory_order_acquire) == old) {
    if (std::chrono::steady_clock::now() > until) {
      while (a.load(std::memory_order_acquire) == old) a.wait(old, std::memory_order_acquire);
      return;
    }
    std::this_thread::yield();
  }
}

class Pool {
 public:
  ~Pool() { resize(1); }

  void run(std::size_t nt, detail::TeamFn fn, void* ctx) {
    if (nt != nt_) resize(nt);
    fn_ = fn;
    ctx_ = ctx;
    done_.store(0, std::memory_order_relaxed);
    active_.store(int(nt), std::memory_order_relaxed);
    start_.fetch_add(1, std::memory_order_release);
    start_.notify_all();  // a load alone unless a thread sleeps
    std::exception_ptr error;
    try {
      fn(ctx, 0, nt);
    } catch (...) {
      error = std::current_exception();  // the others still use the caller's frame: wait first
    }
    for (int d; (d = done_.load(std::memory_order_acquire)) != int(nt) - 1;) await_change(done_, d);
    active_.store(1, std::memory_order_relaxed);
    if (error) std::rethrow_exception(error);
  }

  void barrier() {
    const int nt = active_.load(std::memory_order_relaxed);
    if (nt <= 1) return;
    const int gen = bar_gen_.load(std::memory_order_acquire);
    if (bar_arrived_.fetch_add(1, std::memory_order_acq_rel) == nt - 1) {
      bar_arrived_.store(0, std::memory_order_relaxed);
      bar_gen_.fetch_add(1, std::memory_order_release);
      bar_gen_.notify_all();
    } else {
      await_change(bar_gen_, gen);
    }
  }

 private:
  void resize(std::size_t nt) {
    if (!threads_.empty()) {
      quit_ = true;
      start_.fetch_add(1, std::memory_order_release);
      start_.notify_all();
      for (auto& th : threads_) th.join();
      threads_.clear();
      quit_ = false;
    }
    nt_ = nt;
    const int gen = start_.load(std::memory_order_relaxed);
    for (std::size_t t = 1; t < nt; ++t) threads_.emplace_back([this, t, gen] { work(t, gen); });
  }

  void work(std::size_t t, int seen) {
    for (;;) {
      await_change(start_, seen);
      seen = start_.load(std::memory_order_acquire);
      if (quit_) return;
      try {
        fn_(ctx_, t, nt_);
      } catch (...) {
        std::terminate();  // as an exception leaving an OpenMP region
      }
      done_.fetch_add(1, std::memory_order_release);
      done_.notify_one();
    }
  }

  std::vector<std::thread> threads_;
  std::size_t nt_ = 1;
  detail::TeamFn fn_ = nullptr;
  void* ctx_ = nullptr;
  bool quit_ = false;
  std::atomic<int> active_{1};  // threads of the team now running: 1 between teams
  alignas(64) std::atomic<int> start_{0};  // one more for each team started
  alignas(64) std::atomic<int> done_{0};   // threads other than the caller done with it
  alignas(64) std::atomic<int> bar_arrived_{0};
  alignas(64) std::atomic<int> bar_gen_{0};
};

Pool& pool() {
  static Pool p;
  return p;
}

}  // namespace

void detail::team_run(std::size_t nt, TeamFn fn, void* ctx) { pool().run(nt, fn, ctx); }

void team_barrier() { pool().barrier(); }

}  // namespace dem
