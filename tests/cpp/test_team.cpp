// The solver's team of threads (core/team.hpp): every thread of a team runs its share once, a
// barrier orders what the threads write, the loops cover their range once each with
// OpenMP's splits, the thread count follows omp_set_num_threads, and an exception on the
// calling thread reaches the caller after the others are done. The timed split of a range
// (core/balance.hpp) moves its cuts toward even times.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <numeric>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/balance.hpp"
#include "core/team.hpp"

namespace {

struct Threads {
  int saved = omp_get_max_threads();
  explicit Threads(int n) { omp_set_num_threads(n); }
  ~Threads() { omp_set_num_threads(saved); }
};

TEST(Team, EveryThreadOnceWithTheRequestedCount) {
  for (int n : {1, 2, 3, 4, 2, 1, 3}) {  // growing and shrinking the team
    Threads th(n);
    EXPECT_EQ(dem::team_size(), std::size_t(n));
    EXPECT_EQ(dem::threaded(), n > 1);
    std::vector<std::atomic<int>> ran(8);
    std::atomic<int> bad_nt{0};
    for (int rep = 0; rep < 200; ++rep)
      dem::team([&](std::size_t t, std::size_t nt) {
        if (nt != std::size_t(n)) bad_nt = 1;
        ran[t].fetch_add(1);
      });
    EXPECT_EQ(bad_nt.load(), 0);
    for (int t = 0; t < 8; ++t) EXPECT_EQ(ran[t].load(), t < n ? 200 : 0) << "thread " << t;
  }
}

TEST(Team, BarrierOrdersWrites) {
  // each round every thread writes its slot, passes the barrier and reads every slot: a
  // barrier that let a thread through early would show a slot of the round before
  for (int n : {2, 3}) {
    Threads th(n);
    std::vector<long> slot(std::size_t(n), -1);
    std::atomic<int> stale{0};
    dem::team([&](std::size_t t, std::size_t nt) {
      for (long round = 0; round < 5000; ++round) {
        slot[t] = round;
        dem::team_barrier();
        for (std::size_t u = 0; u < nt; ++u)
          if (slot[u] != round) stale.fetch_add(1);
        dem::team_barrier();  // nobody writes the next round before all have read this one
      }
    });
    EXPECT_EQ(stale.load(), 0) << n << " threads";
  }
}

TEST(Team, BarrierOutsideATeamReturns) {
  Threads th(2);
  dem::team_barrier();  // nothing to wait for
  Threads one(1);
  dem::team([&](std::size_t, std::size_t) { dem::team_barrier(); });
  SUCCEED();
}

TEST(Team, StaticLoopSplitsLikeOpenMP) {
  for (int n : {1, 2, 3}) {
    Threads th(n);
    for (std::size_t m : {std::size_t(0), std::size_t(1), std::size_t(7), std::size_t(1000), std::size_t(1001)}) {
      std::vector<int> count(m, 0), owner(m, -1), omp_owner(m, -1);
      dem::parallel_for(m, [&](std::size_t i) { ++count[i]; });
      for (std::size_t i = 0; i < m; ++i) ASSERT_EQ(count[i], 1) << "index " << i << " of " << m;
      // thread of each index: the team's split against OpenMP's schedule(static)
      dem::team([&](std::size_t t, std::size_t nt) {
        const std::size_t q = m / nt, r = m % nt, lo = t * q + std::min(t, r);
        for (std::size_t i = lo; i < lo + q + (t < r ? 1 : 0); ++i) owner[i] = int(t);
      });
#pragma omp parallel for schedule(static) num_threads(n)
      for (std::size_t i = 0; i < m; ++i) omp_owner[i] = omp_get_thread_num();
      EXPECT_EQ(owner, omp_owner) << n << " threads, " << m << " indices";
    }
  }
}

TEST(Team, DynamicLoopCoversEachIndexOnce) {
  for (int n : {1, 2, 3}) {
    Threads th(n);
    for (int chunk : {1, 7, 256}) {
      const std::size_t m = 10007;
      std::vector<std::atomic<int>> count(m);
      dem::parallel_for_dynamic(m, chunk, [&](std::size_t i) { count[i].fetch_add(1); });
      for (std::size_t i = 0; i < m; ++i) ASSERT_EQ(count[i].load(), 1) << "index " << i;
    }
  }
}

TEST(Team, ExceptionOnTheCallerWaitsForTheOthers) {
  Threads th(2);
  std::atomic<int> finished{0};
  EXPECT_THROW(dem::team([&](std::size_t t, std::size_t) {
                 if (t == 0) throw std::runtime_error("thread 0");
                 std::this_thread::sleep_for(std::chrono::milliseconds(20));
                 finished = 1;
               }),
               std::runtime_error);
  EXPECT_EQ(finished.load(), 1);  // the other thread ran to its end before team() returned
  long sum = 0;                    // and the team still works
  std::vector<long> part(2, 0);
  dem::team([&](std::size_t t, std::size_t) { part[t] = long(t) + 1; });
  sum = std::accumulate(part.begin(), part.end(), 0L);
  EXPECT_EQ(sum, 3);
}

// Thread 0 takes 3 s per item, thread 1 1 s: from even shares the cut moves halfway toward the
// balance (a quarter of the items to thread 0) each pass, and settles there.
TEST(TimedSplit, CutsMoveTowardEvenTimes) {
  dem::TimedSplit sp;
  const std::size_t n = 1000;
  EXPECT_EQ(sp.start(0, 2, n), 0u);
  EXPECT_EQ(sp.start(1, 2, n), 500u);  // even until a pass is timed
  EXPECT_EQ(sp.start(2, 2, n), n);
  double last = 0.5;
  for (int pass = 0; pass < 12; ++pass) {
    const std::size_t c = sp.start(1, 2, n);
    sp.begin(2);
    sp.record(0, 3.0 * double(c), c);
    sp.record(1, 1.0 * double(n - c), n - c);
    sp.update();
    const double cut = double(sp.start(1, 2, n)) / double(n);
    EXPECT_LT(cut, last + 1e-3) << "pass " << pass;
    EXPECT_GT(cut, 0.25 - 2e-3) << "pass " << pass;
    last = cut;
  }
  EXPECT_NEAR(last, 0.25, 3e-3);
  // a pass with a thread that took no measurable time leaves the cuts alone
  sp.begin(2);
  sp.record(0, 0.0, 250);
  sp.record(1, 1.0, 750);
  sp.update();
  EXPECT_NEAR(double(sp.start(1, 2, n)) / double(n), last, 1e-3);
  // one with a thread that had no items puts the cuts back to even
  sp.begin(2);
  sp.record(0, 1.0, 3);
  sp.record(1, 1.0, 0);
  sp.update();
  EXPECT_EQ(sp.start(1, 2, n), 500u);
}

// A thread that once took a thousand times as long (preempted) keeps a tenth of an even
// share, and fixed cuts do not move.
TEST(TimedSplit, FloorAndFixedCuts) {
  dem::TimedSplit sp;
  for (int pass = 0; pass < 20; ++pass) {
    sp.begin(2);
    sp.record(0, 1000.0, sp.start(1, 2, 1000));
    sp.record(1, 1.0, 1000 - sp.start(1, 2, 1000));
    sp.update();
  }
  EXPECT_GE(sp.start(1, 2, 1000), 40u);
  dem::TimedSplit fixed;
  fixed.fix({0.1, 0.6});
  for (int pass = 0; pass < 3; ++pass) {
    fixed.begin(3);
    fixed.record(0, 1.0, 100);
    fixed.record(1, 1.0, 500);
    fixed.record(2, 10.0, 400);
    fixed.update();
  }
  EXPECT_EQ(fixed.start(1, 3, 1000), 100u);
  EXPECT_EQ(fixed.start(2, 3, 1000), 600u);
  EXPECT_EQ(fixed.start(3, 3, 1000), 1000u);
}

}  // namespace
