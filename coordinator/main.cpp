// firl-coordinator: the world. Runs episodes of synchronous rounds with firl-agent processes over
// DDS (or the agents' code in-process with --inproc), publishes graph steps for the learner, and
// writes steps.csv and episodes.csv into --out.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>

#include "config/config.hpp"
#include "coordinator/coordinator_app.hpp"
#include "launch/signals.hpp"

namespace {

constexpr std::chrono::seconds kTeardownLimit{10};

// Exits with `code` if the process is still running `limit` from now (its DDS teardown hung).
void leave_if_teardown_outlasts(std::chrono::seconds limit, int code) {
  std::thread([limit, code] {
    std::this_thread::sleep_for(limit);
    std::fprintf(stderr, "firl-coordinator: the DDS teardown took more than %lld s; leaving without it\n",
                 static_cast<long long>(limit.count()));
    std::fflush(nullptr);
    std::_Exit(code);
  }).detach();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"firl-coordinator: simulates the world, runs episodes, measures coverage"};
  std::string config_path, mode = "train", out, policy_file;
  std::vector<std::string> scenarios;
  bool inproc = false, no_learner = false, quiet = false;
  int64_t episodes = -1, seed = -1, first_episode = 0, domain = -1;
  std::string agent_policy, identity;
  cli.add_option("--config", config_path, "YAML config (defaults: the case study)")->check(CLI::ExistingFile);
  cli.add_option("--scenario", scenarios, "YAML files overlaid on the config, in order")->check(CLI::ExistingFile);
  cli.add_option("--mode", mode, "train: epsilon schedule and graph steps for the learner; eval: greedy")
      ->check(CLI::IsMember({"train", "eval"}));
  cli.add_flag("--inproc", inproc, "host the agents' code in this process instead of firl-agent processes");
  cli.add_flag("--no-learner", no_learner, "train mode without waiting for a learner");
  auto* out_opt = cli.add_option("--out", out, "run folder for steps.csv and episodes.csv");
  cli.add_option("--policy", policy_file, "eval: safetensors policy given to the agents")->check(CLI::ExistingFile);
  cli.add_option("--agent-policy", agent_policy, "override agent.policy (learned|field-following|random)")
      ->check(CLI::IsMember({"learned", "field-following", "random"}));
  cli.add_option("--episodes", episodes, "episodes (runs) to play")->check(CLI::PositiveNumber);
  cli.add_option("--first-episode", first_episode, "index of the first episode (seeds the placement)")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--seed", seed, "override the config's seed")->check(CLI::NonNegativeNumber);
  cli.add_option("--domain", domain, "DDS domain id (FIRL_DOMAIN overrides)")->check(CLI::Range(0, 232));
  cli.add_flag("--quiet", quiet, "no per-episode lines");
  bool trace = false, resume = false;
  cli.add_flag("--trace", trace, "write OUT/trace.csv: every agent's position, field, action and reward per round");
  cli.add_flag("--resume", resume,
               "continue the run in --out (after a crash): play only the episodes its episodes.csv does not hold; "
               "rows of an unfinished episode leave steps.csv and trace.csv")
      ->needs(out_opt);
  bool wait_recorder = false;
  cli.add_flag("--wait-recorder", wait_recorder,
               "with agent processes: start round 0 only once a recorder (firl record --config) has matched "
               "every agent's writers, so the recording holds the whole run");
  cli.add_option("--identity", identity, "DDS-Security identity (default: coordinator)");
  CLI11_PARSE(cli, argc, argv);

  firl::coordinator::CoordinatorApp* app_ptr = nullptr;
  // Outlives the catch blocks: its DDS teardown comes after the error is printed. After a
  // discovery timeout with 200 agent processes on 2 cores, deleting the readers waited on Fast
  // DDS's event thread (busy with their discovery) for more than 10 minutes.
  std::unique_ptr<firl::coordinator::CoordinatorApp> app;
  std::atomic<bool> stop_requested{false};
  firl::launch::on_termination([&] {
    stop_requested = true;
    if (app_ptr) app_ptr->stop();
  });
  int rc = 1;
  try {
    firl::coordinator::Options opt;
    opt.config_path = config_path;
    opt.config = config_path.empty() ? firl::config::Config{} : firl::config::load_file(config_path);
    for (const auto& s : scenarios) firl::config::overlay_file(opt.config, s);
    if (episodes > 0) opt.config.episode.episodes = static_cast<uint32_t>(episodes);
    if (seed >= 0) opt.config.seed = static_cast<uint64_t>(seed);
    if (domain >= 0) opt.config.dds.domain = static_cast<uint32_t>(domain);
    if (!identity.empty()) opt.config.dds.security.identity = identity;
    if (inproc) opt.config.coordinator.inproc = true;
    if (!agent_policy.empty())
      opt.config.agent.policy = agent_policy == "learned" ? firl::config::PolicyKind::kLearned
                                : agent_policy == "random" ? firl::config::PolicyKind::kRandom
                                                           : firl::config::PolicyKind::kFieldFollowing;
    opt.train = mode == "train";
    opt.expect_learner = opt.train && !no_learner;
    opt.policy_file = policy_file;
    opt.out_dir = out;
    opt.first_episode = static_cast<uint32_t>(first_episode);
    opt.quiet = quiet;
    opt.trace = trace;
    opt.resume = resume;
    opt.wait_recorder = wait_recorder;
    if (!opt.train && opt.config.agent.policy == firl::config::PolicyKind::kLearned && policy_file.empty())
      throw std::runtime_error("--mode eval with agent.policy learned needs --policy FILE "
                               "(or --agent-policy field-following)");
    app = std::make_unique<firl::coordinator::CoordinatorApp>(std::move(opt));
    app_ptr = app.get();
    if (stop_requested) app->stop();
    rc = app->run();
    app_ptr = nullptr;
    return rc;
  } catch (const firl::config::ConfigError& e) {
    app_ptr = nullptr;
    std::fprintf(stderr, "firl-coordinator: %s\n", e.what());
    rc = 2;
  } catch (const std::exception& e) {
    app_ptr = nullptr;
    std::fprintf(stderr, "firl-coordinator: error: %s\n", e.what());
    rc = 1;
  }
  std::fflush(nullptr);
  leave_if_teardown_outlasts(kTeardownLimit, rc);
  return rc;  // app's teardown runs here
}
