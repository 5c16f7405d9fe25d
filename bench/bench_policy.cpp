// Decision latency of one agent: Q-values of a node with 8 neighbours at hidden 256, 54 actions,
// Eigen (what the agent runs) vs libtorch (the learner's network) on the same input and weights.
// Medians over 5 repetitions:  bench_policy --benchmark_filter=. (see bench/README in learner/)
#include <benchmark/benchmark.h>

#include <random>

#include "learner/qnet_torch.hpp"
#include "policy/qnet_eigen.hpp"

namespace {

struct Fixture {
  firl::policy::Spec spec;  // gnn/firl in=3 hidden=256,256 actions=54
  firl::learner::GnnQNet net{nullptr};
  std::unique_ptr<firl::policy::EigenQNet> eigen;
  std::vector<float> self, neighbours;  // [3], [8 * 3]
  std::vector<std::vector<float>> nb_vec;
  std::vector<const std::vector<float>*> nb_ptrs;
  Fixture() {
    torch::manual_seed(1);
    net = firl::learner::GnnQNet(spec);
    eigen = std::make_unique<firl::policy::EigenQNet>(firl::learner::export_weights(*net, spec, 1));
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<float> u(-1, 1);
    self = {u(rng), u(rng), u(rng)};
    for (int j = 0; j < 8; ++j) {
      nb_vec.push_back({u(rng), u(rng), u(rng)});
      neighbours.insert(neighbours.end(), nb_vec.back().begin(), nb_vec.back().end());
    }
    for (auto& v : nb_vec) nb_ptrs.push_back(&v);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_EigenDecision(benchmark::State& state) {
  auto& f = fixture();
  std::vector<float> q(54);
  for (auto _ : state) {
    f.eigen->q_values(f.self.data(), f.neighbours.data(), 8, q.data());
    benchmark::DoNotOptimize(q.data());
  }
}

void BM_EigenDecisionVectors(benchmark::State& state) {
  auto& f = fixture();
  for (auto _ : state) {
    auto q = f.eigen->q_values(f.self, f.nb_ptrs);
    benchmark::DoNotOptimize(q.data());
  }
}

// libtorch on the 9-node star (self + 8 neighbours, edges towards self), self's row only.
void BM_TorchDecision(benchmark::State& state) {
  auto& f = fixture();
  torch::set_num_threads(1);
  torch::NoGradGuard no_grad;
  std::vector<float> x(f.self);
  x.insert(x.end(), f.neighbours.begin(), f.neighbours.end());
  std::vector<uint16_t> src, dst;
  for (uint16_t j = 1; j <= 8; ++j) {
    src.push_back(j);
    dst.push_back(0);
  }
  for (auto _ : state) {
    const auto batch = firl::learner::make_dense_batch({{9, 3, x.data(), src.data(), dst.data(), 8}}, 3);
    const auto q = f.net->forward(batch.x, batch.blocked)[0][0].contiguous();  // [54]
    benchmark::DoNotOptimize(q.data_ptr<float>());
  }
}

}  // namespace

BENCHMARK(BM_EigenDecision)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EigenDecisionVectors)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TorchDecision)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
