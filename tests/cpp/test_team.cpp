// The solver's team of threads (core/team.hpp): every thread of a team runs its share once, a
// barrier orders what the threads write, the loops cover their range once each with
// OpenMP's splits, the thread count follows omp_set_num_threads, and an exception on the
// calling thread reaches the caller after the others are done.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <numeric>
#include <stdexcept>
#include <thread>
#include <vector>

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

}  // namespace
