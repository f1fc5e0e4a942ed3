#include "search/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

using popup::WorkerPool;

TEST(WorkerPool, RunsEveryIndexOnceRoundAfterRound) {
  WorkerPool pool(4);
  EXPECT_EQ(pool.threads(), 4u);
  for (size_t n : {0, 1, 2, 3, 7, 100, 1000}) {
    for (int round = 0; round < 20; ++round) {
      std::vector<std::atomic<int>> runs(n);
      pool.run(n, [&](size_t i) { ++runs[i]; });
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(runs[i].load(), 1) << "index " << i << " of " << n;
    }
  }
}

TEST(WorkerPool, SharesTheWorkBetweenItsThreads) {
  WorkerPool pool(3);
  std::mutex mutex;
  std::set<std::thread::id> seen;
  std::atomic<int> waiting{0};
  // Each of the first three items waits until all three have started, so
  // they can only finish on three different threads.
  pool.run(3, [&](size_t) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      seen.insert(std::this_thread::get_id());
    }
    ++waiting;
    while (waiting.load() < 3) std::this_thread::yield();
  });
  EXPECT_EQ(seen.size(), 3u);
}

TEST(WorkerPool, OneThreadRunsOnTheCaller) {
  WorkerPool pool(1);
  std::vector<std::thread::id> where;
  pool.run(5, [&](size_t) { where.push_back(std::this_thread::get_id()); });
  ASSERT_EQ(where.size(), 5u);
  for (const std::thread::id& id : where) EXPECT_EQ(id, std::this_thread::get_id());
}
