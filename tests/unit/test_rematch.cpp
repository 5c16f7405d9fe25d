// When an endpoint that has not matched is made again (dds/rematch.hpp): after the first wait
// unmatched, then at doubling waits up to the maximum; a match starts the clock over.
#include <gtest/gtest.h>

#include <vector>

#include "dds/rematch.hpp"

using firl::dds::Rematch;

TEST(Rematch, AMatchedEndpointIsNeverMadeAgain) {
  Rematch r(10, 64);
  for (double t = 0; t < 300; t += 0.2) EXPECT_FALSE(r.due(true, t)) << t;
}

TEST(Rematch, AnUnmatchedEndpointIsMadeAgainAtDoublingWaits) {
  Rematch r(10, 64);
  std::vector<double> at;
  for (int k = 0; k <= 3000; ++k) {  // every 0.1 s for 300 s
    const double t = 5.0 + 0.1 * k;
    if (r.due(false, t)) at.push_back(t);
  }
  // Unmatched from 5 s: made again at 15, 35 (+20), 75 (+40), then every 64 s.
  const std::vector<double> want = {15, 35, 75, 139, 203, 267};
  ASSERT_EQ(at.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(at[i], want[i], 0.11) << i;
}

TEST(Rematch, AMatchStartsTheClockOverFromTheFirstWait) {
  Rematch r(10, 64);
  EXPECT_FALSE(r.due(false, 0));
  EXPECT_TRUE(r.due(false, 10));   // made again; the next wait would be 20 s
  EXPECT_FALSE(r.due(true, 12));   // it matched
  EXPECT_FALSE(r.due(false, 30));  // lost its match at 30 s
  EXPECT_FALSE(r.due(false, 39.9));
  EXPECT_TRUE(r.due(false, 40));   // 10 s later, not 20
}

TEST(Rematch, ARemakeThatStaysUnmatchedWasInVain) {
  Rematch r(10, 64);
  EXPECT_FALSE(r.due(false, 0));
  EXPECT_FALSE(r.remade_in_vain(9, 0));  // never made again yet: not in vain, however long
  EXPECT_TRUE(r.due(false, 10));         // made again at 10 s
  EXPECT_FALSE(r.due(false, 21.9));
  EXPECT_FALSE(r.remade_in_vain(21.9, 12));
  EXPECT_TRUE(r.remade_in_vain(22, 12));  // the new one unmatched 12 s after
  EXPECT_FALSE(r.due(true, 23));          // it matched after all
  EXPECT_FALSE(r.remade_in_vain(100, 12));
  EXPECT_FALSE(r.due(false, 30));         // lost its match (its peer died): never in vain again
  EXPECT_TRUE(r.due(false, 40));
  EXPECT_TRUE(r.due(false, 60));
  EXPECT_FALSE(r.remade_in_vain(100, 12));
  // Never matched, and a grace longer than the next wait: the second remake is in vain at once.
  Rematch quick(2, 64);
  EXPECT_FALSE(quick.due(false, 0));
  EXPECT_TRUE(quick.due(false, 2));
  EXPECT_FALSE(quick.remade_in_vain(5.9, 12));
  EXPECT_TRUE(quick.due(false, 6));  // the next wait was 4 s
  EXPECT_TRUE(quick.remade_in_vain(6, 12));
}
