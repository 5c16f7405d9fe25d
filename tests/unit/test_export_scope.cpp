// The export scope of an agent: widened at once, narrowed only past the slack, and a widening
// keeps the old subscriptions it may.
#include <gtest/gtest.h>

#include "agent/export_scope.hpp"

using firl::agent::rescope;
using V = std::vector<uint32_t>;

TEST(ExportScope, CoveredAndWithinSlackStays) {
  EXPECT_FALSE(rescope({1, 2, 3, 4}, {2, 3}, 2).has_value());
  EXPECT_FALSE(rescope({}, {}, 8).has_value());
}

TEST(ExportScope, SomeoneNewWidensAtOnceKeepingTheOld) {
  const auto next = rescope({1, 2, 3}, {2, 3, 7}, 2);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(*next, (V{1, 2, 3, 7}));  // 1 has just left the reach: kept, within the slack
}

TEST(ExportScope, AWideningPastTheSlackDropsWhatIsNoLongerWanted) {
  const auto next = rescope({1, 2, 3, 4, 5}, {5, 9}, 2);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(*next, (V{5, 9}));
}

TEST(ExportScope, NarrowsOnlyPastTheSlack) {
  EXPECT_FALSE(rescope({1, 2, 3, 4, 5}, {1, 2, 3}, 2).has_value());
  const auto next = rescope({1, 2, 3, 4, 5, 6}, {1, 2, 3}, 2);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(*next, (V{1, 2, 3}));
}

TEST(ExportScope, AnAgentWanderingBackAfterAnotherWideningCostsNoChange) {
  // 9 comes within reach, leaves it as 5 comes, and comes back: the widening for 5 keeps 9, so
  // its return changes nothing (a widening to exactly the wanted agents would have dropped it,
  // and its return would have cost a third change).
  V scope = {1, 2};
  int changes = 0;
  for (const V& want : {V{1, 2, 9}, V{1, 2, 5}, V{1, 2, 5, 9}, V{1, 2, 5}, V{1, 2, 5, 9}}) {
    if (auto next = rescope(scope, want, 8)) {
      scope = *next;
      ++changes;
    }
  }
  EXPECT_EQ(changes, 2);
  EXPECT_EQ(scope, (V{1, 2, 5, 9}));
}
