// Cost of one world round: step (motion, neighbourhood, rewards) and metrics (coverage, inside),
// at 25, 100 and 200 agents. "Spread" is the case-study lattice (200 m cells, most discs outside
// the phenomenon); "Dense" packs every agent's disc into the phenomenon area (the worst case for
// coverage); "Moving" rebuilds the phenomenon mask every step.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "coordinator/coverage.hpp"
#include "coordinator/world.hpp"

namespace {

using namespace firl;

enum class Layout { kSpread, kDense, kMoving };

config::WorldConfig make_config(int agents, Layout layout) {
  config::WorldConfig cfg;
  cfg.lattice_cols = agents <= 25 ? 5 : 10;
  cfg.lattice_rows = static_cast<uint32_t>(agents) / cfg.lattice_cols;
  if (layout == Layout::kDense) {
    // A square of 260 m centred in the 370 m wide phenomenon disc.
    cfg.lattice_spacing = 260.0 / (std::max(cfg.lattice_rows, cfg.lattice_cols) - 1);
    cfg.lattice_origin_x = cfg.lattice_origin_y = 750.0 - 130.0;
    cfg.jitter = 1.0;
  }
  if (layout == Layout::kMoving) {
    cfg.phenomena[0].center_uniform = {200, 800};
    cfg.phenomena[0].speed = 5;
  }
  return cfg;
}

// Seeded random actions, one row per round, cycled through.
std::vector<std::vector<uint16_t>> make_actions(const world::Model& model, int rounds) {
  std::mt19937_64 rng(7);
  std::vector<std::vector<uint16_t>> out(rounds, std::vector<uint16_t>(model.num_agents()));
  for (auto& row : out) {
    for (uint16_t& a : row) a = static_cast<uint16_t>(rng() % model.num_actions());
  }
  return out;
}

void run(benchmark::State& bs, Layout layout, bool with_step, bool with_metrics) {
  const world::Model model{make_config(static_cast<int>(bs.range(0)), layout)};
  const auto actions = make_actions(model, 200);
  world::State state = world::reset(model, 1, 0);
  world::CoverageRaster raster;
  world::StepResult result = world::step(model, state, actions[0]);
  std::size_t k = 0;
  for (auto _ : bs) {
    // A new episode every 200 rounds, as in training (outside the timing would hide the rebuild).
    if (++k % 200 == 0) state = world::reset(model, 1, static_cast<uint32_t>(k / 200));
    if (with_step) {
      result = world::step(model, state, actions[k % 200]);
      benchmark::DoNotOptimize(result.mean_reward);
    }
    if (with_metrics) {
      const world::Metrics m = world::metrics(model, state, result, raster);
      benchmark::DoNotOptimize(m.coverage);
    }
  }
  bs.counters["agents"] = static_cast<double>(model.num_agents());
  bs.SetItemsProcessed(bs.iterations());
}

void BM_Step(benchmark::State& bs) { run(bs, Layout::kSpread, true, false); }
void BM_Metrics(benchmark::State& bs) { run(bs, Layout::kSpread, false, true); }
void BM_StepMetrics(benchmark::State& bs) { run(bs, Layout::kSpread, true, true); }
void BM_StepMetricsDense(benchmark::State& bs) { run(bs, Layout::kDense, true, true); }
void BM_StepMetricsMoving(benchmark::State& bs) { run(bs, Layout::kMoving, true, true); }

BENCHMARK(BM_Step)->Arg(25)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Metrics)->Arg(25)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepMetrics)->Arg(25)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepMetricsDense)->Arg(25)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StepMetricsMoving)->Arg(25)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
