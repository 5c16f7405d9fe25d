// The decentralised runtime and the in-process one are the same computation: 25 firl-agent
// processes over DDS and the same agents' code inside the coordinator give identical
// trajectories, step by step — positions, sensing, the field (source, d, θ), actions, rewards —
// for the same seed and a fixed policy, over 25 rounds. Once with a partition per agent
// (dds.scope_by partition, domain 123) and once with a topic per agent (topic, domain 125: the
// agents' per-neighbour export readers and the coordinator's per-agent trace readers), both with
// rounds run on the DDS threads (agent.round_thread dds, asserted from the agents' exit lines);
// and once more with a topic per agent and rounds on the agents' main threads (domain 126).
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <regex>
#include <vector>

#include "harness.hpp"

using namespace firl;
using namespace firl::testing;

namespace {
std::vector<std::string> lines(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
}  // namespace

struct Scoping {
  const char* scope_by;
  const char* domain;
  const char* round_thread;
};
class TraceEquivalence : public ::testing::TestWithParam<Scoping> {};

TEST_P(TraceEquivalence, ProcessesAndInProcessGiveIdenticalTrajectories) {
  const std::string dir =
      run_dir(std::string("trace_equivalence_") + GetParam().scope_by + "_" + GetParam().round_thread);
  const std::string cfg = dir + "/swarm.yaml";
  std::ofstream(cfg) << "seed: 7\nepisode: {rounds: 25, episodes: 1}\n"
                        "agent: {policy: field-following, export_deadline_ms: 2000, round_thread: "
                     << GetParam().round_thread << "}\n"
                        "coordinator: {discovery_timeout_s: 60, decision_deadline_ms: 5000}\n"
                        "dds: {scope_by: " << GetParam().scope_by << "}\n";
  const std::map<std::string, std::string> env = {{"FIRL_DOMAIN", GetParam().domain}};
  {
    std::vector<std::unique_ptr<launch::Child>> agents;
    for (int i = 0; i < 25; ++i)
      agents.push_back(std::make_unique<launch::Child>(
          std::vector<std::string>{bin("firl-agent"), "--config", cfg, "--id", std::to_string(i)}, env,
          dir + "/agent_" + std::to_string(i) + ".log"));
    launch::Child coord({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--trace", "--out", dir + "/processes"},
                        env, dir + "/coordinator.log");
    ASSERT_TRUE(coord.wait(std::chrono::seconds(180))) << slurp(dir + "/coordinator.log");
    ASSERT_EQ(coord.status(), 0) << slurp(dir + "/coordinator.log");
  }  // agents stopped here (they also exit on the coordinator's shutdown)
  launch::Child inproc({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--inproc", "--trace", "--out",
                        dir + "/inproc"},
                       env, dir + "/inproc.log");
  ASSERT_TRUE(inproc.wait(std::chrono::seconds(60)));
  ASSERT_EQ(inproc.status(), 0) << slurp(dir + "/inproc.log");

  const auto a = lines(dir + "/processes/trace.csv"), b = lines(dir + "/inproc/trace.csv");
  ASSERT_EQ(a.size(), 1u + 25u * 25u);  // header + 25 agents x 25 rounds
  ASSERT_EQ(a.size(), b.size());
  size_t with_field = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i], b[i]) << "first difference at trace.csv line " << i + 1;
    if (i > 0 && a[i].find(",,,") == std::string::npos) ++with_field;
  }
  EXPECT_EQ(with_field, 625u);  // every agent's export was heard in every round
  // The agents ran with the scoping asked for.
  EXPECT_NE(slurp(dir + "/agent_0.log").find(std::string(" by ") + GetParam().scope_by + ","), std::string::npos)
      << slurp(dir + "/agent_0.log");
  // The rounds ran on the thread asked for: with dds, most decisions were made on a DDS thread
  // (one whose try for the agent's lock failed, as the main thread was at it, left its round to
  // the main thread); with main, none.
  uint64_t on_dds = 0;
  static const std::regex decided("([0-9]+) rounds decided on a DDS thread");
  for (int i = 0; i < 25; ++i) {
    const std::string log = slurp(dir + "/agent_" + std::to_string(i) + ".log");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(log, m, decided)) << log;
    on_dds += std::stoull(m[1]);
  }
  if (std::string(GetParam().round_thread) == "dds")
    EXPECT_GT(on_dds, 625u / 2);
  else
    EXPECT_EQ(on_dds, 0u);
  // Held decisions would make the runs agree trivially: none were missing.
  EXPECT_EQ(slurp(dir + "/processes/steps.csv").find(",1,0\n"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Scoping, TraceEquivalence,
                         ::testing::Values(Scoping{"partition", "123", "dds"}, Scoping{"topic", "125", "dds"},
                                           Scoping{"topic", "126", "main"}),
                         [](const ::testing::TestParamInfo<Scoping>& i) {
                           return std::string(i.param.scope_by) + (std::string(i.param.round_thread) == "main"
                                                                       ? "_main_thread"
                                                                       : "");
                         });
