// Decision latency of one agent: Q-values of a node with 8 neighbours at hidden 256, 54 actions,
// Eigen (what the agent runs) vs libtorch (the learner's network) on the same input and weights.
// Also what an agent does with each weights push before it installs one: the message's checksum
// (CRC-32 over 325 KB, eight bytes a step against one) and its checks (from_message).
// Medians over 5 repetitions:  bench_policy --benchmark_filter=. (see bench/README in learner/)
#include <benchmark/benchmark.h>

#include <random>

#include "learner/qnet_torch.hpp"
#include "policy/policy_weights.hpp"
#include "policy/qnet_eigen.hpp"
#include "protocol/crc32.hpp"

namespace {

struct Fixture {
  firl::policy::Spec spec;  // gnn/firl in=3 hidden=256,256 actions=54
  firl::learner::GnnQNet net{nullptr};
  firl::policy::Weights weights;
  std::unique_ptr<firl::policy::EigenQNet> eigen;
  std::vector<float> self, neighbours;  // [3], [8 * 3]
  std::vector<std::vector<float>> nb_vec;
  std::vector<const std::vector<float>*> nb_ptrs;
  Fixture() {
    torch::manual_seed(1);
    net = firl::learner::GnnQNet(spec);
    weights = firl::learner::export_weights(*net, spec, 1);
    eigen = std::make_unique<firl::policy::EigenQNet>(weights);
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

// The weights message of the fixture's policy (81 206 floats).
const firl::WeightsMsg& weights_message() {
  static const firl::WeightsMsg m = firl::policy::to_message(fixture().weights);
  return m;
}

size_t weights_bytes() {
  size_t n = 0;
  for (const auto& t : weights_message().tensors) n += t.data.size() * sizeof(float);
  return n;
}

template <uint32_t (*Crc)(const void*, size_t, uint32_t)>
void BM_WeightsCrc(benchmark::State& state) {
  const auto& m = weights_message();
  for (auto _ : state) {
    uint32_t c = 0;
    for (const auto& t : m.tensors) c = Crc(t.data.data(), t.data.size() * sizeof(float), c);
    benchmark::DoNotOptimize(c);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * weights_bytes()));
}

void BM_WeightsFromMessage(benchmark::State& state) {
  const auto& m = weights_message();
  for (auto _ : state) {
    auto w = firl::policy::from_message(m);
    benchmark::DoNotOptimize(w.tensors.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * weights_bytes()));
}

}  // namespace

BENCHMARK_TEMPLATE(BM_WeightsCrc, firl::crc32_bytewise)
    ->Name("BM_WeightsCrc/bytewise")
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_WeightsCrc, firl::crc32)
    ->Name("BM_WeightsCrc/sliced")
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WeightsFromMessage)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EigenDecision)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EigenDecisionVectors)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TorchDecision)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
