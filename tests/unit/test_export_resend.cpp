// When an agent re-sends its export: twice the median round period, within [100 ms, 1600 ms].
#include <gtest/gtest.h>

#include "agent/export_resend.hpp"

using firl::agent::ExportResend;

TEST(ExportResend, FirstRoundsWaitTheMinimum) {
  ExportResend r;
  EXPECT_EQ(r.first_ms(), ExportResend::kMinMs);
  r.round_started(0, 0, 0.0);
  EXPECT_EQ(r.first_ms(), ExportResend::kMinMs);  // no period yet
}

TEST(ExportResend, SlowRoundsWaitTwiceTheMedianPeriod) {
  ExportResend r;
  // Rounds of 150 ms, one outlier of 900 ms: the median ignores it.
  double t = 0;
  for (uint32_t k = 0; k < 10; ++k) {
    r.round_started(0, k, t);
    t += (k == 4 ? 900.0 : 150.0);
  }
  EXPECT_EQ(r.first_ms(), 300);
}

TEST(ExportResend, FastRoundsKeepTheMinimumAndSlowOnesTheMaximum) {
  ExportResend fast, slow;
  for (uint32_t k = 0; k < 5; ++k) fast.round_started(0, k, 10.0 * k);
  EXPECT_EQ(fast.first_ms(), ExportResend::kMinMs);
  for (uint32_t k = 0; k < 5; ++k) slow.round_started(0, k, 5000.0 * k);
  EXPECT_EQ(slow.first_ms(), ExportResend::kMaxMs);
}

TEST(ExportResend, OnlyConsecutiveRoundsOfOneEpisodeCount) {
  ExportResend r;
  r.round_started(0, 198, 0.0);
  r.round_started(0, 199, 200.0);  // a 200 ms period
  r.round_started(1, 0, 5200.0);   // the gap to a new episode does not count
  r.round_started(1, 2, 9000.0);   // nor does one over a skipped round
  EXPECT_EQ(r.first_ms(), 400);
}

TEST(ExportResend, TheWindowForgetsOldRounds) {
  ExportResend r;
  double t = 0;
  uint32_t k = 0;
  for (; k < 20; ++k, t += 1000.0) r.round_started(0, k, t);  // slow at first
  EXPECT_EQ(r.first_ms(), ExportResend::kMaxMs);
  for (size_t j = 0; j <= ExportResend::kWindow; ++j, ++k, t += 60.0) r.round_started(0, k, t);
  EXPECT_EQ(r.first_ms(), 120);
}

TEST(ExportResend, LaterResendsDoubleUpToTheMaximum) {
  EXPECT_EQ(ExportResend::next_ms(100), 200);
  EXPECT_EQ(ExportResend::next_ms(1000), ExportResend::kMaxMs);
}
