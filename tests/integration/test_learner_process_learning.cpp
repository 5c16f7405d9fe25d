// Learning happens (label system, ~50-70 s here): firl-learner with firl-coordinator --inproc on
// domain 122, 14 short episodes on the training scenario (configs/learn25.yaml): the mean
// coverage of the last 3 episodes must be clearly above that of the first 3. The run is
// deterministic (same seed, same numbers), so this checks that training, as configured, improves
// the policy; a control with lr 1e-9 (no learning) and the same epsilon schedule falls instead.
#include <gtest/gtest.h>

#include <vector>

#include "harness.hpp"

using namespace firl;
using namespace firl::testing;
using namespace std::chrono_literals;

namespace {

using Env = std::map<std::string, std::string>;
using Rows = std::vector<std::vector<std::string>>;

Rows read_csv(const std::string& path) {
  Rows rows;
  std::istringstream in(slurp(path));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> fields;
    std::istringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

size_t column(const Rows& rows, const std::string& name) {
  for (size_t i = 0; !rows.empty() && i < rows[0].size(); ++i)
    if (rows[0][i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

std::string config(const std::string& name) { return source("tests/integration/configs/" + name); }

Env learner_env(int domain) { return {{"FIRL_DOMAIN", std::to_string(domain)}, {"OPENBLAS_NUM_THREADS", "2"}}; }

struct Training {
  std::string dir;          // learner output in dir/learner, coordinator's in dir/coordinator
  int agents = 0;           // 0: --inproc
  std::vector<std::string> coordinator_args;
};

// One training run to its end: learner (+ agents) + coordinator; checks every exit code.
void train(const Training& t, const std::string& cfg, const Env& env, double timeout_s = 120) {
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

double mean(const std::vector<double>& v, size_t from, size_t to) {
  double s = 0;
  for (size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

}  // namespace

TEST(LearnerLearning, CoverageImprovesWithTraining) {
  const std::string dir = run_dir("learner_learns");
  const Env env = learner_env(122);
  const uint32_t episodes = 14;
  Training t{dir, 0, {"--scenario", source("launch/scenarios/train.yaml"), "--episodes", std::to_string(episodes)}};
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_NO_FATAL_FAILURE(train(t, config("learn25.yaml"), env, 240));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const Rows rows = read_csv(dir + "/learner/train_episodes.csv");
  ASSERT_EQ(rows.size(), episodes + 1u) << slurp(dir + "/learner/train_episodes.csv");
  const size_t cov = column(rows, "coverage");
  std::vector<double> coverage;
  std::string listing;
  for (size_t r = 1; r < rows.size(); ++r) {
    coverage.push_back(std::stod(rows[r].at(cov)));
    listing += " " + rows[r].at(cov);
  }
  const double first = mean(coverage, 0, 3), last = mean(coverage, coverage.size() - 3, coverage.size());
  std::printf("mean coverage per episode:%s\nfirst 3 episodes %.3f, last 3 episodes %.3f (%.1f s)\n", listing.c_str(),
              first, last, wall);
  EXPECT_GT(last, first + 0.08);
  EXPECT_GT(last, 1.5 * first);
}

