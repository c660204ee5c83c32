#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pretouch/core/parallel.hpp"

using namespace pretouch;

namespace {
// Restores the budget a test changed, so that tests stay independent.
struct BudgetGuard {
  int saved = threadBudget();
  ~BudgetGuard() { setThreadBudget(saved); }
};
}  // namespace

TEST(ParallelFor, RunsEveryPartOnceWhateverTheBudget) {
  BudgetGuard guard;
  for (int budget : {1, 2, 8}) {
    setThreadBudget(budget);
    std::vector<int> runs(1000, 0);
    parallelFor(static_cast<int>(runs.size()), [&](int p) { ++runs[p]; });
    for (int r : runs) ASSERT_EQ(r, 1) << "budget " << budget;
  }
  parallelFor(0, [](int) { FAIL() << "no part to run"; });
}

TEST(ParallelFor, BudgetOfOneKeepsEveryPartOnTheCallersThread) {
  BudgetGuard guard;
  setThreadBudget(1);
  const auto caller = std::this_thread::get_id();
  std::atomic<int> elsewhere{0};
  parallelFor(64, [&](int) {
    if (std::this_thread::get_id() != caller) ++elsewhere;
  });
  EXPECT_EQ(elsewhere.load(), 0);
}

TEST(ParallelFor, NeverRunsMoreThreadsThanTheBudget) {
  BudgetGuard guard;
  setThreadBudget(3);
  std::mutex m;
  std::set<std::thread::id> seen;
  // Nested calls draw on the same budget: the inner loops get what the outer left.
  parallelFor(6, [&](int) {
    parallelFor(6, [&](int) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      std::lock_guard<std::mutex> lock(m);
      seen.insert(std::this_thread::get_id());
    });
  });
  EXPECT_LE(seen.size(), 3u);
  EXPECT_EQ(detail::claimThreads(2), 2) << "every thread was given back";
  detail::releaseThreads(2);
}

TEST(ParallelFor, RethrowsTheLowestFailedPartsException) {
  BudgetGuard guard;
  for (int budget : {1, 4}) {
    setThreadBudget(budget);
    try {
      parallelFor(8, [](int p) {
        if (p == 3 || p == 5) throw std::runtime_error("part " + std::to_string(p));
      });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "part 3") << "budget " << budget;
    }
  }
}

TEST(ParallelFor, BudgetBelowOneCountsAsOne) {
  BudgetGuard guard;
  setThreadBudget(0);
  EXPECT_EQ(threadBudget(), 1);
  setThreadBudget(-5);
  EXPECT_EQ(threadBudget(), 1);
}
