// firl-learner: centralised DQN training on the coordinator's graph steps; pushes weights to the
// agents, writes checkpoints, policy.safetensors and train_episodes.csv into --out.
#include <CLI/CLI.hpp>

#include <atomic>
#include <cstdio>

#include "config/config.hpp"
#include "launch/signals.hpp"
#include "learner/blas.hpp"
#include "learner/learner_node.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"firl-learner: DQN over graph transitions (libtorch), weights to the swarm"};
  std::string config_path, out = "runs/learner", method, init_policy, identity;
  bool resume = false;
  int64_t seed = -1, domain = -1;
  cli.add_option("--config", config_path, "YAML config (defaults: the case study)")->check(CLI::ExistingFile);
  cli.add_option("--out", out, "run folder")->capture_default_str();
  cli.add_option("--method", method, "override the config's method")->check(CLI::IsMember({"firl", "gnn", "mlp"}));
  cli.add_flag("--resume", resume, "continue from OUT/checkpoints/latest.ckpt if it exists");
  cli.add_option("--init-policy", init_policy, "start from this safetensors policy")->check(CLI::ExistingFile);
  cli.add_option("--seed", seed, "override the config's seed")->check(CLI::NonNegativeNumber);
  cli.add_option("--domain", domain, "DDS domain id (FIRL_DOMAIN overrides)")->check(CLI::Range(0, 232));
  cli.add_option("--identity", identity, "DDS-Security identity (default: learner)");
  CLI11_PARSE(cli, argc, argv);

  std::atomic<firl::learner::LearnerNode*> node_ptr{nullptr};
  firl::launch::on_termination([&] {
    if (auto* n = node_ptr.load()) n->stop();
  });
  try {
    firl::learner::LearnerOptions opt;
    opt.config = config_path.empty() ? firl::config::Config{} : firl::config::load_file(config_path);
    if (!method.empty()) opt.config.method = firl::config::parse_method(method);
    if (seed >= 0) opt.config.seed = static_cast<uint64_t>(seed);
    if (domain >= 0) opt.config.dds.domain = static_cast<uint32_t>(domain);
    if (!identity.empty()) opt.config.dds.security.identity = identity;
    // OpenBLAS read its settings before main(): set learner.blas_*'s and start again.
    std::string exec_error;
    firl::learner::apply_blas_settings(opt.config.learner, argv, &exec_error);
    if (!exec_error.empty()) std::fprintf(stderr, "firl-learner: warning: %s\n", exec_error.c_str());
    opt.out_dir = out;
    opt.resume = resume;
    opt.init_policy = init_policy;
    firl::learner::LearnerNode node(std::move(opt));
    node_ptr = &node;
    const int rc = node.run();
    node_ptr = nullptr;
    return rc;
  } catch (const firl::config::ConfigError& e) {
    std::fprintf(stderr, "firl-learner: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl-learner: error: %s\n", e.what());
    return 1;
  }
}
