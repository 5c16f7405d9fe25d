// DQN updates per second of the FIRL learner on the case study's shapes: batch 32 graphs x 25
// nodes (5x5 lattice 200 m apart, jitter 12.5 m, edges within 300 m), hidden 256, 54 actions,
// buffer 1000, one new graph step observed before each update (as in training).
// Usage: bench_learner [--torch-threads N] [--iters N] [--no-cache] [--kernels SETTING] [--print-kernels]
// OpenBLAS reads OPENBLAS_NUM_THREADS at process start: set it in the environment
// (bench/run_learner_bench.sh runs every combination). Otherwise the learner's defaults apply as
// firl-learner applies them (learner.blas_*: 2 threads, thread timeout 4, kernels of --kernels,
// default auto); --print-kernels prints the OPENBLAS_CORETYPE that setting asks for ("own":
// OpenBLAS's choice; an OPENBLAS_CORETYPE in the environment wins).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "learner/blas.hpp"
#include "learner/dqn.hpp"

namespace {

firl::GraphStep lattice_step(std::mt19937_64& rng, uint32_t episode, uint32_t round, bool last) {
  std::uniform_real_distribution<double> jitter(-12.5, 12.5);
  std::uniform_real_distribution<float> f(-1, 1);
  firl::GraphStep s;
  s.episode = episode;
  s.round = round;
  s.last = last;
  s.num_nodes = 25;
  s.feature_dim = 3;
  double x[25], y[25];
  for (int i = 0; i < 25; ++i) {
    x[i] = 100 + 200 * (i % 5) + jitter(rng);
    y[i] = 100 + 200 * (i / 5) + jitter(rng);
    for (int c = 0; c < 3; ++c) s.features.push_back(f(rng));
    s.actions.push_back(static_cast<uint16_t>(rng() % 54));
    s.rewards.push_back(-std::abs(f(rng)));
  }
  for (uint16_t i = 0; i < 25; ++i)
    for (uint16_t j = 0; j < 25; ++j)
      if (i != j && std::hypot(x[i] - x[j], y[i] - y[j]) <= 300) {
        s.edge_src.push_back(j);
        s.edge_dst.push_back(i);
      }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1, iters = 400, batch = 0;
  bool cache = true, print_kernels = false;
  std::string kernels = "auto";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--torch-threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--iters") && i + 1 < argc) iters = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--batch") && i + 1 < argc) batch = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-cache")) cache = false;
    else if (!std::strcmp(argv[i], "--kernels") && i + 1 < argc) kernels = argv[++i];
    else if (!std::strcmp(argv[i], "--print-kernels")) print_kernels = true;
    else {
      std::fprintf(stderr,
                   "usage: %s [--torch-threads N] [--iters N] [--no-cache] [--kernels SETTING] [--print-kernels]\n",
                   argv[0]);
      return 2;
    }
  }
  if (print_kernels) {
    const char* env = std::getenv("OPENBLAS_CORETYPE");
    const std::string want = env != nullptr && *env != 0 ? env : firl::learner::wanted_blas_kernels(kernels);
    std::printf("%s\n", want.empty() ? "own" : want.c_str());
    return 0;
  }
  firl::config::Config cfg;  // case-study defaults: batch 32, buffer 1000, hidden 256, sync 200
  cfg.learner.blas_kernels = kernels;
  std::string exec_error;
  firl::learner::apply_blas_settings(cfg.learner, argv, &exec_error);
  if (!exec_error.empty()) std::fprintf(stderr, "bench_learner: warning: %s\n", exec_error.c_str());
  cfg.learner.threads = threads;
  if (batch > 0) cfg.learner.batch = static_cast<uint32_t>(batch);
  firl::learner::DqnTrainer trainer(cfg);
  trainer.set_target_cache(cache);
  // Fill the buffer: episodes of 200 rounds give 199 transitions each.
  std::mt19937_64 rng(1);
  uint32_t episode = 0, round = 0;
  auto feed = [&] {
    const bool last = round + 1 == 200;
    trainer.observe(lattice_step(rng, episode, round, last));
    if (last) {
      ++episode;
      round = 0;
    } else {
      ++round;
    }
  };
  while (trainer.buffer_size() < cfg.learner.buffer) feed();
  // Warm up, then time `iters` rounds of (observe, update).
  for (int i = 0; i < 20; ++i) {
    feed();
    trainer.update();
  }
  const auto t0 = std::chrono::steady_clock::now();
  double loss = 0;
  for (int i = 0; i < iters; ++i) {
    feed();
    loss = trainer.update().loss;
  }
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const char* blas = std::getenv("OPENBLAS_NUM_THREADS");
  std::printf("firl C++ dense%s: %.1f updates/s (%.2f ms), torch threads %d, OPENBLAS_NUM_THREADS %s (%s), loss %.4f\n",
              cache ? " + target cache" : "", iters / dt, 1e3 * dt / iters, threads, blas ? blas : "unset",
              firl::learner::blas_description().c_str(), loss);
  return 0;
}
