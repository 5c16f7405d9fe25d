// Unit tests of the learner core: transition pairing, replay buffers, epsilon, the DQN update
// (hand-computed Huber/targets, learning, target sync period) and exact checkpoint resume.
// Torch-free: the trainer's header hides libtorch; expected values come from EigenQNet.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <set>

#include "learner/blas.hpp"
#include "learner/dqn.hpp"
#include "learner/replay_buffer.hpp"
#include "policy/qnet_eigen.hpp"

namespace fl = firl::learner;
namespace fp = firl::policy;
using firl::GraphStep;

namespace {

// A radio graph step: random positions in a square, edges within 300 m both ways.
GraphStep make_step(std::mt19937_64& rng, uint32_t episode, uint32_t round, uint16_t n,
                    uint32_t actions, bool last = false) {
  std::uniform_real_distribution<double> pos(0, 700);
  std::uniform_real_distribution<float> f(-1, 1);
  GraphStep s;
  s.episode = episode;
  s.round = round;
  s.last = last;
  s.num_nodes = n;
  s.feature_dim = 3;
  std::vector<std::pair<double, double>> p(n);
  for (auto& q : p) q = {pos(rng), pos(rng)};
  for (uint16_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) s.features.push_back(f(rng));
    s.actions.push_back(static_cast<uint16_t>(rng() % actions));
    s.rewards.push_back(-std::abs(f(rng)));
    for (uint16_t j = 0; j < n; ++j)
      if (i != j && std::hypot(p[i].first - p[j].first, p[i].second - p[j].second) <= 300) {
        s.edge_src.push_back(j);
        s.edge_dst.push_back(i);
      }
  }
  return s;
}

firl::config::Config small_config(firl::config::Method method) {
  firl::config::Config c;
  c.seed = 3;
  c.method = method;
  c.world.headings = 4;          // 4 x 2 = 8 actions
  c.world.speeds = {0.0, 5.0};
  c.network.hidden = 16;
  c.network.hidden2 = 12;
  c.network.mlp_hidden = 10;
  c.learner.buffer = 30;
  c.learner.batch = 4;
  c.learner.mlp_buffer = 200;
  c.learner.mlp_batch = 16;
  c.learner.lr = 1e-3;
  c.learner.target_sync = 5;
  c.learner.threads = 1;
  return c;
}

void fill(fl::DqnTrainer& t, std::mt19937_64& rng, uint32_t episode, uint32_t rounds, uint16_t n) {
  for (uint32_t r = 0; r < rounds; ++r)
    t.observe(make_step(rng, episode, r, n, t.spec().actions, r + 1 == rounds));
}

bool same(const fp::Weights& a, const fp::Weights& b) {
  if (a.tensors.size() != b.tensors.size()) return false;
  for (size_t i = 0; i < a.tensors.size(); ++i)
    if (a.tensors[i].data != b.tensors[i].data) return false;
  return true;
}

// Q-values of node i from its 1-hop neighbourhood in graph (features, src, dst).
std::vector<float> local_q(const fp::EigenQNet& net, const std::vector<float>& x,
                           const std::vector<uint16_t>& src, const std::vector<uint16_t>& dst,
                           uint16_t i) {
  std::vector<std::vector<float>> nb;
  for (size_t e = 0; e < src.size(); ++e)
    if (dst[e] == i) nb.emplace_back(x.begin() + src[e] * 3, x.begin() + src[e] * 3 + 3);
  std::vector<const std::vector<float>*> ptrs;
  for (auto& v : nb) ptrs.push_back(&v);
  return net.q_values(std::vector<float>(x.begin() + i * 3, x.begin() + i * 3 + 3), ptrs);
}

}  // namespace

TEST(TransitionAssembler, PairsConsecutiveStepsOfAnEpisode) {
  std::mt19937_64 rng(1);
  fl::TransitionAssembler as(8);
  std::vector<GraphStep> steps;
  for (uint32_t r = 0; r < 5; ++r) steps.push_back(make_step(rng, 1, r, 6, 8, r == 4));
  EXPECT_FALSE(as.push(steps[0]).has_value());
  for (uint32_t r = 1; r < 5; ++r) {
    auto t = as.push(steps[r]);
    ASSERT_TRUE(t.has_value());
    // transition t = (features_t, edges_t, actions_t, rewards_t, features_t+1, edges_t+1)
    EXPECT_EQ(t->round, r - 1);
    EXPECT_EQ(t->features, steps[r - 1].features);
    EXPECT_EQ(t->src, steps[r - 1].edge_src);
    EXPECT_EQ(t->actions, steps[r - 1].actions);
    EXPECT_EQ(t->rewards, steps[r - 1].rewards);
    EXPECT_EQ(t->next_features, steps[r].features);
    EXPECT_EQ(t->next_dst, steps[r].edge_dst);
  }
  // The last step left nothing pending; a new episode starts fresh.
  EXPECT_FALSE(as.has_pending());
  EXPECT_FALSE(as.push(make_step(rng, 2, 0, 6, 8)).has_value());
  // A gap in rounds or another episode does not pair.
  EXPECT_FALSE(as.push(make_step(rng, 2, 2, 6, 8)).has_value());
  EXPECT_FALSE(as.push(make_step(rng, 3, 3, 6, 8)).has_value());
  EXPECT_TRUE(as.push(make_step(rng, 3, 4, 6, 8)).has_value());
  // Malformed steps are rejected and leave the pending step in place.
  auto bad = make_step(rng, 3, 5, 6, 8);
  bad.actions[2] = 8;
  EXPECT_THROW(as.push(bad), std::invalid_argument);
  bad = make_step(rng, 3, 5, 6, 8);
  bad.features.pop_back();
  EXPECT_THROW(as.push(bad), std::invalid_argument);
  bad = make_step(rng, 3, 5, 6, 8);
  bad.edge_src.push_back(9);
  bad.edge_dst.push_back(0);
  EXPECT_THROW(as.push(bad), std::invalid_argument);
  bad = make_step(rng, 3, 5, 6, 8);
  bad.rewards[0] = NAN;
  EXPECT_THROW(as.push(bad), std::invalid_argument);
  EXPECT_TRUE(as.push(make_step(rng, 3, 5, 6, 8)).has_value());
}

TEST(RingBuffer, CapacitySamplingAndRngState) {
  fl::RingBuffer<fl::AgentTransition> buf(5);
  for (int i = 0; i < 8; ++i) buf.add(fl::AgentTransition{{float(i)}, 0, 0.0f, {float(i)}});
  ASSERT_EQ(buf.size(), 5u);
  std::multiset<float> kept;
  for (size_t i = 0; i < 5; ++i) kept.insert(buf.at(i).features[0]);
  EXPECT_EQ(kept, (std::multiset<float>{3, 4, 5, 6, 7}));
  std::mt19937_64 rng(4);
  const std::string state = fl::rng_state(rng);
  const auto s1 = buf.sample(5, rng);
  EXPECT_EQ(std::set<size_t>(s1.begin(), s1.end()).size(), 5u);
  fl::set_rng_state(rng, state);
  EXPECT_EQ(buf.sample(5, rng), s1);
  EXPECT_THROW(buf.sample(6, rng), std::logic_error);
  // Uniform: each index drawn about equally often in samples of 2.
  std::vector<int> counts(5);
  for (int k = 0; k < 5000; ++k)
    for (size_t i : buf.sample(2, rng)) ++counts[i];
  for (int c : counts) EXPECT_NEAR(c, 2000, 200);
}

// learner.blas_kernels: auto follows the CPU's flags (read here from /proc/cpuinfo, not from the
// compiler's builtins the learner uses); openblas and core names pass through; an
// OPENBLAS_CORETYPE in the environment is never replaced (so apply returns, with no exec).
TEST(BlasKernels, SettingsAndTheEnvironment) {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, flags;
  while (std::getline(cpuinfo, line))
    if (line.rfind("flags", 0) == 0) {
      flags = line + " ";
      break;
    }
  ASSERT_FALSE(flags.empty());
  auto has = [&](const char* f) { return flags.find(std::string(" ") + f + " ") != std::string::npos; };
  const std::string expected = has("avx512f") ? "" : (has("avx2") && has("fma") ? "Haswell" : "");
  EXPECT_EQ(fl::wanted_blas_kernels("auto"), expected) << flags;
  EXPECT_EQ(fl::wanted_blas_kernels("openblas"), "");
  EXPECT_EQ(fl::wanted_blas_kernels("SkylakeX"), "SkylakeX");

  // Variables the environment names stay; apply_blas_settings returns (no exec) when it has
  // nothing left to set.
  const char* names[] = {"OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OPENBLAS_THREAD_TIMEOUT", "FIRL_BLAS_SET"};
  std::vector<std::pair<std::string, std::string>> saved;
  for (const char* n : names)
    if (const char* v = std::getenv(n)) saved.emplace_back(n, v);
  ::setenv("OPENBLAS_CORETYPE", "Sandybridge", 1);
  ::setenv("OPENBLAS_NUM_THREADS", "3", 1);
  ::setenv("OPENBLAS_THREAD_TIMEOUT", "9", 1);
  ::unsetenv("FIRL_BLAS_SET");
  firl::config::LearnerConfig l;  // auto, 2 threads, timeout 4
  std::string error;
  char arg0[] = "test_learner";
  char* argv[] = {arg0, nullptr};
  fl::apply_blas_settings(l, argv, &error);
  EXPECT_EQ(error, "");
  EXPECT_STREQ(std::getenv("OPENBLAS_CORETYPE"), "Sandybridge");
  EXPECT_STREQ(std::getenv("OPENBLAS_NUM_THREADS"), "3");
  EXPECT_STREQ(std::getenv("OPENBLAS_THREAD_TIMEOUT"), "9");
  EXPECT_NE(fl::blas_description().find(
                "OPENBLAS_CORETYPE=Sandybridge, OPENBLAS_NUM_THREADS=3, OPENBLAS_THREAD_TIMEOUT=9 from the environment"),
            std::string::npos)
      << fl::blas_description();
  for (const char* n : names) ::unsetenv(n);
  l.blas_kernels = "openblas";
  l.blas_threads = 0;
  l.blas_thread_timeout = 0;
  fl::apply_blas_settings(l, argv, &error);  // OpenBLAS's own choices: nothing to set
  EXPECT_EQ(error, "");
  EXPECT_EQ(std::getenv("FIRL_BLAS_SET"), nullptr);
  EXPECT_NE(fl::blas_description().find("(OpenBLAS's own kernels)"), std::string::npos) << fl::blas_description();
  for (const auto& [n, v] : saved) ::setenv(n.c_str(), v.c_str(), 1);
}

TEST(DqnTrainer, EpsilonSchedule) {
  fl::DqnTrainer t(small_config(firl::config::Method::kFirl));
  EXPECT_DOUBLE_EQ(t.epsilon(0), 0.99);
  EXPECT_NEAR(t.epsilon(10), 0.02 + 0.97 * std::exp(-1.0), 1e-12);
  EXPECT_NEAR(t.epsilon(1000), 0.02, 1e-12);
}

TEST(DqnTrainer, SpecFromMethod) {
  EXPECT_EQ(fl::DqnTrainer::spec_for(firl::config::Config{}).describe(), "gnn/firl in=3 hidden=256,256 actions=54");
  auto c = firl::config::Config{};
  c.method = firl::config::Method::kGnn;
  EXPECT_EQ(fl::DqnTrainer::spec_for(c).describe(), "gnn/nofield in=3 hidden=256,256 actions=54");
  c.method = firl::config::Method::kMlp;
  EXPECT_EQ(fl::DqnTrainer::spec_for(c).describe(), "mlp/firl in=3 hidden=64,64 actions=54");
}

// Loss of one update on one transition equals the hand computation from EigenQNet.
TEST(DqnTrainer, HuberAndTargetsMatchHandComputation) {
  auto cfg = small_config(firl::config::Method::kFirl);
  cfg.learner.buffer = 1;
  cfg.learner.batch = 1;
  cfg.learner.gamma = 0.9;
  fl::DqnTrainer t(cfg);
  std::mt19937_64 rng(5);
  // Larger weights than the init, so that Q-values and TD errors are not tiny.
  fp::Weights target = t.weights(1);
  for (auto& ten : target.tensors)
    for (auto& v : ten.data) v *= 2.5f;
  t.set_weights(target);
  auto s0 = make_step(rng, 0, 0, 5, 8), s1 = make_step(rng, 0, 1, 5, 8);
  s0.rewards = {-0.5f, -3.0f, 2.5f, -0.1f, 0.0f};  // large TD errors hit the linear part
  t.observe(s0);
  t.observe(s1);
  ASSERT_TRUE(t.ready());
  // Online and target nets both hold `target` before the update.
  fp::EigenQNet q_target(target);
  double expected = 0.0;
  fp::EigenQNet q_online_net(target);
  for (uint16_t i = 0; i < 5; ++i) {
    const auto q = local_q(q_online_net, s0.features, s0.edge_src, s0.edge_dst, i);
    const auto qn = local_q(q_target, s1.features, s1.edge_src, s1.edge_dst, i);
    const double y = s0.rewards[i] + 0.9 * *std::max_element(qn.begin(), qn.end());
    const double d = std::abs(q[s0.actions[i]] - y);
    expected += d <= 1.0 ? 0.5 * d * d : d - 0.5;
  }
  expected /= 5;
  const auto st = t.update();
  EXPECT_NEAR(st.loss, expected, 1e-5);
  EXPECT_EQ(st.updates, 1u);
  // The online net moved, the target did not.
  EXPECT_FALSE(same(t.weights(1), target));
  EXPECT_TRUE(same(t.target_weights(), target));
}

TEST(DqnTrainer, TargetSyncsExactlyEveryCUpdates) {
  auto cfg = small_config(firl::config::Method::kFirl);
  cfg.learner.target_sync = 3;
  fl::DqnTrainer t(cfg);
  std::mt19937_64 rng(6);
  fill(t, rng, 0, 12, 7);
  fp::Weights prev_target = t.target_weights();
  for (int u = 1; u <= 10; ++u) {
    const auto st = t.update();
    const fp::Weights tgt = t.target_weights();
    if (u % 3 == 0) {
      EXPECT_TRUE(st.target_synced) << u;
      EXPECT_TRUE(same(tgt, t.weights(0))) << u;
      EXPECT_FALSE(same(tgt, prev_target)) << u;
    } else {
      EXPECT_FALSE(st.target_synced) << u;
      EXPECT_TRUE(same(tgt, prev_target)) << u;
      EXPECT_FALSE(same(tgt, t.weights(0))) << u;
    }
    prev_target = tgt;
  }
}

TEST(DqnTrainer, LossDecreasesOnAFixedBatch) {
  for (auto method : {firl::config::Method::kFirl, firl::config::Method::kMlp}) {
    auto cfg = small_config(method);
    cfg.learner.buffer = 4;
    cfg.learner.batch = 4;         // the whole buffer every update
    cfg.learner.mlp_buffer = 24;
    cfg.learner.mlp_batch = 24;
    cfg.learner.target_sync = 100000;  // fixed targets
    cfg.learner.lr = 3e-3;
    fl::DqnTrainer t(cfg);
    std::mt19937_64 rng(7);
    fill(t, rng, 0, 5, 6);
    ASSERT_TRUE(t.ready());
    const double first = t.update().loss;
    double last = first;
    for (int u = 0; u < 300; ++u) last = t.update().loss;
    EXPECT_LT(last, 0.2 * first) << "method " << int(method) << " first " << first << " last " << last;
  }
}

TEST(DqnTrainer, VaryingGraphSizesTrain) {
  fl::DqnTrainer t(small_config(firl::config::Method::kGnn));
  std::mt19937_64 rng(8);
  for (uint16_t n : {3, 9, 1, 14}) fill(t, rng, n, 3, n);
  ASSERT_TRUE(t.ready());
  for (int u = 0; u < 5; ++u) EXPECT_TRUE(std::isfinite(t.update().loss));
}

TEST(DqnTrainer, CheckpointResumeIsExact) {
  for (auto method : {firl::config::Method::kFirl, firl::config::Method::kMlp}) {
    const auto cfg = small_config(method);
    const std::string path = ::testing::TempDir() + "/firl_dqn_resume.ckpt";
    std::mt19937_64 rng(9);
    // The same future graph steps for both runs.
    std::vector<GraphStep> later;
    for (uint32_t r = 0; r < 6; ++r) later.push_back(make_step(rng, 1, r, 7, 8, r == 5));
    fl::DqnTrainer a(cfg);
    fill(a, rng, 0, 12, 7);
    a.observe(make_step(rng, 1, 0, 7, 8));  // leaves a pending step in the checkpoint
    for (int u = 0; u < 7; ++u) a.update();
    a.set_version(3);
    a.save_checkpoint(path);
    auto run_on = [&](fl::DqnTrainer& t) {
      for (int u = 0; u < 9; ++u) {
        if (u + 1 < 6) t.observe(later[static_cast<size_t>(u + 1)]);  // pairs with the pending step
        t.update();
      }
    };
    run_on(a);
    fl::DqnTrainer b(cfg);
    b.load_checkpoint(path);
    EXPECT_EQ(b.updates(), 7u);
    EXPECT_EQ(b.version(), 3u);
    run_on(b);
    EXPECT_EQ(a.updates(), b.updates());
    EXPECT_EQ(a.buffer_size(), b.buffer_size());
    EXPECT_TRUE(same(a.weights(0), b.weights(0))) << int(method);
    EXPECT_TRUE(same(a.target_weights(), b.target_weights())) << int(method);
    // A further update is identical too (optimizer state, RNG).
    EXPECT_EQ(a.update().loss, b.update().loss);
    std::remove(path.c_str());
  }
}

TEST(DqnTrainer, BadCheckpointsAreRejectedAndLeaveTheTrainerUnchanged) {
  const auto cfg = small_config(firl::config::Method::kFirl);
  const std::string path = ::testing::TempDir() + "/firl_dqn_bad.ckpt";
  std::mt19937_64 rng(10);
  fl::DqnTrainer a(cfg);
  fill(a, rng, 0, 8, 5);
  a.update();
  a.save_checkpoint(path);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fl::DqnTrainer b(cfg);
  const auto before = b.weights(0);
  for (size_t cut : {size_t{0}, size_t{5}, size_t{40}, bytes.size() / 2, bytes.size() - 3}) {
    std::ofstream(path, std::ios::binary) << bytes.substr(0, cut);
    EXPECT_THROW(b.load_checkpoint(path), std::runtime_error) << cut;
    EXPECT_TRUE(same(b.weights(0), before));
    EXPECT_EQ(b.updates(), 0u);
  }
  // Another spec.
  std::ofstream(path, std::ios::binary) << bytes;
  auto other = cfg;
  other.network.hidden = 8;
  fl::DqnTrainer c(other);
  EXPECT_THROW(c.load_checkpoint(path), std::runtime_error);
  EXPECT_THROW(b.load_checkpoint("/nonexistent/x.ckpt"), std::runtime_error);
  std::remove(path.c_str());
}
