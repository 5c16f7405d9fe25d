// firl-agent: one agent of the swarm, one process. Joins the DDS domain, gets its id (from the
// command line or, with --id auto, from the coordinator) and the newest weights, and runs rounds.
#include <CLI/CLI.hpp>

#include <atomic>
#include <cstdio>
#include <cstdlib>

#include "agent/agent_node.hpp"
#include "config/config.hpp"
#include "launch/signals.hpp"

int main(int argc, char** argv) {
  CLI::App cli{"firl-agent: one FIRL agent (field program + GNN policy) over DDS"};
  std::string config_path, id_text = "auto", mode = "sync", policy_file, agent_policy;
  std::string identity;
  int64_t domain = -1;
  cli.add_option("--config", config_path, "YAML config (defaults: the case study)")->check(CLI::ExistingFile);
  cli.add_option("--id", id_text, "agent id (0..N-1), or 'auto' to get a free one from the coordinator")
      ->capture_default_str();
  cli.add_option("--mode", mode, "sync: rounds driven by the coordinator; async: own clock, latest data")
      ->check(CLI::IsMember({"sync", "async"}))
      ->capture_default_str();
  cli.add_option("--policy", policy_file, "safetensors policy to start with")->check(CLI::ExistingFile);
  cli.add_option("--agent-policy", agent_policy, "override agent.policy (learned|field-following|random)")
      ->check(CLI::IsMember({"learned", "field-following", "random"}));
  cli.add_option("--domain", domain, "DDS domain id (FIRL_DOMAIN overrides)")->check(CLI::Range(0, 232));
  cli.add_option("--identity", identity, "DDS-Security identity (default: agent-<id>, or agent with --id auto)");
  CLI11_PARSE(cli, argc, argv);

  firl::agent::AgentNode* node_ptr = nullptr;
  std::atomic<bool> stop_requested{false};
  firl::launch::on_termination([&] {
    stop_requested = true;
    if (node_ptr) node_ptr->stop();
  });
  try {
    firl::agent::NodeOptions opt;
    opt.config = config_path.empty() ? firl::config::Config{} : firl::config::load_file(config_path);
    if (domain >= 0) opt.config.dds.domain = static_cast<uint32_t>(domain);
    if (!identity.empty()) opt.config.dds.security.identity = identity;
    if (!agent_policy.empty())
      opt.config.agent.policy = agent_policy == "learned" ? firl::config::PolicyKind::kLearned
                                : agent_policy == "random" ? firl::config::PolicyKind::kRandom
                                                           : firl::config::PolicyKind::kFieldFollowing;
    if (id_text != "auto") {
      char* end = nullptr;
      long v = std::strtol(id_text.c_str(), &end, 10);
      if (*end != '\0' || v < 0 || v >= static_cast<long>(opt.config.world.num_agents())) {
        std::fprintf(stderr, "firl-agent: --id: expected 'auto' or an integer in [0, %u), got '%s'\n",
                     opt.config.world.num_agents(), id_text.c_str());
        return 2;
      }
      opt.id = v;
    }
    opt.asynchronous = mode == "async";
    opt.policy_file = policy_file;
    firl::agent::AgentNode node(std::move(opt));
    node_ptr = &node;
    if (stop_requested) node.stop();
    const int rc = node.run();
    node_ptr = nullptr;
    // On the coordinator's shutdown the whole swarm leaves at once, and Fast DDS 2.9.1 can abort a
    // process that tears its participant down then (PDP.cpp:1140, `GUID_t::unknown() !=
    // remote_participant->m_guid`: a lease check meeting a participant being removed; 4 of 100
    // agents at N = 100, bench/HISTORY.md). The agent's work is done and its last messages
    // acknowledged (run() waited for that): it leaves without the teardown, and the others drop
    // it when its lease (10 s) expires. Not over the shared-memory transport (local-shm): its
    // port segments would stay behind. Its data-sharing segments it unlinks itself.
    if (node.may_skip_teardown()) {
      node.remove_data_sharing_files();
      std::fflush(nullptr);
      std::_Exit(rc);
    }
    return rc;
  } catch (const firl::config::ConfigError& e) {
    std::fprintf(stderr, "firl-agent: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl-agent: error: %s\n", e.what());
    return 1;
  }
}
