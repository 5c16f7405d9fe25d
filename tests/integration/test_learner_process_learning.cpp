// Learning happens (label system, ~50-70 s here): firl-learner with firl-coordinator --inproc on
// domain 142, 14 short episodes on the training scenario (configs/learn25.yaml): the mean
// coverage of the last 3 episodes must be clearly above that of the first 3. The run is
// deterministic (same seed, same numbers), so this checks that training, as configured, improves
// the policy; a control with lr 1e-9 (no learning) and the same epsilon schedule falls instead.
#include <gtest/gtest.h>

#include <vector>

#include "harness.hpp"
#include "learner_fixture.hpp"

using namespace firl;
using namespace firl::testing;
using namespace std::chrono_literals;

namespace {




double mean(const std::vector<double>& v, size_t from, size_t to) {
  double s = 0;
  for (size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

}  // namespace

TEST(LearnerLearning, CoverageImprovesWithTraining) {
  const std::string dir = run_dir("learner_learns");
  const Env env = learner_env(142);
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

