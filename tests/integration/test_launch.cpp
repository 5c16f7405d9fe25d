// `firl launch` and the firl command from outside: a small swarm of real processes, an agent
// SIGKILLed mid-episode is restarted and the episode completes, leaving no data-sharing segment
// behind; a SIGKILLed coordinator is
// restarted with --resume and the run folder ends whole (domain 134); SIGINT stops every child;
// launch.discovery_server starts and stops the server (domains 136, 137); bad command lines get a
// usage error naming the argument.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <vector>

#include "harness.hpp"
#include "launch/supervisor.hpp"

using namespace firl;
using namespace firl::testing;

namespace {

// The local addresses ("127.0.0.1:12136") of the UDP sockets process `pid` holds, from
// /proc/PID/fd and /proc/net/udp{,6}.
std::vector<std::string> udp_addresses(pid_t pid) {
  std::set<std::string> inodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
    const std::string target = std::filesystem::read_symlink(e.path(), ec).string();
    if (target.rfind("socket:[", 0) == 0) inodes.insert(target.substr(8, target.size() - 9));
  }
  std::vector<std::string> out;
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream f(line);
      std::string slot, local, remote, st, queues, tr, retr, uid, timeout, inode;
      f >> slot >> local >> remote >> st >> queues >> tr >> retr >> uid >> timeout >> inode;
      if (!inodes.count(inode)) continue;
      const auto colon = local.find(':');
      if (colon != 8) {  // IPv6: named as it is
        out.push_back("[" + local + "]");
        continue;
      }
      const unsigned long a = std::stoul(local.substr(0, 8), nullptr, 16), port = std::stoul(local.substr(9), nullptr, 16);
      out.push_back(std::to_string(a & 255) + "." + std::to_string((a >> 8) & 255) + "." + std::to_string((a >> 16) & 255) +
                    "." + std::to_string(a >> 24) + ":" + std::to_string(port));
    }
  }
  return out;
}

std::string cmdline(pid_t pid) {
  std::string s = slurp("/proc/" + std::to_string(pid) + "/cmdline");
  for (auto& c : s)
    if (c == '\0') c = ' ';
  return s;
}

std::string write_config(const std::string& dir, const std::string& body) {
  const std::string path = dir + "/swarm.yaml";
  std::ofstream(path) << body;
  return path;
}

const char* kSmallSwarm =
    "world: {lattice_rows: 3, lattice_cols: 3}\n"
    "episode: {rounds: 150, episodes: 1}\n"
    "agent: {policy: field-following}\n"
    "coordinator: {discovery_timeout_s: 30, decision_deadline_ms: 300}\n";

}  // namespace

TEST(Launch, KilledAgentIsRestartedAndTheEpisodeCompletes) {
  const std::string dir = run_dir("launch_restart");
  const std::string cfg = write_config(dir, std::string(kSmallSwarm) + "launch: {mode: eval, out: " + dir + "/run}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "121"}}, dir + "/firl.log");
  // Wait until the episode runs (steps.csv grows), then SIGKILL agent 4.
  ASSERT_TRUE(eventually([&] { return count_lines_with(slurp(dir + "/run/steps.csv"), "0,") > 20; },
                         std::chrono::seconds(60)))
      << slurp(dir + "/firl.log");
  pid_t victim = -1;
  for (pid_t p : children_of(firl.pid()))
    if (cmdline(p).find("firl-agent") != std::string::npos && cmdline(p).find("--id 4") != std::string::npos) victim = p;
  ASSERT_GT(victim, 0);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  ASSERT_TRUE(firl.wait(std::chrono::seconds(120))) << slurp(dir + "/firl.log");
  EXPECT_EQ(firl.status(), 0) << slurp(dir + "/firl.log");
  const std::string log = slurp(dir + "/firl.log");
  EXPECT_NE(log.find("agent 4 exited"), std::string::npos) << log;
  // The episode completed: 150 rounds in steps.csv, and the restarted agent rejoined.
  size_t rows = 0;
  std::istringstream in(slurp(dir + "/run/steps.csv"));
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0]))) ++rows;
  EXPECT_EQ(rows, 150u);
  EXPECT_GE(count_lines_with(slurp(dir + "/run/logs/agent_4.log"), "joined domain"), 2u);
  // No data-sharing segment is left that no process maps: the agents that left without the
  // teardown unlinked theirs, and the launcher removed the SIGKILLed agent's.
  std::vector<std::string> segments;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm"))
    if (e.path().filename().string().rfind("fast_datasharing_", 0) == 0) segments.push_back(e.path().string());
  EXPECT_EQ(launch::remove_stale_shm_files(), 0u) << segments.size() << " data-sharing segments in /dev/shm";
}

TEST(Launch, KilledCoordinatorIsRestartedAndResumes) {
  const std::string dir = run_dir("launch_coordinator_restart");
  const std::string cfg = write_config(
      dir, "world: {lattice_rows: 3, lattice_cols: 3}\nepisode: {rounds: 150, episodes: 2}\n"
           "agent: {policy: field-following}\ncoordinator: {discovery_timeout_s: 30, decision_deadline_ms: 300}\n"
           "launch: {mode: eval, out: " + dir + "/run}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "134"}}, dir + "/firl.log");
  ASSERT_TRUE(eventually([&] { return count_lines_with(slurp(dir + "/run/steps.csv"), ",") > 20; },
                         std::chrono::seconds(60)))
      << slurp(dir + "/firl.log");
  pid_t victim = -1;
  for (pid_t p : children_of(firl.pid()))
    if (cmdline(p).find("firl-coordinator") != std::string::npos) victim = p;
  ASSERT_GT(victim, 0);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  ASSERT_TRUE(firl.wait(std::chrono::seconds(120))) << slurp(dir + "/firl.log");
  EXPECT_EQ(firl.status(), 0) << slurp(dir + "/firl.log");
  EXPECT_NE(slurp(dir + "/firl.log").find("the coordinator was killed (signal 9); restarting it with --resume"),
            std::string::npos)
      << slurp(dir + "/firl.log");
  EXPECT_NE(slurp(dir + "/run/logs/coordinator.log").find("resuming"), std::string::npos);
  // The run folder as if nothing had happened: rounds 0..149 of episodes 0 and 1, once each.
  const Rows steps = read_csv(dir + "/run/steps.csv");
  ASSERT_EQ(steps.size(), 301u) << slurp(dir + "/run/steps.csv");
  for (size_t i = 1; i < steps.size(); ++i) {
    ASSERT_EQ(steps[i].size(), steps[0].size()) << "row " << i;
    EXPECT_EQ(steps[i][0], i <= 150 ? "0" : "1") << "row " << i;
    EXPECT_EQ(steps[i][1], std::to_string((i - 1) % 150)) << "row " << i;
  }
  const Rows eps = read_csv(dir + "/run/episodes.csv");
  ASSERT_EQ(eps.size(), 3u) << slurp(dir + "/run/episodes.csv");
  EXPECT_EQ(eps[1][0], "0");
  EXPECT_EQ(eps[2][0], "1");
}

// Alive and not a zombie (a child whose parent died may wait to be reaped by init).
bool alive(pid_t p) {
  if (::kill(p, 0) != 0) return false;
  std::ifstream st("/proc/" + std::to_string(p) + "/stat");
  std::string pid, comm, state;
  st >> pid >> comm >> state;
  return state != "Z";
}

// How `firl launch` is stopped: SIGINT (its handler stops every child), or SIGKILL (no handler
// runs: each child gets SIGTERM from the kernel when its parent dies, PR_SET_PDEATHSIG).
struct Stop {
  const char* name;
  int signal;
  const char* domain;
};
void PrintTo(const Stop& s, std::ostream* os) { *os << s.name; }
class LaunchStopped : public ::testing::TestWithParam<Stop> {};

TEST_P(LaunchStopped, LeavesNoChild) {
  const Stop& how = GetParam();
  const std::string dir = run_dir(std::string("launch_") + how.name);
  const std::string cfg = write_config(
      dir, "world: {lattice_rows: 2, lattice_cols: 2}\nepisode: {rounds: 100000, episodes: 1}\n"
           "agent: {policy: field-following}\nlaunch: {mode: eval, out: " + dir + "/run}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", how.domain}}, dir + "/firl.log");
  std::set<pid_t> kids;
  ASSERT_TRUE(eventually(
      [&] {
        kids = children_of(firl.pid());
        return kids.size() >= 5 && count_lines_with(slurp(dir + "/run/steps.csv"), "0,") > 5;
      },
      std::chrono::seconds(60)))
      << slurp(dir + "/firl.log");
  firl.signal(how.signal);
  ASSERT_TRUE(firl.wait(std::chrono::seconds(30))) << slurp(dir + "/firl.log");
  EXPECT_NE(firl.status(), 0);  // interrupted: not a success
  // After SIGINT firl has waited for its children: none is left when it returns. After SIGKILL
  // they get their SIGTERM and end on their own.
  if (how.signal == SIGKILL) {
    EXPECT_TRUE(eventually([&] { return std::none_of(kids.begin(), kids.end(), alive); }, std::chrono::seconds(30)));
  }
  for (pid_t p : kids) {
    EXPECT_FALSE(alive(p)) << "child " << p << " still alive: " << cmdline(p);
    if (alive(p)) ::kill(p, SIGKILL);  // this test's own processes, by pid
  }
}

INSTANTIATE_TEST_SUITE_P(Launch, LaunchStopped,
                         ::testing::Values(Stop{"sigint", SIGINT, "122"}, Stop{"sigkill", SIGKILL, "124"}),
                         [](const ::testing::TestParamInfo<Stop>& i) { return std::string(i.param.name); });

// launch.discovery_server: firl launch starts fast-discovery-server at dds.server (loopback
// here) before everyone, the swarm discovers through it, and it is stopped at the end. A
// recorder runs too, and round 0 waits for it (--wait-recorder).
TEST(Launch, StartsItsDiscoveryServerAndWaitsForTheRecorder) {
  const std::string dir = run_dir("launch_discovery_server");
  const std::string cfg = write_config(
      dir, std::string(kSmallSwarm) +
               "dds: {profile: discovery-server, server: \"127.0.0.1:12136\", interfaces: [127.0.0.1]}\n"
               "record: {enabled: true, file: run.mcap}\n"
               "launch: {mode: eval, discovery_server: true, out: " + dir + "/run}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "136"}}, dir + "/firl.log");
  pid_t server = -1;
  ASSERT_TRUE(eventually(
      [&] {
        for (pid_t p : children_of(firl.pid()))
          if (cmdline(p).find("fast-discovery-server -i 0 -l 127.0.0.1 -p 12136") != std::string::npos) server = p;
        return server > 0;
      },
      std::chrono::seconds(20)))
      << slurp(dir + "/firl.log");
  // The network rule: the server's sockets are on 127.0.0.1 only (its profile, discovery_server.xml;
  // with `-l 127.0.0.1` alone it also opened sockets on 0.0.0.0 and on the external interface).
  std::vector<std::string> sockets;
  EXPECT_TRUE(eventually([&] { return (sockets = udp_addresses(server)).size() >= 2; }, std::chrono::seconds(10)));
  for (const auto& a : sockets) EXPECT_EQ(a.rfind("127.0.0.1:", 0), 0u) << "discovery server socket on " << a;
  EXPECT_NE(std::find(sockets.begin(), sockets.end(), "127.0.0.1:12136"), sockets.end());
  ASSERT_TRUE(firl.wait(std::chrono::seconds(120))) << slurp(dir + "/firl.log");
  EXPECT_EQ(firl.status(), 0) << slurp(dir + "/firl.log");
  const std::string coordinator = slurp(dir + "/run/logs/coordinator.log");
  EXPECT_NE(coordinator.find("(profile discovery-server)"), std::string::npos) << coordinator;
  EXPECT_NE(coordinator.find("agents present, and the recorder ready,"), std::string::npos) << coordinator;
  EXPECT_EQ(read_csv(dir + "/run/episodes.csv").size(), 2u) << slurp(dir + "/run/episodes.csv");  // header + 1
  EXPECT_NE(slurp(dir + "/run/logs/record.log").find("firl record: " + dir + "/run/run.mcap: "), std::string::npos)
      << slurp(dir + "/run/logs/record.log");
  // The server is gone with the launch.
  EXPECT_FALSE(std::filesystem::exists("/proc/" + std::to_string(server)) &&
               cmdline(server).find("fast-discovery-server") != std::string::npos);
}

// launch.start_batch: agents start a batch at a time through the discovery server, each batch
// once those before have linked, while the launcher goes on restarting what crashes. Agent 0 is
// SIGKILLed as soon as it runs, before it can link: it is restarted at once, and the batches
// after it wait for it (not for link lines that an earlier launch left in the logs) (before the launcher's loop ran during the start, the restart came only
// after the last batch, and the second batch waited out start_gap_ms for agent 0).
TEST(Launch, AgentsStartInBatchesAndACrashedOneIsRestartedMeanwhile) {
  const std::string dir = run_dir("launch_batches");
  const std::string cfg = write_config(
      dir, "world: {lattice_rows: 3, lattice_cols: 4}\nepisode: {rounds: 40, episodes: 1}\n"
           "agent: {policy: field-following}\ncoordinator: {discovery_timeout_s: 60, decision_deadline_ms: 2000}\n"
           "dds: {profile: discovery-server, server: \"127.0.0.1:12139\", interfaces: [127.0.0.1]}\n"
           "launch: {mode: eval, discovery_server: true, start_batch: 4, start_gap_ms: 90000, out: " +
               dir + "/run}\n");
  // Logs of an earlier launch into the same folder (they are appended to): their link lines must
  // not count for this launch's batches.
  std::filesystem::create_directories(dir + "/run/logs");
  for (int i = 0; i < 4; ++i)
    std::ofstream(dir + "/run/logs/agent_" + std::to_string(i) + ".log")
        << "[agent " << i << "] linked to the coordinator 01.0f.00.00.00.00.00.01.00.00.00.00 after 0.1 s\n";
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "139"}}, dir + "/firl.log");
  pid_t victim = -1;
  ASSERT_TRUE(eventually(
      [&] {
        for (pid_t p : children_of(firl.pid()))
          if (cmdline(p).find("firl-agent") != std::string::npos && cmdline(p).find("--id 0") != std::string::npos)
            victim = p;
        return victim > 0;
      },
      std::chrono::seconds(20), std::chrono::milliseconds(5)))
      << slurp(dir + "/firl.log");
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  ASSERT_TRUE(firl.wait(std::chrono::seconds(120))) << slurp(dir + "/firl.log");
  const std::string log = slurp(dir + "/firl.log");
  EXPECT_EQ(firl.status(), 0) << log;
  EXPECT_NE(log.find("starting 12 agents 4 at a time"), std::string::npos) << log;
  const size_t restart = log.find("agent 0 exited");
  const size_t second = log.find("starting agents 4-7: ");
  const size_t third = log.find("starting agents 8-11: ");
  ASSERT_NE(restart, std::string::npos) << log;
  ASSERT_NE(second, std::string::npos) << log;
  ASSERT_NE(third, std::string::npos) << log;
  EXPECT_LT(restart, second) << log;
  EXPECT_LT(second, third) << log;
  // Each batch went once all before it had linked (4 - 4/10 = 4, 8 - 8/10 = 8), long before the gap.
  EXPECT_NE(log.find("starting agents 4-7: 4 of the 4 before have linked"), std::string::npos) << log;
  EXPECT_NE(log.find("starting agents 8-11: 8 of the 8 before have linked"), std::string::npos) << log;
  // The second batch waited for agent 0's restart (after 0.5 s) to link: not for the old lines.
  std::smatch after;
  ASSERT_TRUE(std::regex_search(log, after, std::regex("starting agents 4-7: [^\n]*, ([0-9.]+) s after the last batch")))
      << log;
  EXPECT_GE(std::stod(after[1]), 0.5) << log;
  EXPECT_NE(log.find("agent 0 exited (status 137); restarting in 0.5 s"), std::string::npos) << log;
  EXPECT_EQ(read_csv(dir + "/run/steps.csv").size(), 41u) << slurp(dir + "/run/steps.csv");
}

// Asked for a discovery server without its profile: a config error naming the key.
TEST(Launch, DiscoveryServerWithoutItsProfileIsAnError) {
  const std::string dir = run_dir("launch_discovery_server_bad");
  const std::string cfg =
      write_config(dir, std::string(kSmallSwarm) + "launch: {mode: eval, discovery_server: true, out: " + dir + "/run}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "137"}}, dir + "/firl.log");
  ASSERT_TRUE(firl.wait(std::chrono::seconds(30)));
  EXPECT_NE(firl.status(), 0);
  EXPECT_NE(slurp(dir + "/firl.log").find("launch.discovery_server: true needs dds.profile: discovery-server (got local)"),
            std::string::npos)
      << slurp(dir + "/firl.log");
}

// A swarm with more participants than its domain has ports on this host is refused before anything
// starts (at domain 232, 70 agents left 8 of them deaf, waiting for discovery until the timeout).
TEST(Launch, ASwarmPastItsDomainsPortsIsRefused) {
  const std::string dir = run_dir("launch_domain_ports");
  const std::string cfg = write_config(dir,
                                       "world: {lattice_rows: 7, lattice_cols: 10}\n"
                                       "episode: {rounds: 10, episodes: 1}\n"
                                       "agent: {policy: random}\n"
                                       "launch: {mode: eval, agents: processes, out: " + dir + "/run}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "232"}}, dir + "/firl.log");
  ASSERT_TRUE(firl.wait(std::chrono::seconds(10)));
  EXPECT_NE(firl.status(), 0);
  const std::string log = slurp(dir + "/firl.log");
  EXPECT_NE(log.find("DDS domain 232 (FIRL_DOMAIN) has ports for 63 participants on one host"), std::string::npos) << log;
  EXPECT_NE(log.find("this swarm makes 71 here (70 agent processes, the coordinator)"), std::string::npos) << log;
  EXPECT_NE(log.find("Use a domain of at most 231."), std::string::npos) << log;
  EXPECT_FALSE(std::filesystem::exists(dir + "/run/logs/coordinator.log")) << "a process was started";
}

// launch.agent_prefix starts the agents of prefix_agents under a command (here a shell that notes
// its arguments, then runs them), the others as they are; the swarm runs its episode either way.
// A prefix command that is not on PATH is refused before anything starts.
TEST(Launch, AgentsOfPrefixAgentsStartUnderTheAgentPrefix) {
  const std::string dir = run_dir("launch_agent_prefix");
  const std::string marks = dir + "/prefixed.txt";
  std::filesystem::remove(marks);
  const std::string cfg = write_config(
      dir, "world: {lattice_rows: 3, lattice_cols: 3}\nepisode: {rounds: 30, episodes: 1}\n"
           "agent: {policy: field-following}\ncoordinator: {discovery_timeout_s: 30, decision_deadline_ms: 2000}\n"
           "launch: {mode: eval, out: " + dir + "/run, agent_prefix: [sh, -c, 'echo \"$*\" >> " + marks +
               "; exec \"$@\"', prefixed], prefix_agents: [2, 7]}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "158"}}, dir + "/firl.log");
  ASSERT_TRUE(firl.wait(std::chrono::seconds(120))) << slurp(dir + "/firl.log");
  const std::string log = slurp(dir + "/firl.log");
  EXPECT_EQ(firl.status(), 0) << log;
  EXPECT_NE(log.find("agents 2, 7 start under: /"), std::string::npos) << log;
  const std::string noted = slurp(marks);
  EXPECT_EQ(count_lines_with(noted, "/firl-agent --config "), 2u) << noted;
  EXPECT_EQ(count_lines_with(noted, "--id 2"), 1u) << noted;
  EXPECT_EQ(count_lines_with(noted, "--id 7"), 1u) << noted;
  EXPECT_EQ(read_csv(dir + "/run/steps.csv").size(), 31u) << slurp(dir + "/run/steps.csv");
  // Every agent took part, prefixed or not.
  for (int i = 0; i < 9; ++i)
    EXPECT_EQ(count_lines_with(slurp(dir + "/run/logs/agent_" + std::to_string(i) + ".log"), "joined domain 158"), 1u)
        << "agent " << i;

  const std::string bad = write_config(dir, std::string(kSmallSwarm) + "launch: {mode: eval, out: " + dir +
                                                "/run-bad, agent_prefix: [no-such-prefix-command, -x]}\n");
  launch::Child refused({bin("firl"), "launch", bad}, {{"FIRL_DOMAIN", "158"}}, dir + "/bad.log");
  ASSERT_TRUE(refused.wait(std::chrono::seconds(10)));
  EXPECT_NE(refused.status(), 0);
  EXPECT_NE(slurp(dir + "/bad.log").find("launch.agent_prefix: 'no-such-prefix-command' is not on PATH"),
            std::string::npos)
      << slurp(dir + "/bad.log");
  EXPECT_FALSE(std::filesystem::exists(dir + "/run-bad/logs/coordinator.log")) << "a process was started";
}

// A prefix that runs the agent in a child of its own rather than exec'ing it (time, strace -f):
// a launch that ends stops the agents too, through the prefix's process group. Here the
// coordinator is killed (no restarts), so no shutdown message tells the agents to go: only the
// launch's signal does.
TEST(Launch, AgentsUnderAForkingPrefixStopWithTheLaunch) {
  const std::string dir = run_dir("launch_forking_prefix");
  const std::string cfg = write_config(
      dir, "world: {lattice_rows: 2, lattice_cols: 2}\nepisode: {rounds: 100000, episodes: 1}\n"
           "agent: {policy: field-following}\nlaunch: {mode: eval, max_restarts: 0, out: " + dir +
               "/run, agent_prefix: [sh, -c, '\"$@\"; exit $?', wrapper]}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "159"}}, dir + "/firl.log");
  std::set<pid_t> agents;  // the wrappers' children
  ASSERT_TRUE(eventually(
      [&] {
        agents.clear();
        for (pid_t w : children_of(firl.pid()))
          if (cmdline(w).find("sh -c") != std::string::npos)
            for (pid_t a : children_of(w))
              if (cmdline(a).find("firl-agent") != std::string::npos) agents.insert(a);
        return agents.size() == 4 && count_lines_with(slurp(dir + "/run/steps.csv"), "0,") > 5;
      },
      std::chrono::seconds(60)))
      << agents.size() << " agents under their wrappers; " << slurp(dir + "/firl.log");
  pid_t coordinator = -1;
  for (pid_t p : children_of(firl.pid()))
    if (cmdline(p).find("firl-coordinator") != std::string::npos) coordinator = p;
  ASSERT_GT(coordinator, 0);
  ASSERT_EQ(::kill(coordinator, SIGKILL), 0);
  ASSERT_TRUE(firl.wait(std::chrono::seconds(30))) << slurp(dir + "/firl.log");
  EXPECT_NE(firl.status(), 0) << slurp(dir + "/firl.log");
  for (pid_t a : agents) {
    EXPECT_TRUE(eventually([&] { return !alive(a); }, std::chrono::seconds(5))) << "agent " << a << " still alive";
    if (alive(a)) ::kill(a, SIGKILL);  // this test's own processes, by pid
  }
}

TEST(Launch, BadCommandLinesNameTheArgument) {
  const std::string dir = run_dir("launch_cli");
  launch::Child a({bin("firl"), "train", "--episodes", "zero"}, {}, dir + "/a.log");
  ASSERT_TRUE(a.wait(std::chrono::seconds(10)));
  EXPECT_NE(a.status(), 0);
  EXPECT_NE(slurp(dir + "/a.log").find("--episodes"), std::string::npos) << slurp(dir + "/a.log");
  launch::Child b({bin("firl"), "eval", "--policy", "field-following", "--scenario", "nowhere"}, {}, dir + "/b.log");
  ASSERT_TRUE(b.wait(std::chrono::seconds(10)));
  EXPECT_NE(b.status(), 0);
  EXPECT_NE(slurp(dir + "/b.log").find("--scenario 'nowhere'"), std::string::npos) << slurp(dir + "/b.log");
  launch::Child c({bin("firl"), "frobnicate"}, {}, dir + "/c.log");
  ASSERT_TRUE(c.wait(std::chrono::seconds(10)));
  EXPECT_NE(c.status(), 0);
  EXPECT_NE(slurp(dir + "/c.log").find("frobnicate"), std::string::npos) << slurp(dir + "/c.log");
  launch::Child d({bin("firl"), "launch", source("launch/bad.yaml")}, {}, dir + "/d.log");
  ASSERT_TRUE(d.wait(std::chrono::seconds(10)));
  EXPECT_EQ(d.status(), 2);
  EXPECT_NE(slurp(dir + "/d.log").find("bad.yaml:7: key 'comm_range': expected a positive number, got 'abc'"),
            std::string::npos)
      << slurp(dir + "/d.log");
}
