// Training runs for the learner's multi-process tests: learner (+ agents) + coordinator.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "harness.hpp"

namespace firl::testing {

using namespace std::chrono_literals;

// No OPENBLAS_* here: the learner sets them from learner.blas_* (test_learner_process checks it).
inline Env learner_env(int domain) { return {{"FIRL_DOMAIN", std::to_string(domain)}}; }

struct Training {
  std::string dir;          // learner output in dir/learner, coordinator's in dir/coordinator
  int agents = 0;           // 0: --inproc
  std::vector<std::string> coordinator_args;
};

// One training run to its end: learner (+ agents) + coordinator; checks every exit code.
inline void train(const Training& t, const std::string& cfg, const Env& env, double timeout_s = 120) {
  std::filesystem::create_directories(t.dir);
  launch::Child learner({bin("firl-learner"), "--config", cfg, "--out", t.dir + "/learner"}, env, t.dir + "/learner.log");
  std::vector<launch::Child> agents;
  for (int i = 0; i < t.agents; ++i)
    agents.emplace_back(std::vector<std::string>{bin("firl-agent"), "--config", cfg, "--id", std::to_string(i)}, env,
                        t.dir + "/agent_" + std::to_string(i) + ".log", "agent " + std::to_string(i));
  std::vector<std::string> argv = {bin("firl-coordinator"), "--config", cfg, "--mode", "train",
                                   "--out", t.dir + "/coordinator"};
  if (t.agents == 0) argv.push_back("--inproc");
  argv.insert(argv.end(), t.coordinator_args.begin(), t.coordinator_args.end());
  launch::Child coordinator(argv, env, t.dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(std::chrono::duration<double>(timeout_s))) << slurp(t.dir + "/coordinator.log");
  ASSERT_EQ(coordinator.status(), 0) << slurp(t.dir + "/coordinator.log") << slurp(t.dir + "/learner.log");
  ASSERT_TRUE(learner.wait(30s)) << "the learner did not exit on the coordinator's shutdown";
  ASSERT_EQ(learner.status(), 0) << slurp(t.dir + "/learner.log");
  for (auto& a : agents) {
    ASSERT_TRUE(a.wait(20s)) << a.name();
    EXPECT_EQ(a.status(), 0) << a.name();
  }
}

}  // namespace firl::testing
