// firl-agent as a process, on domains 111..115 of its own:
//   (a) malformed input over DDS (dds_inject attack): exports with NaN features, 5 features, an
//       unknown sender id 999, replays of an old round (the agent's own id to itself), weights with
//       a wrong checksum and with a wrong shape, while 4 agents run an evaluation episode. The
//       agents survive and exit 0, report rejected > 0 in Status, keep their policy version, and
//       the trajectory equals the clean in-process one (rejected input changes nothing).
//   (b) a late joiner gets the newest weights (transient local) within 1 s of its first Status.
//   (c) --id auto: 4 agents get distinct ids from the coordinator and the episode completes.
//   (d) bad command lines and configs: exit code 2, with a message naming the option or the
//       file, line and key.
//   (e) on domain 115, through a discovery server: an agent starved of perceptions while its
//       reader is matched makes its participant again.
#include <gtest/gtest.h>

#include <signal.h>

#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <vector>

#include "harness.hpp"
#include "launch/supervisor.hpp"
#include "policy_fixture.hpp"
#include "policy/policy_weights.hpp"

using namespace firl;
using namespace firl::testing;
using namespace std::chrono_literals;

namespace {




// The number after `key=` on the first line starting with `prefix` that has it, or -1.
long long field_after(const std::string& text, const std::string& prefix, const std::string& key) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) != 0) continue;
    const auto at = line.find(key + "=");
    if (at != std::string::npos) return std::stoll(line.substr(at + key.size() + 1));
  }
  return -1;
}

// Agent 0 of a 2 x 2 lattice through its own discovery server at 127.0.0.1:12000 + domain, with
// `rounds` rounds and a rematch wait of 2 s; the config is DIR/agent.yaml (dds_inject's too).
struct ServedAgent {
  ServedAgent(const std::string& dir, int domain, uint32_t rounds)
      : env{{"FIRL_DOMAIN", std::to_string(domain)}, {"FIRL_INJECT_CONFIG", dir + "/agent.yaml"}},
        server(server_argv(dir, domain, rounds), env, dir + "/server.log"),
        agent({bin("firl-agent"), "--config", dir + "/agent.yaml", "--id", "0"}, env, dir + "/agent.log") {}
  // Writes the config and the server's profile; the server's command line.
  static std::vector<std::string> server_argv(const std::string& dir, int domain, uint32_t rounds) {
    std::ofstream(dir + "/agent.yaml") << "seed: 11\nworld: {lattice_rows: 2, lattice_cols: 2}\nepisode: {rounds: "
                                       << rounds << ", episodes: 1}\nagent: {policy: random}\n"
                                       << "dds: {profile: discovery-server, server: \"127.0.0.1:" << 12000 + domain
                                       << "\", interfaces: [127.0.0.1], rematch_after_s: 2}\n";
    std::ofstream(dir + "/server.xml") << launch::discovery_server_profile("127.0.0.1");
    return {"/usr/bin/fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(12000 + domain), "-x",
            dir + "/server.xml"};
  }
  Env env;
  launch::Child server, agent;
};
}  // namespace

TEST(AgentProcess, SurvivesMalformedInput) {
  const std::string dir = run_dir("agent_malformed");
  const Env env = {{"FIRL_DOMAIN", "111"}};
  const std::string cfg = config("agents4.yaml");
  const std::string policy_file = dir + "/random.safetensors";
  write_random_policy(policy_file, 7, 99);
  const uint32_t rounds = 600;  // ~3 s: heartbeats (every 1 s) report rejections mid-episode

  // The reference: the same episode in-process, nobody attacking.
  launch::Child clean({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--policy", policy_file, "--inproc",
                       "--out", dir + "/clean"},
                      env, dir + "/coordinator_clean.log");
  ASSERT_TRUE(clean.wait(60s));
  ASSERT_EQ(clean.status(), 0) << slurp(dir + "/coordinator_clean.log");

  launch::Child attacker({tests_bin("dds_inject"), "attack", "4", "90"}, env, dir + "/inject.log");
  std::vector<launch::Child> agents;
  for (uint32_t i = 0; i < 4; ++i)
    agents.emplace_back(std::vector<std::string>{bin("firl-agent"), "--config", cfg, "--id", std::to_string(i),
                                                 "--policy", policy_file},
                        env, dir + "/agent_" + std::to_string(i) + ".log", "agent " + std::to_string(i));
  // Bad weights first (the agents run version 7 from the file), then the episode under attack.
  ASSERT_TRUE(eventually([&] { return slurp(dir + "/inject.log").find("weights injected") != std::string::npos; }, 40s))
      << slurp(dir + "/inject.log");
  launch::Child coordinator({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--policy", policy_file,
                             "--out", dir + "/attacked"},
                            env, dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(90s)) << slurp(dir + "/coordinator.log");
  EXPECT_EQ(coordinator.status(), 0) << slurp(dir + "/coordinator.log");
  for (uint32_t i = 0; i < 4; ++i) {
    const std::string log = slurp(dir + "/agent_" + std::to_string(i) + ".log");
    ASSERT_TRUE(agents[i].wait(20s)) << log;
    EXPECT_EQ(agents[i].status(), 0) << log;
    EXPECT_NE(log.find("rejected weights version 1000"), std::string::npos) << log;
    EXPECT_NE(log.find("rejected weights version 1001"), std::string::npos) << log;
    EXPECT_EQ(log.find("policy version 1000"), std::string::npos) << log;
    EXPECT_EQ(log.find("policy version 1001"), std::string::npos) << log;
  }
  ASSERT_TRUE(attacker.wait(20s));
  const std::string report = slurp(dir + "/inject.log");
  ASSERT_EQ(attacker.status(), 0) << report;
  std::printf("%s", report.c_str());

  // Every agent counted rejections beyond the two weights messages, and kept version 7.
  for (uint32_t i = 0; i < 4; ++i) {
    const std::string prefix = "agent " + std::to_string(i) + " rejected ";
    const auto at = report.find(prefix);
    ASSERT_NE(at, std::string::npos) << report;
    unsigned rejected = 0, version = 0;
    ASSERT_EQ(std::sscanf(report.c_str() + at + prefix.size(), "%u version %u", &rejected, &version), 2);
    EXPECT_GT(rejected, 2u) << "agent " << i;
    EXPECT_EQ(version, 7u) << "agent " << i;
  }
  EXPECT_NE(report.find(" versions 7\n"), std::string::npos) << "decisions with another policy version: " << report;
  long long injected_rounds = -1;
  {
    const auto at = report.find("replay_rounds ");
    ASSERT_NE(at, std::string::npos);
    injected_rounds = std::stoll(report.substr(at + 14));
  }
  EXPECT_GT(injected_rounds, static_cast<long long>(rounds) / 2) << "the attack did not cover the episode";

  const Rows attacked = read_csv(dir + "/attacked/steps.csv"), reference = read_csv(dir + "/clean/steps.csv");
  ASSERT_EQ(attacked.size(), rounds + 1u);
  ASSERT_EQ(reference.size(), rounds + 1u);
  const size_t v = column(attacked, "policy_version"), held = column(attacked, "held");
  for (size_t r = 1; r < attacked.size(); ++r) {
    EXPECT_EQ(attacked[r].at(v), "7") << "row " << r;
    EXPECT_EQ(attacked[r].at(held), "0") << "row " << r;
  }
  // Rejected input must not change what the agents do.
  size_t differing = 0;
  for (size_t r = 1; r < attacked.size(); ++r)
    if (attacked[r] != reference[r]) ++differing;
  EXPECT_EQ(differing, 0u) << "rows of steps.csv that differ from the clean in-process run; first attacked rows:\n"
                           << slurp(dir + "/attacked/steps.csv").substr(0, 600) << "clean:\n"
                           << slurp(dir + "/clean/steps.csv").substr(0, 600);
}

TEST(AgentProcess, LateJoinerGetsNewestWeightsWithinOneSecond) {
  const std::string dir = run_dir("agent_late_joiner");
  const Env env = {{"FIRL_DOMAIN", "112"}};
  launch::Child publisher({tests_bin("dds_inject"), "weights", "5", "1", "30"}, env, dir + "/inject.log");
  ASSERT_TRUE(eventually([&] { return slurp(dir + "/inject.log").find("published") != std::string::npos; }, 20s))
      << slurp(dir + "/inject.log");
  std::this_thread::sleep_for(500ms);  // the weights were published well before the agent exists
  const auto spawn_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::steady_clock::now().time_since_epoch())
                            .count();
  launch::Child agent({bin("firl-agent"), "--config", config("agents4.yaml"), "--id", "0"}, env, dir + "/agent.log");
  ASSERT_TRUE(publisher.wait(30s)) << slurp(dir + "/inject.log");
  const std::string out = slurp(dir + "/inject.log");
  ASSERT_EQ(publisher.status(), 0) << out << slurp(dir + "/agent.log");
  const long long first = field_after(out, "first_status id=0", "t_ns");
  const long long got = field_after(out, "version_status id=0", "t_ns");
  ASSERT_GT(first, 0) << out;
  ASSERT_GT(got, 0) << out;
  const double latency = (got - first) * 1e-9, from_spawn = (got - spawn_ns) * 1e-9;
  std::printf("late joiner: first Status -> Status with version 5: %.3f s (from process start %.3f s; first "
              "Status had version %lld)\n",
              latency, from_spawn, field_after(out, "first_status id=0", "version"));
  EXPECT_LE(latency, 1.0);
  EXPECT_LE(from_spawn, 5.0);  // discovery included
  EXPECT_NE(slurp(dir + "/agent.log").find("policy version 5 from the weights topic"), std::string::npos);
  agent.stop(5s);
  EXPECT_EQ(agent.status(), 0) << slurp(dir + "/agent.log");
}

TEST(AgentProcess, AutoIdsAreDistinct) {
  const std::string dir = run_dir("agent_auto_id");
  const Env env = {{"FIRL_DOMAIN", "113"}};
  const std::string cfg = config("agents4_ff.yaml");
  std::vector<launch::Child> agents;
  for (uint32_t i = 0; i < 4; ++i)
    agents.emplace_back(std::vector<std::string>{bin("firl-agent"), "--config", cfg, "--id", "auto"}, env,
                        dir + "/agent_" + std::to_string(i) + ".log", "agent " + std::to_string(i));
  launch::Child coordinator({bin("firl-coordinator"), "--config", cfg, "--mode", "eval", "--out", dir + "/out"}, env,
                            dir + "/coordinator.log");
  ASSERT_TRUE(coordinator.wait(60s)) << slurp(dir + "/coordinator.log");
  const std::string log = slurp(dir + "/coordinator.log");
  ASSERT_EQ(coordinator.status(), 0) << log;
  EXPECT_NE(log.find("episode 1/1"), std::string::npos) << log;
  EXPECT_EQ(read_csv(dir + "/out/steps.csv").size(), 21u);
  std::set<long> ids;
  const std::regex joined(R"(\[agent (\d+)\] joined domain 113)");
  for (uint32_t i = 0; i < 4; ++i) {
    const std::string alog = slurp(dir + "/agent_" + std::to_string(i) + ".log");
    ASSERT_TRUE(agents[i].wait(20s)) << alog;
    EXPECT_EQ(agents[i].status(), 0) << alog;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(alog, m, joined)) << alog;
    ids.insert(std::stol(m[1]));
  }
  EXPECT_EQ(ids, (std::set<long>{0, 1, 2, 3}));
  EXPECT_EQ(count_lines_with(log, "assigned id "), 4u) << log;
}

TEST(AgentProcess, BadCommandLinesExitTwo) {
  const std::string dir = run_dir("agent_bad_cli");
  const Env env = {{"FIRL_DOMAIN", "114"}};
  {
    launch::Child a({bin("firl-agent"), "--id", "abc"}, env, dir + "/id.log");
    ASSERT_TRUE(a.wait(10s));
    EXPECT_EQ(a.status(), 2) << slurp(dir + "/id.log");
    EXPECT_NE(slurp(dir + "/id.log").find("--id"), std::string::npos) << slurp(dir + "/id.log");
  }
  {
    launch::Child a({bin("firl-agent"), "--id", "25"}, env, dir + "/id_range.log");  // 25 agents: 0..24
    ASSERT_TRUE(a.wait(10s));
    EXPECT_EQ(a.status(), 2) << slurp(dir + "/id_range.log");
    EXPECT_NE(slurp(dir + "/id_range.log").find("--id"), std::string::npos) << slurp(dir + "/id_range.log");
  }
  {
    launch::Child a({bin("firl-agent"), "--config", source("launch/bad.yaml"), "--id", "0"}, env, dir + "/bad.log");
    ASSERT_TRUE(a.wait(10s));
    EXPECT_EQ(a.status(), 2) << slurp(dir + "/bad.log");
    EXPECT_NE(slurp(dir + "/bad.log").find("launch/bad.yaml:7: key 'comm_range'"), std::string::npos)
        << slurp(dir + "/bad.log");
  }
  {
    launch::Child a({bin("firl-agent"), "--mode", "sideways"}, env, dir + "/mode.log");
    ASSERT_TRUE(a.wait(10s));
    EXPECT_NE(a.status(), 0) << slurp(dir + "/mode.log");
    EXPECT_NE(slurp(dir + "/mode.log").find("--mode"), std::string::npos) << slurp(dir + "/mode.log");
  }
}

// (e) With the discovery-server profile, an agent whose episode has started and whose perception
// reader is matched, but that hears no perception, makes its participant again (agent_node.cpp,
// rejoin(); the server's lost endpoints of bench/HISTORY.md, session 19): dds_inject starve plays
// a coordinator that never sends one, and sees the agent's reader match again, under a new
// participant, after the 5 s of silence and the rematch wait (2 s here).
TEST(AgentProcess, StarvedAgentMakesItsParticipantAgain) {
  const std::string dir = run_dir("agent_starved");
  ServedAgent served(dir, 115, 600);
  launch::Child& agent = served.agent;
  launch::Child starve({tests_bin("dds_inject"), "starve", "0", "16"}, served.env, dir + "/inject.log");
  ASSERT_TRUE(starve.wait(40s)) << slurp(dir + "/inject.log");
  const std::string out = slurp(dir + "/inject.log");
  agent.stop(5s);
  const std::string log = slurp(dir + "/agent.log");
  EXPECT_EQ(agent.status(), 0) << log;
  EXPECT_NE(log.find("coordinator run "), std::string::npos) << log;  // the episode started
  EXPECT_GE(count_lines_with(log, "making its DDS participant again: no perception for"), 1u) << log;
  // The first match, and at least one more of the participant made again.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("matches=([0-9]+)"))) << out;
  EXPECT_GE(std::stoi(m[1]), 2) << out << log;
  std::smatch times;
  ASSERT_TRUE(std::regex_search(log, times, std::regex("the participant ([0-9]+) times"))) << log;
  EXPECT_GE(std::stoi(times[1]), 1) << log;
}

// (f) With the discovery-server profile, an agent whose readers of two neighbours' exports have
// not matched, and still have not kSilentS (12 s) after being made again or were made again twice,
// makes its participant again (the server's broken entry of dds/rematch.hpp; a 25-agent swarm
// waited out the export deadline every round for two neighbours so, bench/HISTORY.md, session
// 28): dds_inject lonely plays a coordinator whose perceptions scope agents 1-3, which do not
// exist. The readers are made again after the rematch wait (2 s here) and 4 s later, then the
// participant; the next time would be 60 s on.
TEST(AgentProcess, ExportReadersRemadeInVainMakeTheParticipantAgain) {
  const std::string dir = run_dir("agent_lonely");
  ServedAgent served(dir, 116, 100000);
  launch::Child& agent = served.agent;
  launch::Child coordinator({tests_bin("dds_inject"), "lonely", "0", "24", "1", "2", "3"}, served.env,
                            dir + "/inject.log");
  ASSERT_TRUE(coordinator.wait(50s)) << slurp(dir + "/inject.log");
  const std::string out = slurp(dir + "/inject.log");
  agent.stop(5s);
  const std::string log = slurp(dir + "/agent.log");
  EXPECT_EQ(agent.status(), 0) << log;
  EXPECT_GE(count_lines_with(log, "made the export reader of agent 2 again: it had not matched"), 1u) << log;
  EXPECT_EQ(count_lines_with(log, "making its DDS participant again: the export readers of 3 neighbours did not match "
                                  "after being made again"),
            1u)
      << log;
  // It decided on, before and after: the new participant's reader matched the perception writer.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      out, m, std::regex("matches=([0-9]+) perceptions=([0-9]+) decisions=([0-9]+) since_last_match=([0-9]+)")))
      << out;
  EXPECT_GE(std::stoi(m[1]), 2) << out << log;
  EXPECT_GE(std::stoi(m[4]), 10) << out << log;  // decisions of the new participant
  std::smatch times;
  ASSERT_TRUE(std::regex_search(log, times, std::regex("the participant ([0-9]+) times"))) << log;
  EXPECT_EQ(std::stoi(times[1]), 1) << log;
}
