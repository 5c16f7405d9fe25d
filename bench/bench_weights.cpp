// Weight-push latency: N firl-agent processes with a learned policy; this process publishes new
// weights (the default FIRL network, ~81 k floats) on the weights topic the way the learner does,
// and measures the time until every agent reports the new version in its status (an agent
// reports right after installing weights). Prints the median, min and max over the pushes.
// Usage: bench_weights [--agents N] [--pushes K] [--config FILE]   (FIRL_DOMAIN picks the domain)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <csignal>
#include <unistd.h>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "dds/endpoint.hpp"
#include "launch/process.hpp"
#include "policy/policy_weights.hpp"
#include "tests/integration/policy_fixture.hpp"  // random_weights

using namespace firl;
using Clock = std::chrono::steady_clock;

namespace {

int usage(const char* what) {
  std::fprintf(stderr, "bench_weights: %s\nusage: bench_weights [--agents N] [--pushes K] [--config FILE]\n", what);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  uint32_t agents = 25, pushes = 20;
  std::string config_file;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    char* end = nullptr;
    const unsigned long v = std::strtoul(argv[i + 1], &end, 10);
    if (a == "--config") {
      config_file = argv[++i];
    } else if ((a == "--agents" || a == "--pushes") && *end == '\0' && v > 0 && v <= 1000) {
      (a == "--agents" ? agents : pushes) = static_cast<uint32_t>(v);
      ++i;
    } else {
      return usage(("bad argument " + a + " " + argv[i + 1]).c_str());
    }
  }
  const auto bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path();
  const auto work = std::filesystem::temp_directory_path() / ("firl-bench-weights-" + std::to_string(::getpid()));
  std::filesystem::create_directories(work);
  // A swarm of `agents` on a lattice, learned policy; no coordinator: the agents only wait.
  const std::string cfg_path = config_file.empty() ? (work / "swarm.yaml").string() : config_file;
  if (config_file.empty()) {
    const uint32_t cols = std::min<uint32_t>(agents, 10), rows = (agents + cols - 1) / cols;
    std::ofstream(cfg_path) << "world: {lattice_rows: " << rows << ", lattice_cols: " << cols << "}\n"
                            << "agent: {policy: learned}\n";
  }
  const config::Config cfg = config::load_file(cfg_path);
  if (cfg.world.num_agents() < agents) return usage("the config's lattice has fewer agents than --agents");

  firl::dds::Participant participant(cfg.dds, "firl-bench-weights");
  firl::dds::Signal signal;
  firl::dds::Writer<WeightsMsg> weights(participant);
  firl::dds::Reader<Status> status(participant, &signal);

  std::vector<firl::launch::Child> children;
  for (uint32_t i = 0; i < agents; ++i)
    children.emplace_back(std::vector<std::string>{(bin_dir / "firl-agent").string(), "--config", cfg_path, "--id",
                                                   std::to_string(i)},
                          std::map<std::string, std::string>{}, (work / ("agent_" + std::to_string(i) + ".log")).string(),
                          "agent " + std::to_string(i));

  // Wait until every agent has sent a status (so its weights reader exists too).
  std::set<uint32_t> seen;
  const auto t0 = Clock::now();
  std::vector<Status> batch;
  while (seen.size() < agents && Clock::now() - t0 < std::chrono::seconds(120)) {
    signal.wait_for(std::chrono::milliseconds(100));
    batch.clear();
    status.take(batch);
    for (const auto& s : batch)
      if (s.role == Role::kAgent && s.id < agents) seen.insert(s.id);
  }
  if (seen.size() < agents) {
    std::fprintf(stderr, "bench_weights: only %zu of %u agents reported within 120 s (logs in %s)\n", seen.size(),
                 agents, work.c_str());
    return 1;
  }
  const double discovery = std::chrono::duration<double>(Clock::now() - t0).count();
  while (weights.matched() < static_cast<int>(agents) && Clock::now() - t0 < std::chrono::seconds(180))
    signal.wait_for(std::chrono::milliseconds(50));

  std::vector<double> ms;
  size_t floats = 0;
  for (uint32_t k = 0; k < pushes; ++k) {
    const uint32_t version = 100 + k;
    const WeightsMsg msg = policy::to_message(firl::testing::random_weights(version, k, 0.3f));
    floats = 0;
    for (const auto& t : msg.tensors) floats += t.data.size();
    std::set<uint32_t> have;
    const auto start = Clock::now();
    weights.write(msg);
    while (have.size() < agents && Clock::now() - start < std::chrono::seconds(30)) {
      signal.wait_for(std::chrono::milliseconds(20));
      batch.clear();
      status.take(batch);
      for (const auto& s : batch)
        if (s.role == Role::kAgent && s.id < agents && s.policy_version >= version) have.insert(s.id);
    }
    if (have.size() < agents) {
      std::fprintf(stderr, "bench_weights: push %u reached %zu of %u agents within 30 s\n", version, have.size(), agents);
      return 1;
    }
    ms.push_back(1e3 * std::chrono::duration<double>(Clock::now() - start).count());
  }
  for (auto& c : children) c.signal(SIGTERM);
  for (auto& c : children) c.wait(std::chrono::seconds(10));
  std::sort(ms.begin(), ms.end());
  std::printf("weight push to all %u agents (%zu floats, %u pushes, discovery %.2f s): median %.1f ms, min %.1f, max %.1f\n",
              agents, floats, pushes, discovery, ms[ms.size() / 2], ms.front(), ms.back());
  std::filesystem::remove_all(work);
  return 0;
}
