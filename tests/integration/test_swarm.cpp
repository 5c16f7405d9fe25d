// The swarm as real processes: firl-coordinator with N firl-agent processes over DDS, on domains
// 101..104 of their own.
//   (a) 25 field-following agents, one 25-round episode: steps.csv row by row identical to the
//       same episode with the agents' code in-process (--inproc), nothing held.
//   (b) 9 agents with a learned policy from a file (random weights, version 7): both ways identical
//       again, and every decision made with version 7.
//   (c) an agent SIGKILLed mid-episode: the episode completes, the missing decisions are counted
//       in steps.csv (held), the coordinator exits 0.
//   (d) an agent never started: the coordinator gives up after discovery_timeout_s, naming it.
//   (e) export scope: with exports scoped by the radio (domain 105) each agent hears only the
//       agents within comm range + margin, the run equals the in-process one and the unscoped
//       run (domain 106), where every agent hears all 16.
//   (f) more agents than a perception over DDS can name (1 056): the coordinator refuses at start
//       (domain 107), naming the limit.
//   (g) dds.scope_by topic (auto with the discovery-server profile: firl launch and its server,
//       domain 108): the run equals the in-process one again, each agent hears only its radio's
//       exports, and discovers only the participants it shares a topic with (the server relays
//       nothing else): a corner agent knows a handful, where with partitions (e) every agent knows
//       the 15 other agents and the coordinator.
#include <gtest/gtest.h>

#include <signal.h>

#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <vector>

#include "harness.hpp"
#include "policy_fixture.hpp"
#include "policy/policy_weights.hpp"

using namespace firl;
using namespace firl::testing;
using namespace std::chrono_literals;

namespace {



// Agents 0..n-1 (except `skip`), each with its own log.
std::vector<launch::Child> start_agents(uint32_t n, const std::string& cfg, const Env& env, const std::string& dir,
                                        const std::vector<std::string>& extra = {}, int64_t skip = -1) {
  std::vector<launch::Child> agents;
  for (uint32_t i = 0; i < n; ++i) {
    if (static_cast<int64_t>(i) == skip) continue;
    std::vector<std::string> argv = {bin("firl-agent"), "--config", cfg, "--id", std::to_string(i)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    agents.emplace_back(argv, env, dir + "/agent_" + std::to_string(i) + ".log", "agent " + std::to_string(i));
  }
  return agents;
}

// Every agent ended by itself (the coordinator's shutdown) with exit code 0.
void expect_agents_exit_cleanly(std::vector<launch::Child>& agents, const std::string& dir) {
  for (auto& a : agents) {
    const bool ended = a.wait(20s);
    EXPECT_TRUE(ended) << a.name() << " still running after the coordinator's shutdown";
    if (!ended) a.signal(SIGKILL);
    EXPECT_EQ(a.status(), 0) << a.name() << ": " << slurp(dir + "/agent_" + a.name().substr(6) + ".log");
  }
}

// steps.csv of both runs: same rows, field by field, none held.
void expect_same_steps(const std::string& a_path, const std::string& b_path, size_t rounds) {
  const Rows a = read_csv(a_path), b = read_csv(b_path);
  ASSERT_EQ(a.size(), rounds + 1) << a_path;
  ASSERT_EQ(b.size(), rounds + 1) << b_path;
  EXPECT_EQ(a[0], b[0]);
  const size_t held = column(a, "held");
  for (size_t r = 1; r < a.size(); ++r) {
    EXPECT_EQ(a[r], b[r]) << "steps.csv row " << r << " differs:\n  inproc:    "
                          << ::testing::PrintToString(a[r]) << "\n  processes: " << ::testing::PrintToString(b[r]);
    EXPECT_EQ(b[r].at(held), "0") << "row " << r;
  }
}

// The "exports heard X per round" figure of every agent log in `dir`.
std::vector<double> exports_heard(const std::string& dir, uint32_t n) {
  std::vector<double> out;
  for (uint32_t i = 0; i < n; ++i) {
    const std::string log = slurp(dir + "/agent_" + std::to_string(i) + ".log");
    const size_t at = log.find("exports heard ");
    EXPECT_NE(at, std::string::npos) << "agent " << i << " log has no exports figure:\n" << log;
    if (at != std::string::npos) out.push_back(std::stod(log.substr(at + 14)));
  }
  return out;
}

// The "N participants known" figure of every agent log in `dir` (at its exit).
std::vector<int> participants_known(const std::string& dir, uint32_t n) {
  std::vector<int> out;
  const std::regex known("([0-9]+) participants known\\s*$");
  for (uint32_t i = 0; i < n; ++i) {
    const std::string log = slurp(dir + "/agent_" + std::to_string(i) + ".log");
    std::smatch m;
    const bool found = std::regex_search(log, m, known);
    EXPECT_TRUE(found) << "agent " << i << " log ends without its participants figure:\n" << log;
    out.push_back(found ? std::stoi(m[1]) : -1);
  }
  return out;
}

// One multi-process run of `cfg` with `scope` into dir/<scope>; returns the per-agent figures.
std::vector<double> run_scoped(const std::string& cfg, const std::string& scope, const std::string& domain,
                               const std::string& dir, uint32_t n) {
  const Env env = {{"FIRL_DOMAIN", domain}};
  const std::string sub = dir + "/" + scope;
  std::filesystem::create_directories(sub);
  const std::string scoped_cfg = dir + "/" + scope + ".yaml";
  std::ofstream(scoped_cfg) << slurp(cfg) << "dds:\n  export_scope: " << scope << "\n";
  auto agents = start_agents(n, scoped_cfg, env, sub);
  launch::Child coordinator({bin("firl-coordinator"), "--config", scoped_cfg, "--mode", "eval", "--out", sub}, env,
                            sub + "/coordinator.log");
  EXPECT_TRUE(coordinator.wait(120s)) << slurp(sub + "/coordinator.log");
  EXPECT_EQ(coordinator.status(), 0) << slurp(sub + "/coordinator.log");
  expect_agents_exit_cleanly(agents, sub);
  return exports_heard(sub, n);
}

}  // namespace

TEST(Swarm, TwentyFiveProcessesEqualInProcess) {
  const std::string dir = run_dir("swarm_equivalence");
  const Env env = {{"FIRL_DOMAIN", "101"}};
  const std::string cfg = config("swarm25.yaml");
  const std::vector<std::string> common = {"--config", cfg, "--mode", "eval", "--agent-policy", "field-following"};

  std::vector<std::string> argv = {bin("firl-coordinator")};
  argv.insert(argv.end(), common.begin(), common.end());
  std::vector<std::string> inproc_argv = argv;
  inproc_argv.insert(inproc_argv.end(), {"--inproc", "--out", dir + "/inproc"});
  launch::Child inproc(inproc_argv, env, dir + "/coordinator_inproc.log");
  ASSERT_TRUE(inproc.wait(60s)) << slurp(dir + "/coordinator_inproc.log");
  ASSERT_EQ(inproc.status(), 0) << slurp(dir + "/coordinator_inproc.log");

  auto agents = start_agents(25, cfg, env, dir, {"--agent-policy", "field-following"});
  argv.insert(argv.end(), {"--out", dir + "/processes"});
  launch::Child coordinator(argv, env, dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(120s)) << slurp(dir + "/coordinator.log");
  ASSERT_EQ(coordinator.status(), 0) << slurp(dir + "/coordinator.log");
  expect_agents_exit_cleanly(agents, dir);

  expect_same_steps(dir + "/inproc/steps.csv", dir + "/processes/steps.csv", 25);
  // A trajectory that goes somewhere: field-following brings agents onto the phenomenon.
  const Rows rows = read_csv(dir + "/processes/steps.csv");
  ASSERT_EQ(rows.size(), 26u);
  const size_t cov = column(rows, "coverage");
  EXPECT_GT(std::stod(rows.back()[cov]), std::stod(rows[1][cov]) + 0.05);
  std::printf("coverage round 0 %s -> round 24 %s\n", rows[1][cov].c_str(), rows.back()[cov].c_str());
}

TEST(Swarm, LearnedPolicyFileSameBothWays) {
  const std::string dir = run_dir("swarm_learned");
  const Env env = {{"FIRL_DOMAIN", "102"}};
  const std::string cfg = config("swarm9.yaml");
  const std::string policy_file = dir + "/random.safetensors";
  write_random_policy(policy_file, 7, 2024);
  ASSERT_EQ(policy::load_safetensors(policy_file).version, 7u);

  const std::vector<std::string> argv = {bin("firl-coordinator"), "--config", cfg, "--mode", "eval",
                                         "--policy", policy_file};
  std::vector<std::string> inproc_argv = argv;
  inproc_argv.insert(inproc_argv.end(), {"--inproc", "--out", dir + "/inproc"});
  launch::Child inproc(inproc_argv, env, dir + "/coordinator_inproc.log");
  ASSERT_TRUE(inproc.wait(60s)) << slurp(dir + "/coordinator_inproc.log");
  ASSERT_EQ(inproc.status(), 0) << slurp(dir + "/coordinator_inproc.log");

  // The agents get the policy over DDS, from the coordinator.
  auto agents = start_agents(9, cfg, env, dir);
  std::vector<std::string> procs_argv = argv;
  procs_argv.insert(procs_argv.end(), {"--out", dir + "/processes"});
  launch::Child coordinator(procs_argv, env, dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(90s)) << slurp(dir + "/coordinator.log");
  ASSERT_EQ(coordinator.status(), 0) << slurp(dir + "/coordinator.log");
  expect_agents_exit_cleanly(agents, dir);

  expect_same_steps(dir + "/inproc/steps.csv", dir + "/processes/steps.csv", 25);
  for (const char* run : {"/inproc/steps.csv", "/processes/steps.csv"}) {
    const Rows rows = read_csv(dir + run);
    const size_t v = column(rows, "policy_version");
    for (size_t r = 1; r < rows.size(); ++r) EXPECT_EQ(rows[r].at(v), "7") << run << " row " << r;
  }
  for (uint32_t i = 0; i < 9; ++i)
    EXPECT_NE(slurp(dir + "/agent_" + std::to_string(i) + ".log").find("policy version 7 from the weights topic"),
              std::string::npos)
        << "agent " << i;
}

TEST(Swarm, AgentKilledMidEpisodeIsHeld) {
  const std::string dir = run_dir("swarm_kill");
  const Env env = {{"FIRL_DOMAIN", "103"}};
  const std::string cfg = config("swarm9_kill.yaml");
  const uint32_t victim = 4, rounds = 300, kill_after = 5;

  auto agents = start_agents(9, cfg, env, dir);
  launch::Child watch({tests_bin("dds_inject"), "wait-round", std::to_string(kill_after), "60", "9"}, env,
                      dir + "/watch.log");
  ASSERT_TRUE(eventually([&] { return slurp(dir + "/watch.log").find("matched 9") != std::string::npos; }, 30s))
      << slurp(dir + "/watch.log");
  launch::Child coordinator({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--out", dir + "/out"}, env,
                            dir + "/coordinator.log");
  ASSERT_TRUE(watch.wait(70s));
  ASSERT_EQ(watch.status(), 0) << slurp(dir + "/watch.log") << slurp(dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.running()) << "the episode ended before the kill: " << slurp(dir + "/coordinator.log");
  agents[victim].signal(SIGKILL);
  ASSERT_TRUE(agents[victim].wait(5s));
  EXPECT_EQ(agents[victim].status(), 128 + SIGKILL);

  ASSERT_TRUE(coordinator.wait(90s)) << slurp(dir + "/coordinator.log");
  EXPECT_EQ(coordinator.status(), 0) << slurp(dir + "/coordinator.log");
  const std::string log = slurp(dir + "/coordinator.log");
  EXPECT_NE(log.find("episode 1/1"), std::string::npos) << log;

  const Rows rows = read_csv(dir + "/out/steps.csv");
  ASSERT_EQ(rows.size(), rounds + 1u) << slurp(dir + "/out/steps.csv");
  const size_t held = column(rows, "held"), round = column(rows, "round");
  uint64_t total = 0, held_before = 0;
  for (size_t r = 1; r < rows.size(); ++r) {
    const int h = std::stoi(rows[r].at(held));
    total += h;
    // Before the kill (after round `kill_after` was decided) everyone answered, but for the odd
    // decision that missed the short deadlines on a loaded machine.
    if (std::stoul(rows[r].at(round)) < kill_after) held_before += static_cast<uint64_t>(h);
  }
  EXPECT_LE(held_before, std::max<uint64_t>(3, kill_after / 10)) << "decisions held before the kill";
  // From the kill on, the dead agent holds every round (and only it, normally).
  for (size_t r = rows.size() - 10; r < rows.size(); ++r) EXPECT_GE(std::stoi(rows[r].at(held)), 1) << "row " << r;
  EXPECT_GT(total, 0u);
  const Rows eps = read_csv(dir + "/out/episodes.csv");
  ASSERT_EQ(eps.size(), 2u);
  EXPECT_EQ(std::stoul(eps[1].at(column(eps, "held"))), total);
  std::printf("held decisions after killing agent %u: %llu over %u rounds\n", victim,
              static_cast<unsigned long long>(total), rounds);

  agents.erase(agents.begin() + victim);
  expect_agents_exit_cleanly(agents, dir);
}

TEST(Swarm, MissingAgentIsNamed) {
  const std::string dir = run_dir("swarm_missing");
  const Env env = {{"FIRL_DOMAIN", "104"}};
  const std::string cfg = config("swarm4_missing.yaml");
  auto agents = start_agents(4, cfg, env, dir, {}, /*skip=*/2);
  launch::Child coordinator({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--out", dir + "/out"}, env,
                            dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(30s)) << slurp(dir + "/coordinator.log");
  EXPECT_NE(coordinator.status(), 0);
  const std::string log = slurp(dir + "/coordinator.log");
  EXPECT_NE(log.find("agents did not appear within"), std::string::npos) << log;
  EXPECT_NE(log.find("1 of 4 missing: 2"), std::string::npos) << log;
  // Progress while it waited (every timeout / 2 = 2 s here), counting agents, never the missing one.
  EXPECT_TRUE(std::regex_search(log, std::regex("after 2 s: [0-3] of 4 agents report status, [0-3] of them linked")))
      << log;
  // No round was played.
  EXPECT_EQ(read_csv(dir + "/out/steps.csv").size(), 1u);
  // The agents that did start are still waiting; they stop cleanly on SIGTERM.
  for (auto& a : agents) {
    EXPECT_TRUE(a.running()) << a.name();
    EXPECT_EQ(a.stop(5s), 0) << a.name();
  }
}

// A coordinator counts an agent linked only when its heartbeat names this coordinator's
// participant (protocol links_to): a bare "linked" (what agents said before, and still true of one
// matched with a killed coordinator) does not start round 0. dds_inject plays agent 0 of a
// one-agent swarm, its endpoints matched and its heartbeat saying "linked": the coordinator times
// out naming it, and plays no round.
TEST(Swarm, CoordinatorWaitsForAgentsNamingIt) {
  const std::string dir = run_dir("swarm_bare_link");
  const Env env = {{"FIRL_DOMAIN", "138"}};
  const std::string cfg = dir + "/one.yaml";
  std::ofstream(cfg) << "world: {lattice_rows: 1, lattice_cols: 1}\nepisode: {rounds: 5, episodes: 1}\n"
                        "agent: {policy: random}\ncoordinator: {discovery_timeout_s: 6}\n";
  launch::Child fake({tests_bin("dds_inject"), "heartbeat", "0", "linked", "20"}, env, dir + "/inject.log");
  launch::Child coordinator({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--out", dir + "/out"}, env,
                            dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(30s)) << slurp(dir + "/coordinator.log");
  EXPECT_NE(coordinator.status(), 0);
  const std::string log = slurp(dir + "/coordinator.log");
  EXPECT_NE(log.find("all report status, but agents 0 have not matched this coordinator's endpoints (agents 0 say "
                     "only \"linked\""),
            std::string::npos)
      << log;
  EXPECT_EQ(read_csv(dir + "/out/steps.csv").size(), 1u);  // the header: no round played
  fake.signal(SIGTERM);
  EXPECT_TRUE(fake.wait(10s));
}

TEST(Swarm, TooManyAgentProcessesAreRefusedAtStart) {
  const std::string dir = run_dir("swarm_too_many");
  const Env env = {{"FIRL_DOMAIN", "107"}};
  launch::Child coordinator({bin("firl-coordinator"), "--config", config("swarm_too_many.yaml"), "--mode", "eval",
                             "--out", dir + "/out"},
                            env, dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(30s)) << slurp(dir + "/coordinator.log");
  EXPECT_NE(coordinator.status(), 0);
  const std::string log = slurp(dir + "/coordinator.log");
  EXPECT_NE(log.find("world: 1056 agents; agent processes take at most 1025"), std::string::npos) << log;
  EXPECT_EQ(log.find("waiting for"), std::string::npos) << log;
}

TEST(Swarm, ScopedExportsReachOnlyTheRadio) {
  const std::string dir = run_dir("swarm_scope");
  const std::string cfg = config("swarm16_scope.yaml");
  launch::Child inproc({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--inproc", "--out", dir + "/inproc"},
                       {{"FIRL_DOMAIN", "105"}}, dir + "/coordinator_inproc.log");
  ASSERT_TRUE(inproc.wait(60s)) << slurp(dir + "/coordinator_inproc.log");
  ASSERT_EQ(inproc.status(), 0);

  const std::vector<double> radio = run_scoped(cfg, "radio", "105", dir, 16);
  const std::vector<double> all = run_scoped(cfg, "all", "106", dir, 16);
  // Partitions scope data, not discovery: every agent knows the whole swarm and the coordinator.
  for (int known : participants_known(dir + "/radio", 16)) EXPECT_GE(known, 16);
  ASSERT_EQ(radio.size(), 16u);
  ASSERT_EQ(all.size(), 16u);
  // Scoped: at most the 8 lattice neighbours (random walks of <= 400 m over 40 rounds can bring
  // a ninth within reach now and then); corners reach 3. Unscoped: all 15 others and itself.
  double radio_sum = 0, all_sum = 0;
  for (uint32_t i = 0; i < 16; ++i) {
    EXPECT_LE(radio[i], 9.0) << "agent " << i << " heard too many exports with the radio scope";
    EXPECT_GE(all[i], 15.0) << "agent " << i;
    radio_sum += radio[i];
    all_sum += all[i];
  }
  EXPECT_LT(radio_sum, 0.6 * all_sum);
  std::printf("exports heard per agent per round: radio scope %.2f, all %.2f (16 agents, 40 rounds)\n",
              radio_sum / 16, all_sum / 16);
  // Scoping loses nothing: the same trajectory in-process, scoped and unscoped.
  expect_same_steps(dir + "/inproc/steps.csv", dir + "/radio/steps.csv", 40);
  expect_same_steps(dir + "/inproc/steps.csv", dir + "/all/steps.csv", 40);
}

// A reader of a neighbour's exports deleted when the neighbour leaves the scope and made again
// when it comes back, through the discovery server (dds.export_slack 0: the scope narrows at every
// change, so readers come and go all along the random walks), hears that neighbour. With Fast
// DDS's entity ids, the default, it passed 8 of 8 runs; with shared reader ids
// (FIRL_SHARED_READER_IDS=1) a writer lost a remade reader for good in 2 of 9 (it sent it nothing,
// and the agent waited out the export deadline every round until the run's end), which is why they
// are off (dds/reader_entity.hpp, session 27).
TEST(Swarm, ReadersMadeAgainThroughAServerHearTheirWriters) {
  const std::string dir = run_dir("swarm_rescope");
  const std::string cfg = dir + "/rescope.yaml";
  std::ofstream(cfg) << "seed: 11\n"
                        "world: {lattice_rows: 4, lattice_cols: 4, lattice_spacing: 250}\n"
                        "episode: {rounds: 300, episodes: 1}\n"
                        "agent: {policy: random, export_deadline_ms: 2000}\n"
                        "coordinator: {decision_deadline_ms: 10000, discovery_timeout_s: 40}\n"
                        "dds: {profile: discovery-server, server: \"127.0.0.1:12163\", interfaces: [127.0.0.1], "
                        "export_slack: 0}\n"
                        "launch: {mode: eval, agents: processes, discovery_server: true, max_restarts: 0, out: "
                     << dir << "/run}\n";
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "163"}}, dir + "/firl.log");
  const std::string logs = dir + "/run/logs";
  // Rounds that went on without an export they waited for ("waited 2.000061 s for exports, 1
  // missing (9 (latest none, in scope))"); a slow round that got them all says "0 missing".
  auto missed = [&](uint32_t i) {
    std::istringstream in(slurp(logs + "/agent_" + std::to_string(i) + ".log"));
    std::string line, out;
    while (std::getline(in, line))
      if (line.find("s for exports, ") != std::string::npos && line.find(" 0 missing (") == std::string::npos)
        out += line + "\n";
    return out;
  };
  // 6 s when it passes; a lost reader costs 2 s a round to the end (the launch is stopped here).
  const bool ended = firl.wait(150s);
  if (!ended)
    for (uint32_t i = 0; i < 16; ++i) ADD_FAILURE() << "agent " << i << ":\n" << missed(i);
  ASSERT_TRUE(ended) << "the swarm had not finished 300 rounds after 150 s:\n" << slurp(dir + "/firl.log");
  ASSERT_EQ(firl.status(), 0) << slurp(dir + "/firl.log");
  uint64_t changes = 0;
  for (uint32_t i = 0; i < 16; ++i) {
    const std::string log = slurp(logs + "/agent_" + std::to_string(i) + ".log");
    EXPECT_EQ(missed(i), "") << "agent " << i << " went on without a neighbour's export:\n" << log;
    const auto at = log.find(" changes, ");
    if (at != std::string::npos) changes += std::stoull(log.substr(log.rfind(", ", at - 1) + 2));
  }
  std::printf("scope changes in all: %llu\n", static_cast<unsigned long long>(changes));
  EXPECT_GE(changes, 16u) << "the walks did not move the scopes: the test tests nothing";
}

TEST(Swarm, TopicScopedDiscoveryThroughAServer) {
  const std::string dir = run_dir("swarm_scope_topic");
  const std::string base = config("swarm16_scope.yaml");
  launch::Child inproc({bin("firl-coordinator"), "--config", base, "--mode", "eval", "--inproc", "--out", dir + "/inproc"},
                       {{"FIRL_DOMAIN", "108"}}, dir + "/coordinator_inproc.log");
  ASSERT_TRUE(inproc.wait(60s)) << slurp(dir + "/coordinator_inproc.log");
  ASSERT_EQ(inproc.status(), 0);

  const std::string cfg = dir + "/topic.yaml";
  // export_lead_ms 0: the reach stays comm_range + margin. With the lead a fast run (a few ms a
  // round) widens it by up to another comm_range (config::export_reach), two lattice cells over,
  // and the bounds below failed on a quick machine (16 participants known, 9.18 exports heard).
  std::ofstream(cfg) << slurp(base)
                     << "dds: {profile: discovery-server, server: \"127.0.0.1:12108\", interfaces: [127.0.0.1], "
                        "export_lead_ms: 0}\n"
                        "launch: {mode: eval, agents: processes, discovery_server: true, max_restarts: 0, out: "
                     << dir << "/run}\n";
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "108"}}, dir + "/firl.log");
  ASSERT_TRUE(firl.wait(180s)) << slurp(dir + "/firl.log");
  ASSERT_EQ(firl.status(), 0) << slurp(dir + "/firl.log");
  const std::string logs = dir + "/run/logs";
  EXPECT_NE(slurp(logs + "/agent_5.log").find("(scope radio by topic,"), std::string::npos) << slurp(logs + "/agent_5.log");
  const std::vector<double> heard = exports_heard(logs, 16);
  for (size_t i = 0; i < heard.size(); ++i) EXPECT_LE(heard[i], 9.0) << "agent " << i;
  // Exports go only to the agents that may use them (dds.filter_exports), not to every reader in
  // scope: 3.42 a round per agent, against 5.25 before the filter (session 21).
  double mean_heard = 0;
  for (double h : heard) mean_heard += h / static_cast<double>(heard.size());
  EXPECT_LE(mean_heard, 4.7) << "exports reach readers they do not name";
  std::printf("exports heard per agent and round (topic scope, filtered by recipient): %.2f\n", mean_heard);
  // A healthy swarm has no silent reader to make again, nor a participant (agent_node.cpp).
  for (uint32_t i = 0; i < 16; ++i) {
    const std::string log = slurp(logs + "/agent_" + std::to_string(i) + ".log");
    EXPECT_EQ(count_lines_with(log, "it had heard nothing for"), 0u) << log;
    EXPECT_EQ(count_lines_with(log, "making its DDS participant again"), 0u) << log;
  }
  // A corner agent shares topics with the coordinator and its 3 (now and then 4 or 5)
  // neighbours, plus the server; the interior ones with at most 8 lattice neighbours and two that
  // walked near (5 7 7 5 / 7 9 9 7 / 7 10 9 6 / 5 7 7 5 in every run since the lead is off).
  const std::vector<int> known = participants_known(logs, 16);
  ASSERT_EQ(known.size(), 16u);
  for (uint32_t corner : {0u, 3u, 12u, 15u}) EXPECT_LE(known[corner], 8) << "corner agent " << corner;
  for (uint32_t i = 0; i < 16; ++i) EXPECT_LE(known[i], 12) << "agent " << i << " knows (nearly) the whole swarm";
  std::printf("participants known per agent (topic scope, through the server):");
  for (int k : known) std::printf(" %d", k);
  std::printf("\n");
  expect_same_steps(dir + "/inproc/steps.csv", dir + "/run/steps.csv", 40);
}
