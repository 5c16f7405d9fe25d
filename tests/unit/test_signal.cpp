// dds::Signal: the condition-variable wake-up, and the one whose deadline another thread can move
// while the waiter sleeps (eventfd + timerfd). No DDS traffic. Times are asserted as lower bounds
// (a wait that ended too soon) and generous upper ones (a wait that hung).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"

namespace {

using firl::dds::MatchWatchers;
using firl::dds::Signal;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

TEST(Signal, ConditionModeTimesOutAndKeepsANotificationMadeBeforeTheWait) {
  Signal s;
  auto t = Clock::now();
  EXPECT_FALSE(s.wait_for(milliseconds(30)));
  EXPECT_GE(ms_since(t), 29.0);
  s.notify();
  t = Clock::now();
  EXPECT_TRUE(s.wait_for(std::chrono::seconds(10)));
  EXPECT_LT(ms_since(t), 5000.0);
  EXPECT_THROW(s.arm(Clock::now()), std::logic_error);
  EXPECT_THROW(s.wait(), std::logic_error);
}

TEST(Signal, MovableTimesOutAtTheArmedDeadline) {
  Signal s(Signal::kMovableDeadline);
  const auto t = Clock::now();
  ASSERT_TRUE(s.arm(t + milliseconds(40)));
  EXPECT_FALSE(s.wait());
  EXPECT_GE(ms_since(t), 39.0);
  // wait_until arms for itself.
  const auto t2 = Clock::now();
  EXPECT_FALSE(s.wait_until(t2 + milliseconds(20)));
  EXPECT_GE(ms_since(t2), 19.0);
}

TEST(Signal, MovableKeepsANotificationMadeBeforeTheWaitAndCountsItOnce) {
  Signal s(Signal::kMovableDeadline);
  s.notify();
  s.notify();
  ASSERT_TRUE(s.arm(Clock::time_point::max()));
  auto t = Clock::now();
  EXPECT_TRUE(s.wait());
  EXPECT_LT(ms_since(t), 5000.0);
  // Both were seen: the next wait sleeps to its deadline.
  t = Clock::now();
  ASSERT_TRUE(s.arm(t + milliseconds(30)));
  EXPECT_FALSE(s.wait());
  EXPECT_GE(ms_since(t), 29.0);
}

TEST(Signal, ADeadlineMovedLaterByAnotherThreadDoesNotEndTheWaitEarly) {
  Signal s(Signal::kMovableDeadline);
  const auto t = Clock::now();
  ASSERT_TRUE(s.arm(t + milliseconds(1000)));
  double moved_at = 0;
  std::thread mover([&] {
    std::this_thread::sleep_for(milliseconds(10));
    s.arm(t + milliseconds(1300));
    moved_at = ms_since(t);
  });
  const bool notified = s.wait();
  const double waited = ms_since(t);
  mover.join();
  EXPECT_FALSE(notified);
  // The move must come before the first deadline for the test to say anything (a second of
  // margin: even a loaded machine runs the mover sooner).
  ASSERT_LT(moved_at, 1000.0) << "the mover ran too late to test a moved deadline";
  // Had the move not reached the sleeping waiter, it would have woken at 1000 ms.
  EXPECT_GE(waited, 1299.0);
}

TEST(Signal, ADeadlineMovedEarlierByAnotherThreadEndsTheWaitThen) {
  Signal s(Signal::kMovableDeadline);
  const auto t = Clock::now();
  ASSERT_TRUE(s.arm(t + std::chrono::seconds(30)));
  std::thread mover([&] {
    std::this_thread::sleep_for(milliseconds(20));
    s.arm(Clock::now());
  });
  EXPECT_FALSE(s.wait());
  mover.join();
  const double waited = ms_since(t);
  EXPECT_GE(waited, 19.0);
  EXPECT_LT(waited, 10000.0);
}

TEST(Signal, ANotifyOrStopFromAnotherThreadWakesAWaitWithNoDeadline) {
  Signal s(Signal::kMovableDeadline);
  ASSERT_TRUE(s.arm(Clock::time_point::max()));
  auto t = Clock::now();
  std::thread notifier([&] {
    std::this_thread::sleep_for(milliseconds(30));
    s.notify();
  });
  EXPECT_TRUE(s.wait());
  notifier.join();
  EXPECT_GE(ms_since(t), 29.0);
  EXPECT_LT(ms_since(t), 10000.0);

  t = Clock::now();
  std::thread stopper([&] {
    std::this_thread::sleep_for(milliseconds(30));
    s.stop();
  });
  EXPECT_TRUE(s.wait());
  stopper.join();
  EXPECT_TRUE(s.stopped());
  EXPECT_GE(ms_since(t), 29.0);
  // Stopped: every later wait returns at once (a deadline, so that a regression fails, not hangs).
  t = Clock::now();
  ASSERT_TRUE(s.arm(t + std::chrono::seconds(5)));
  EXPECT_TRUE(s.wait());
  EXPECT_LT(ms_since(t), 4000.0);
}

TEST(Signal, ADeadlineInThePastEndsTheWaitAtOnce) {
  Signal s(Signal::kMovableDeadline);
  for (const Clock::time_point past : {Clock::time_point::min(), Clock::time_point{}, Clock::now() - milliseconds(5)}) {
    const auto t = Clock::now();
    ASSERT_TRUE(s.arm(past));
    EXPECT_FALSE(s.wait());
    EXPECT_LT(ms_since(t), 4000.0);
  }
}

TEST(Signal, ATimerThatFiredWithNoOneWaitingDoesNotEndALaterWaitEarly) {
  Signal s(Signal::kMovableDeadline);
  ASSERT_TRUE(s.arm(Clock::now() + milliseconds(5)));
  std::this_thread::sleep_for(milliseconds(30));  // it fires; nobody reads it
  const auto t = Clock::now();
  ASSERT_TRUE(s.arm(t + milliseconds(200)));  // re-arming drops the expiry not read
  EXPECT_FALSE(s.wait());
  EXPECT_GE(ms_since(t), 199.0);
}

// A notification racing the waiter's going to sleep is never lost: 100 000 hand-offs, any of which
// would sleep to its 10 s deadline if one were. Probabilistic: most hand-offs find the
// notification already counted, and an ordering bug injected on purpose failed it in 3 runs of 4.
TEST(Signal, NoNotificationIsLostToARaceWithTheWaiter) {
  Signal s(Signal::kMovableDeadline);
  std::atomic<int> posted{0}, taken{0};
  constexpr int kRounds = 100000;
  std::thread producer([&] {
    for (int i = 1; i <= kRounds; ++i) {
      while (taken.load() < i - 1) std::this_thread::yield();
      posted.store(i);
      s.notify();
    }
  });
  double longest_ms = 0;
  int lost_at = 0;
  for (int i = 1; i <= kRounds; ++i) {
    while (posted.load() < i && lost_at == 0) {
      ASSERT_TRUE(s.arm(Clock::now() + std::chrono::seconds(10)));
      const auto t = Clock::now();
      s.wait();
      longest_ms = std::max(longest_ms, ms_since(t));
      if (longest_ms > 5000.0) lost_at = i;
    }
    taken.store(i);
  }
  producer.join();
  EXPECT_EQ(lost_at, 0) << "a notification was lost at hand-off " << lost_at << " (a wait of " << longest_ms
                        << " ms)";
}

TEST(MatchWatchers, NotifiesTheSignalsAddedUntilTheyAreRemoved) {
  Signal s(Signal::kMovableDeadline);
  MatchWatchers::process().add(&s);
  MatchWatchers::process().notify();
  ASSERT_TRUE(s.arm(Clock::now() + std::chrono::seconds(10)));
  EXPECT_TRUE(s.wait());
  MatchWatchers::process().remove(&s);
  MatchWatchers::process().notify();
  const auto t = Clock::now();
  ASSERT_TRUE(s.arm(t + milliseconds(30)));
  EXPECT_FALSE(s.wait());
  EXPECT_GE(ms_since(t), 29.0);
}

}  // namespace
