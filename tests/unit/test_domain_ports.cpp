// How many participants one host can run in a DDS domain (dds/participant.hpp; no DDS traffic).
// Measured in session 27: at domain 231, 200 agents and a coordinator left the last 13 agents
// knowing no participant (188 fit); at domain 232, 70 agents left 8 (63 fit).
#include <gtest/gtest.h>

#include "dds/participant.hpp"

using firl::dds::largest_domain_for;
using firl::dds::participants_per_host;

TEST(DomainPorts, EachDomainHasThePortsItsParticipantIdsReach) {
  EXPECT_EQ(participants_per_host(0), 29063u);  // ids 0..29062: 7411 + 2 x 29062 = 65535
  EXPECT_EQ(participants_per_host(229), 438u);
  EXPECT_EQ(participants_per_host(230), 313u);
  EXPECT_EQ(participants_per_host(231), 188u);
  EXPECT_EQ(participants_per_host(232), 63u);   // 7400 + 58000 + 11 + 2 x 62 = 65535
  EXPECT_EQ(participants_per_host(233), 0u);    // past Fast DDS's last domain: not even id 0
  EXPECT_EQ(participants_per_host(100000), 0u);
  for (uint32_t d = 1; d <= 232; ++d) EXPECT_LE(participants_per_host(d), participants_per_host(d - 1)) << d;
}

TEST(DomainPorts, TheLargestDomainForASwarmIsTheLastWhereItFits) {
  EXPECT_EQ(largest_domain_for(201), 230);  // 200 agents and a coordinator
  EXPECT_EQ(largest_domain_for(188), 231);
  EXPECT_EQ(largest_domain_for(189), 230);
  EXPECT_EQ(largest_domain_for(63), 232);
  EXPECT_EQ(largest_domain_for(1), 232);
  EXPECT_EQ(largest_domain_for(0), 232);
  EXPECT_EQ(largest_domain_for(29063), 0);
  EXPECT_EQ(largest_domain_for(29064), -1);
  for (uint32_t n : {2u, 50u, 201u, 1026u, 5000u, 29063u}) {
    const int d = largest_domain_for(n);
    ASSERT_GE(d, 0) << n;
    EXPECT_GE(participants_per_host(static_cast<uint32_t>(d)), n) << n;
    if (d < 232) EXPECT_LT(participants_per_host(static_cast<uint32_t>(d) + 1), n) << n;
  }
}
