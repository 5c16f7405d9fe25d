// Two real processes exchange typed messages over DDS on their own domain (loopback only):
// 50 status messages, one 324 KB weights message and a burst of 30 perceptions, over the default
// profile (UDP on 127.0.0.1), the local-udp one, and local-shm (shared memory + UDP on
// 127.0.0.1). Perceptions, a bounded type, go by data-sharing on every profile: the receiver maps
// the sender's pool.
#include <gtest/gtest.h>

#include "harness.hpp"

using namespace firl;
using namespace firl::testing;

struct Exchange {
  const char* name;
  const char* profile;
  int domain;
};
void PrintTo(const Exchange& e, std::ostream* os) { *os << e.name; }
class DdsExchange : public ::testing::TestWithParam<Exchange> {};

TEST_P(DdsExchange, TypedMessagesArrive) {
  const Exchange& how = GetParam();
  const std::string dir = run_dir(std::string("dds_exchange_") + how.name);
  const std::map<std::string, std::string> env = {{"FIRL_DOMAIN", std::to_string(how.domain)}};
  launch::Child rx({tests_bin("dds_probe"), "receive", how.profile, "50"}, env, dir + "/rx.log");
  launch::Child tx({tests_bin("dds_probe"), "send", how.profile, "50"}, env, dir + "/tx.log");
  ASSERT_TRUE(rx.wait(std::chrono::seconds(30))) << slurp(dir + "/rx.log");
  ASSERT_TRUE(tx.wait(std::chrono::seconds(15))) << slurp(dir + "/tx.log");
  EXPECT_EQ(rx.status(), 0) << slurp(dir + "/rx.log");
  EXPECT_EQ(tx.status(), 0) << slurp(dir + "/tx.log");
  const std::string got = slurp(dir + "/rx.log");
  EXPECT_EQ(count_lines_with(got, "status round="), 50u);
  EXPECT_NE(got.find("text=hello 49"), std::string::npos);
  // sum of i * 0.5 for i < 81000
  EXPECT_NE(got.find("weights version=7 floats=81000 sum=1640229750.0"), std::string::npos) << got;
  // 30 x (1 + 2) + (0 + ... + 29)
  EXPECT_NE(got.find("perceptions 30 offset_sum=525.0"), std::string::npos) << got;
  EXPECT_EQ(got.find("data-sharing segments of others mapped: 0"), std::string::npos) << got;
  EXPECT_NE(got.find("data-sharing segments of others mapped: "), std::string::npos) << got;
}

INSTANTIATE_TEST_SUITE_P(Profiles, DdsExchange,
                         ::testing::Values(Exchange{"local", "local", 41}, Exchange{"local_udp", "local-udp", 42},
                                           Exchange{"local_shm", "local-shm", 43}),
                         [](const ::testing::TestParamInfo<Exchange>& i) { return std::string(i.param.name); });
