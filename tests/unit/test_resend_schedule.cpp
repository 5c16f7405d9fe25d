// When an agent re-sends its export (twice the median round period, within [100 ms, 1600 ms]),
// and the coordinator a perception (twice the median of the durations it is given, from 20 ms);
// a period that waited for a re-send counts as at most half the first interval.
#include <gtest/gtest.h>

#include "agent/resend_schedule.hpp"

using firl::agent::ResendSchedule;

TEST(ResendSchedule, FirstRoundsWaitTheMinimum) {
  ResendSchedule r;
  EXPECT_EQ(r.first_ms(), ResendSchedule::kMinMs);
  r.round_started(0, 0, 0.0);
  EXPECT_EQ(r.first_ms(), ResendSchedule::kMinMs);  // no period yet
}

TEST(ResendSchedule, SlowRoundsWaitTwiceTheMedianPeriod) {
  ResendSchedule r;
  // Rounds of 150 ms, one outlier of 900 ms: the median ignores it.
  double t = 0;
  for (uint32_t k = 0; k < 10; ++k) {
    r.round_started(0, k, t);
    t += (k == 4 ? 900.0 : 150.0);
  }
  EXPECT_EQ(r.first_ms(), 300);
}

TEST(ResendSchedule, FastRoundsKeepTheMinimumAndSlowOnesTheMaximum) {
  ResendSchedule fast, slow;
  for (uint32_t k = 0; k < 5; ++k) fast.round_started(0, k, 10.0 * k);
  EXPECT_EQ(fast.first_ms(), ResendSchedule::kMinMs);
  for (uint32_t k = 0; k < 5; ++k) slow.round_started(0, k, 5000.0 * k);
  EXPECT_EQ(slow.first_ms(), ResendSchedule::kMaxMs);
}

TEST(ResendSchedule, OnlyConsecutiveRoundsOfOneEpisodeCount) {
  ResendSchedule r;
  r.round_started(0, 198, 0.0);
  r.round_started(0, 199, 200.0);  // a 200 ms period
  r.round_started(1, 0, 5200.0);   // the gap to a new episode does not count
  r.round_started(1, 2, 9000.0);   // nor does one over a skipped round
  EXPECT_EQ(r.first_ms(), 400);
}

TEST(ResendSchedule, TheWindowForgetsOldRounds) {
  ResendSchedule r;
  double t = 0;
  uint32_t k = 0;
  for (; k < 20; ++k, t += 1000.0) r.round_started(0, k, t);  // slow at first
  EXPECT_EQ(r.first_ms(), ResendSchedule::kMaxMs);
  for (size_t j = 0; j <= ResendSchedule::kWindow; ++j, ++k, t += 60.0) r.round_started(0, k, t);
  EXPECT_EQ(r.first_ms(), 120);
}

TEST(ResendSchedule, LaterResendsDoubleUpToFourTimesTheFirstAndTheMaximum) {
  ResendSchedule r;  // first interval 100 ms
  EXPECT_EQ(r.next_ms(100), 200);
  EXPECT_EQ(r.next_ms(200), 400);
  EXPECT_EQ(r.next_ms(400), 400);
  ResendSchedule slow;
  for (uint32_t k = 0; k < 5; ++k) slow.round_started(0, k, 500.0 * k);  // first interval 1 000 ms
  EXPECT_EQ(slow.next_ms(1000), ResendSchedule::kMaxMs);
}

TEST(ResendSchedule, GivenDurationsAndBoundsTimeTheCoordinatorsRepairs) {
  ResendSchedule r(20, 1600);
  EXPECT_EQ(r.first_ms(), 20);  // nothing measured yet
  for (double ms : {3.0, 2.5, 4.0, 250.0, 3.5}) r.add(ms);  // one slow round among fast ones
  EXPECT_EQ(r.first_ms(), 20);                            // 2 x 3.5 ms, raised to the minimum
  for (int k = 0; k < 16; ++k) r.add(120.0);              // the window now holds only slow rounds
  EXPECT_EQ(r.first_ms(), 240);
  EXPECT_EQ(r.next_ms(240), 480);
  EXPECT_EQ(r.next_ms(960), 960);  // four times the first
}

// Under heavy loss nearly every round waits for a re-send: those periods must not push the first
// interval up round after round. A swarm slow from its start still gets a long one.
TEST(ResendSchedule, RoundsThatWaitedForAResendDoNotDoubleTheInterval) {
  ResendSchedule lossy;
  double t = 0;
  lossy.round_started(0, 0, t);
  t += 60.0;  // one clean round of 60 ms
  for (uint32_t k = 1; k < 60; ++k) {
    lossy.round_started(0, k, t);
    lossy.resent();                              // this round outlasted the first interval...
    t += lossy.first_ms() + 30.0;                // ... and ended just after the re-send
  }
  EXPECT_EQ(lossy.first_ms(), 120);  // twice the clean round's 60 ms, as after that round
  // Lossy from the first round on: the first period waited for a re-send too.
  ResendSchedule lossy_start;
  t = 0;
  for (uint32_t k = 0; k < 60; ++k) {
    lossy_start.round_started(0, k, t);
    lossy_start.resent();
    t += 3 * lossy_start.first_ms() + 30.0;  // three re-sends a round
  }
  EXPECT_EQ(lossy_start.first_ms(), ResendSchedule::kMinMs);
  // The cost: 300 ms rounds from the start, each outlasting the 100 ms, cannot be told from loss.
  ResendSchedule slow;
  t = 0;
  for (uint32_t k = 0; k < 10; ++k) {
    slow.round_started(0, k, t);
    if (slow.first_ms() < 300) slow.resent();
    t += 300.0;
  }
  EXPECT_EQ(slow.first_ms(), ResendSchedule::kMinMs);
  // One that slows down gradually moves the median: its rounds end before the first re-send.
  ResendSchedule slowing;
  t = 0;
  double period = 40.0;
  int resent = 0;
  for (uint32_t k = 0; k < 60; ++k) {
    period *= 1.05;  // 5 % slower each round: 750 ms at the end
    slowing.round_started(0, k, t);
    if (slowing.first_ms() < period) {
      slowing.resent();
      ++resent;
    }
    t += period;
  }
  EXPECT_GT(slowing.first_ms(), period);  // its rounds still end before the first re-send
  EXPECT_EQ(resent, 0);
  // Counted in full, as before, the lossy rounds would have reached the maximum.
  ResendSchedule full;
  t = 0;
  for (uint32_t k = 0; k < 60; ++k) {
    full.round_started(0, k, t);
    t += (k == 0 ? 60.0 : full.first_ms() + 30.0);
  }
  EXPECT_EQ(full.first_ms(), ResendSchedule::kMaxMs);
}

