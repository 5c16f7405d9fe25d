// Two real processes exchange typed messages over DDS on their own domain (loopback only):
// 50 status messages and one 324 KB weights message, over the default profile (shared memory +
// UDP on 127.0.0.1) and over UDP on 127.0.0.1 alone.
#include <gtest/gtest.h>

#include "harness.hpp"

using namespace firl;
using namespace firl::testing;

class DdsExchange : public ::testing::TestWithParam<std::pair<const char*, int>> {};

TEST_P(DdsExchange, TypedMessagesArrive) {
  const auto [profile, domain] = GetParam();
  const std::string dir = run_dir(std::string("dds_exchange_") + profile);
  std::map<std::string, std::string> env = {{"FIRL_DOMAIN", std::to_string(domain)}};
  launch::Child rx({tests_bin("dds_probe"), "receive", profile, "50"}, env, dir + "/rx.log");
  launch::Child tx({tests_bin("dds_probe"), "send", profile, "50"}, env, dir + "/tx.log");
  ASSERT_TRUE(rx.wait(std::chrono::seconds(30))) << slurp(dir + "/rx.log");
  ASSERT_TRUE(tx.wait(std::chrono::seconds(15))) << slurp(dir + "/tx.log");
  EXPECT_EQ(rx.status(), 0) << slurp(dir + "/rx.log");
  EXPECT_EQ(tx.status(), 0) << slurp(dir + "/tx.log");
  const std::string got = slurp(dir + "/rx.log");
  EXPECT_EQ(count_lines_with(got, "status round="), 50u);
  EXPECT_NE(got.find("text=hello 49"), std::string::npos);
  // sum of i * 0.5 for i < 81000
  EXPECT_NE(got.find("weights version=7 floats=81000 sum=1640229750.0"), std::string::npos) << got;
}

INSTANTIATE_TEST_SUITE_P(Profiles, DdsExchange,
                         ::testing::Values(std::make_pair("local", 41), std::make_pair("local-udp", 42)));
