// DDS-Security (dds.security), on domains 171..174 of its own. Each test makes a fresh PKI with
// scripts/make_security.sh in its run folder (and, with tests/integration/make_rogue_security.sh,
// the files of participants that try to get around it). Agents run a policy file of version 7;
// a watcher with the viewer's identity prints their Status (policy version, rejected count).
//   (a) Participants without a valid certificate (no security at all; a certificate with the
//       learner's subject signed by another CA) publish weights and malformed exports: no agent
//       matches them, the agents keep version 7 and count nothing rejected. Controls: an agent's
//       identity reaches them with exports (rejections counted), the learner's with weights.
//   (b) An authenticated participant without a grant for weights (an agent's identity, the
//       viewer's) cannot create a weights writer; with a governance of its own that turns write
//       access control off it creates one but no agent matches it. The agents keep version 7.
//       An agent's identity writes exports in its own partition only. Control: the learner's
//       identity pushes a new version.
//   (c) `firl launch` trains a secure swarm (coordinator, learner, 2 agents, recorder) with one
//       command: train_episodes.csv has its rows, every agent got the learner's weights and heard
//       its neighbour's exports (radio-scoped partitions), the recorder (its own identity)
//       recorded weights, perceptions and exports. A launch that hits Fast DDS 2.9's pairing
//       limit (docs/deploy.md) is run again, up to three times; so is a control intruder of (a)
//       and (b) that does not reach the agents.
//   (d) Missing or bad files are errors that name the file, before anything joins the domain.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include "harness.hpp"
#include "policy_fixture.hpp"

using namespace firl;
using namespace firl::testing;
using namespace std::chrono_literals;

namespace {

std::string write_file(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// A fresh PKI for `agents` agents in DIR/pki, and the rogue files in DIR/rogue.
void make_pki(const std::string& dir, int agents) {
  const std::string cmd = source("scripts/make_security.sh") + " " + dir + "/pki " + std::to_string(agents) + " > " +
                          dir + "/make_security.log 2>&1 && " + source("tests/integration/make_rogue_security.sh") +
                          " " + dir + "/pki " + dir + "/rogue >> " + dir + "/make_security.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir + "/make_security.log");
}

// 4 agents on a 2x2 lattice, learned policy, DDS-Security on with `security` (YAML flow mapping
// body). Exports scoped to all: without a coordinator no radio tells the agents whom to hear.
std::string swarm_config(const std::string& path, const std::string& security) {
  return write_file(path, "seed: 11\n"
                          "world: {lattice_rows: 2, lattice_cols: 2}\n"
                          "agent: {policy: learned}\n"
                          "dds:\n  security: {enabled: true, " + security + "}\n"
                          "  export_scope: all\n");
}

struct AgentStatus {
  uint32_t version = 0;
  uint32_t rejected = 0;
  size_t heard = 0;
};

// The newest "status id=I version=V rejected=R" of each agent in a watcher's log.
std::map<uint32_t, AgentStatus> statuses(const std::string& log) {
  std::map<uint32_t, AgentStatus> out;
  static const std::regex line(R"(status id=(\d+) version=(\d+) rejected=(\d+))");
  std::istringstream in(log);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_search(l, m, line)) continue;
    AgentStatus& s = out[std::stoul(m[1])];
    s.version = std::stoul(m[2]);
    s.rejected = std::stoul(m[3]);
    ++s.heard;
  }
  return out;
}

bool has(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

// Agents 0 and 1 with the policy file, and the watcher, on one test's domain.
class SecureAgents {
 public:
  SecureAgents(const std::string& dir, const std::string& domain) : dir_(dir), env_{{"FIRL_DOMAIN", domain}} {
    config_ = swarm_config(dir + "/swarm.yaml", "dir: " + dir + "/pki");
    write_random_policy(dir + "/v7.safetensors", 7, 99);
    for (uint32_t i = 0; i < 2; ++i)
      agents_.emplace_back(std::vector<std::string>{bin("firl-agent"), "--config", config_, "--id", std::to_string(i),
                                                    "--policy", dir + "/v7.safetensors"},
                           env_, agent_log(i), "agent " + std::to_string(i));
    start_watcher();
  }
  ~SecureAgents() {
    watcher_.stop(5s);
    for (auto& a : agents_) a.stop(5s);
  }

  const std::string& config() const { return config_; }
  std::string agent_log(uint32_t i) const { return dir_ + "/agent_" + std::to_string(i) + ".log"; }
  std::map<uint32_t, AgentStatus> now() const { return statuses(slurp(dir_ + "/watch.log")); }

  // True once the watcher heard both agents run `version`. A watcher that has not heard both
  // within 15 s may have hit Fast DDS 2.9's pairing limit (a pair of secure participants that
  // never matches, docs/deploy.md "Known limits"): it is replaced by a new participant, up to
  // twice. The logs of the watchers replaced are kept as watch_N.log.
  bool heard_both(uint32_t version) {
    for (int watcher = 0;; ++watcher) {
      if (eventually([&] { return reached(version, 0); }, 15s)) return true;
      if (watcher == 2) return false;
      std::fprintf(stderr, "the watcher did not hear both agents in 15 s (Fast DDS 2.9 pairing limit?): a new one\n");
      watcher_.stop(5s);
      std::filesystem::rename(dir_ + "/watch.log", dir_ + "/watch_" + std::to_string(watcher) + ".log");
      start_watcher();
    }
  }

  // What a failed wait shows: the watcher's log and both agents'.
  std::string logs() const {
    return slurp(dir_ + "/watch.log") + slurp(agent_log(0)) + slurp(agent_log(1));
  }

  // True once the watcher heard both agents run `version` with at least `rejected` rejections.
  bool reached(uint32_t version, uint32_t rejected) const {
    const auto s = now();
    return s.count(0) && s.count(1) && s.at(0).version == version && s.at(1).version == version &&
           s.at(0).rejected >= rejected && s.at(1).rejected >= rejected;
  }

  // One `dds_inject intrude VERSION 3 PARTITION` as the participant that `config` (empty: plain
  // DDS) and `identity` make.
  struct Intruder {
    std::string name;
    std::string config;
    std::string identity;
    uint32_t version = 0;
    std::string partition = "firl/export/*";  // of its exports
    // A control that must reach the agents: its output must hold this line. One that does not
    // is run once more, as a new participant: Fast DDS 2.9 sometimes leaves a pair of secure
    // participants unmatched (docs/deploy.md, "Known limits").
    std::string expect{};
  };

  // Runs the intruders at the same time; returns each one's output by name.
  std::map<std::string, std::string> intrude(const std::vector<Intruder>& intruders) {
    std::map<std::string, std::string> out = run_together(intruders, "");
    std::vector<Intruder> again;
    for (const Intruder& in : intruders)
      if (!in.expect.empty() && !has(out[in.name], in.expect)) again.push_back(in);
    if (!again.empty()) {
      std::fprintf(stderr, "%zu control(s) did not reach the agents (Fast DDS 2.9 pairing limit?): once more\n",
                   again.size());
      for (const auto& [name, text] : run_together(again, "_again")) out[name] = text;
    }
    return out;
  }

 private:
  void start_watcher() {
    Env wenv = env_;
    wenv["FIRL_INJECT_CONFIG"] = config_;
    wenv["FIRL_IDENTITY"] = "viewer";
    watcher_ = launch::Child({tests_bin("dds_inject"), "watch", "300"}, wenv, dir_ + "/watch.log", "watcher");
  }

  std::map<std::string, std::string> run_together(const std::vector<Intruder>& intruders, const std::string& suffix) {
    std::vector<launch::Child> running;
    for (const Intruder& in : intruders) {
      Env e = env_;
      if (!in.config.empty()) e["FIRL_INJECT_CONFIG"] = in.config;
      if (!in.identity.empty()) e["FIRL_IDENTITY"] = in.identity;
      running.emplace_back(std::vector<std::string>{tests_bin("dds_inject"), "intrude", std::to_string(in.version), "3",
                                                    in.partition},
                           e, log_of(in.name + suffix), "intruder " + in.name);
    }
    std::map<std::string, std::string> out;
    for (size_t i = 0; i < intruders.size(); ++i) {
      const std::string log = log_of(intruders[i].name + suffix);
      EXPECT_TRUE(running[i].wait(40s)) << intruders[i].name;
      EXPECT_EQ(running[i].status(), 0) << intruders[i].name << ": " << slurp(log);
      out[intruders[i].name] = slurp(log);
    }
    return out;
  }

  std::string log_of(const std::string& intruder) const { return dir_ + "/intrude_" + intruder + ".log"; }

  std::string dir_;
  Env env_;
  std::string config_;
  std::vector<launch::Child> agents_;
  launch::Child watcher_;
};

}  // namespace

TEST(Security, ParticipantsWithoutAValidCertificateReachNoAgent) {
  const std::string dir = run_dir("security_unauthenticated");
  make_pki(dir, 4);
  SecureAgents swarm(dir, "171");
  // The authenticated path works: the viewer's identity hears both agents on version 7.
  ASSERT_TRUE(swarm.heard_both(7)) << swarm.logs();

  // No security at all, and a certificate of another CA that claims to be the learner.
  const std::string foreign_cfg =
      swarm_config(dir + "/foreign.yaml", "dir: " + dir + "/pki, identity_ca: " + dir + "/rogue/rogue_ca.pem, " +
                                              "certificate: " + dir + "/rogue/foreign/cert.pem, private_key: " + dir +
                                              "/rogue/foreign/key.pem");
  auto out = swarm.intrude({{"plain", "", "", 50}, {"foreign", foreign_cfg, "", 60}});
  const std::string& plain = out["plain"];
  const std::string& foreign = out["foreign"];
  for (const std::string* out : {&plain, &foreign}) {
    EXPECT_TRUE(has(*out, "writer firl/weights created")) << *out;
    EXPECT_TRUE(has(*out, "matched weights=0 export=0")) << *out;
  }
  EXPECT_TRUE(has(foreign, "DDS-Security as CN=learner,O=firl")) << foreign;
  EXPECT_TRUE(has(plain, "writer firl/export created")) << plain;

  // A heartbeat later (one a second): still version 7, nothing rejected (nothing arrived).
  std::this_thread::sleep_for(1500ms);
  const auto after = swarm.now();
  for (uint32_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(after.count(i)) << slurp(dir + "/watch.log");
    EXPECT_EQ(after.at(i).version, 7u) << "agent " << i;
    EXPECT_EQ(after.at(i).rejected, 0u) << "agent " << i;
    const std::string log = slurp(swarm.agent_log(i));
    EXPECT_FALSE(has(log, "policy version 50")) << log;
    EXPECT_FALSE(has(log, "policy version 60")) << log;
  }

  // Controls, so that the test can fail: the same tool with an agent's identity reaches the
  // agents with its malformed exports, and with the learner's with its weights.
  out = swarm.intrude({{"agent2", swarm.config(), "agent-2", 70, "firl/export/2", "matched weights=0 export=2"},
                       {"learner", swarm.config(), "learner", 80, "firl/export/*", "matched weights=2 export=0"}});
  EXPECT_TRUE(has(out["agent2"], "matched weights=0 export=2")) << out["agent2"];
  EXPECT_TRUE(has(out["learner"], "matched weights=2 export=0")) << out["learner"];
  EXPECT_TRUE(eventually([&] { return swarm.reached(80, 1); }, 10s)) << slurp(dir + "/watch.log");
}

TEST(Security, AuthenticatedParticipantWithoutAWeightsGrantCannotPushWeights) {
  const std::string dir = run_dir("security_no_grant");
  make_pki(dir, 4);
  SecureAgents swarm(dir, "172");
  ASSERT_TRUE(swarm.heard_both(7)) << swarm.logs();

  // A (compromised) agent's identity: its exports are allowed in its own partition, its weights
  // writer is not, nor exports in another agent's partition.
  // The viewer's identity (it may only subscribe), as is and with a governance of its own
  // without write access control, signed by a CA it added to its permissions CA file: its own
  // participant then creates the writers, but no agent matches them.
  const std::string bypass_cfg =
      swarm_config(dir + "/bypass.yaml", "dir: " + dir + "/pki, permissions_ca: " + dir +
                                             "/rogue/bypass_permissions_ca.pem, governance: " + dir +
                                             "/rogue/bypass_governance.p7s");
  auto out = swarm.intrude({{"agent2", swarm.config(), "agent-2", 50, "firl/export/2", "matched weights=0 export=2"},
                            {"agent2_as_0", swarm.config(), "agent-2", 55, "firl/export/0"},
                            {"viewer", swarm.config(), "viewer", 60},
                            {"bypass", bypass_cfg, "viewer", 70}});
  // A (compromised) agent's identity: its exports are allowed in its own partition, its weights
  // writer is not, nor exports in another agent's partition.
  EXPECT_TRUE(has(out["agent2"], "writer firl/weights refused")) << out["agent2"];
  EXPECT_TRUE(has(out["agent2"], "matched weights=0 export=2")) << out["agent2"];
  EXPECT_TRUE(has(out["agent2_as_0"], "writer firl/export refused")) << out["agent2_as_0"];
  EXPECT_TRUE(has(out["viewer"], "writer firl/weights refused")) << out["viewer"];
  EXPECT_TRUE(has(out["viewer"], "writer firl/export refused")) << out["viewer"];
  EXPECT_TRUE(has(out["bypass"], "writer firl/weights created")) << out["bypass"];
  EXPECT_TRUE(has(out["bypass"], "matched weights=0 export=0")) << out["bypass"];

  std::this_thread::sleep_for(1500ms);  // a heartbeat later
  const auto after = swarm.now();
  for (uint32_t i = 0; i < 2; ++i) {
    ASSERT_TRUE(after.count(i)) << slurp(dir + "/watch.log");
    EXPECT_EQ(after.at(i).version, 7u) << "agent " << i;
    EXPECT_GT(after.at(i).rejected, 0u) << "agent " << i << ": agent-2's malformed exports did not arrive";
    const std::string log = slurp(swarm.agent_log(i));
    EXPECT_FALSE(has(log, "rejected weights")) << log;
    for (const char* v : {"policy version 50", "policy version 60", "policy version 70"}) EXPECT_FALSE(has(log, v)) << log;
  }

  // Control: the learner's identity may publish weights, and the agents take them.
  out = swarm.intrude({{"learner", swarm.config(), "learner", 80, "firl/export/*", "matched weights=2 export=0"}});
  EXPECT_TRUE(eventually([&] { return swarm.reached(80, 1); }, 10s)) << slurp(dir + "/watch.log");
  EXPECT_TRUE(has(slurp(swarm.agent_log(0)), "rejected weights version 81")) << slurp(swarm.agent_log(0));
}

namespace {

constexpr uint32_t kSwarmAgents = 2;

// True when a launch's logs show the Fast DDS 2.9 pairing limit (docs/deploy.md, "Known limits"):
// a pair of secure participants that never matched. It shows as a coordinator that gave up on a
// peer (agents missing, the learner's weights or acknowledgements not arriving; its error then
// points to the known limit), an agent still waiting for a neighbour's export or for the weights
// several seconds into a round, or an agent that did not hear its neighbour.
bool unpaired(const std::string& logs) {
  if (has(slurp(logs + "coordinator.log"), "'Known limits'")) return true;
  for (uint32_t i = 0; i < kSwarmAgents; ++i) {
    const std::string log = slurp(logs + "agent_" + std::to_string(i) + ".log");
    if (has(log, "still waiting for exports") || has(log, "still waiting for policy version")) return true;
    std::smatch heard;
    if (std::regex_search(log, heard, std::regex(R"(exports heard ([0-9.]+) per round)")) && std::stod(heard[1]) < 0.5)
      return true;
  }
  return false;
}

}  // namespace

// A process under `root` (itself included) that maps a Fast DDS data-sharing segment, as
// "PID: segment"; "" if none does. Only `root`'s tree: other DDS work on the machine may share.
std::string data_sharing_mapper(pid_t root) {
  std::vector<pid_t> tree = {root};
  for (size_t i = 0; i < tree.size(); ++i)
    for (pid_t child : children_of(tree[i])) tree.push_back(child);
  for (pid_t pid : tree) {
    std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
    for (std::string line; std::getline(maps, line);)
      if (const size_t at = line.find("/fast_datasharing_"); at != std::string::npos)
        return std::to_string(pid) + ": " + line.substr(at);
  }
  return "";
}

TEST(Security, LaunchTrainsASecureSwarm) {
  const std::string dir = run_dir("security_swarm");
  make_pki(dir, kSwarmAgents);
  // One `firl launch` into DIR/OUT; a timeout still stops the swarm (firl stops its children).
  // With DDS-Security no endpoint shares data through /dev/shm (no crypto plugin covers it):
  // no process of the swarm maps a data-sharing segment while it runs.
  std::string shared;
  auto launch_swarm = [&](const std::string& out) {
    const std::string cfg = write_file(
        dir + "/" + out + ".yaml",
        "seed: 21\n"
        "world: {lattice_rows: 1, lattice_cols: 2, phenomena: [{center: [250, 250]}]}\n"
        "episode: {rounds: 25, episodes: 2}\n"
        "agent: {policy: learned, export_deadline_ms: 1000}\n"
        "learner: {batch: 8, buffer: 200, weights_every: 10, deterministic: true}\n"
        "coordinator: {decision_deadline_ms: 10000, discovery_timeout_s: 15, learner_timeout_s: 20}\n"
        "record: {enabled: true, file: run.mcap}\n"
        "launch: {mode: train, out: " + dir + "/" + out + "}\n"
        "dds:\n  security: {enabled: true, dir: " + dir + "/pki}\n");
    launch::Child firl({bin("firl"), "launch", cfg}, {{"FIRL_DOMAIN", "173"}},
                       dir + "/" + out + ".log");
    // Watched while it runs: one that hit the pairing limit is stopped at once (firl stops its
    // children), not left to wait out its deadlines.
    const auto limit = std::chrono::steady_clock::now() + 100s;
    bool ended = false, stuck = false;
    while (!(ended = firl.wait(500ms)) && std::chrono::steady_clock::now() < limit) {
      if ((stuck = unpaired(dir + "/" + out + "/logs/"))) break;
      if (shared.empty()) shared = data_sharing_mapper(firl.pid());
    }
    if (!ended) firl.stop(60s);
    if (!stuck) {
      EXPECT_TRUE(ended) << slurp(dir + "/" + out + ".log");
    }
    return firl.status();
  };
  // A launch that hit the pairing limit is run again (up to five times, each in a fresh run
  // folder); everything below is asserted on the last one. About one launch in four hits it
  // here (6 participants, 15 pairs).
  std::string out;
  int status = -1;
  int pairing_failures = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    out = "run" + std::to_string(attempt);
    status = launch_swarm(out);
    // The same Fast DDS 2.9 gap one endpoint pair at a time: in ~1 of 3 clean-clone CI runs of
    // session 11 the recorder never matched the learner's weights writer, though it matched the
    // learner's graph-step writer in the same participant pair (locally 0 of 16); in one of
    // session 13 it never matched the coordinator's perception writers (perception=0 all run).
    const std::string rec = slurp(dir + "/" + out + "/logs/record.log");
    std::string unmatched;
    for (const char* topic : {"weights", "perception", "export"})
      if (!std::regex_search(rec, std::regex(std::string("matched writers:.* ") + topic + "=[1-9]")))
        unmatched += std::string(unmatched.empty() ? "" : ", ") + topic;
    if (!unpaired(dir + "/" + out + "/logs/") && unmatched.empty()) break;
    ++pairing_failures;
    std::fprintf(stderr, "launch %d: %s never matched (Fast DDS 2.9, docs/deploy.md)\n", attempt,
                 unmatched.empty() ? "a pair of secure participants"
                                   : ("the recorder and the writers of " + unmatched).c_str());
  }
  std::fprintf(stderr, "secure launches: %d hit the pairing limit before one ran\n", pairing_failures);
  const std::string logs = dir + "/" + out + "/logs/";
  ASSERT_EQ(status, 0) << slurp(dir + "/" + out + ".log") << slurp(logs + "coordinator.log") << slurp(logs + "learner.log");
  EXPECT_TRUE(has(slurp(dir + "/" + out + ".log"), "DDS-Security on: 5 identities checked"))
      << slurp(dir + "/" + out + ".log");
  EXPECT_EQ(shared, "") << "a secure swarm's process maps a data-sharing segment";

  // Training happened: two episodes in train_episodes.csv, rounds with learned weights.
  const Rows train = read_csv(dir + "/" + out + "/train_episodes.csv");
  EXPECT_EQ(train.size(), 3u) << slurp(dir + "/" + out + "/train_episodes.csv");
  const Rows steps = read_csv(dir + "/" + out + "/steps.csv");
  ASSERT_EQ(steps.size(), 51u);
  const size_t v = column(steps, "policy_version");
  EXPECT_GE(std::stoi(steps.back().at(v)), 2) << "the agents did not run the learner's newer weights";

  // Each process authenticated as its own identity; every agent installed the learner's weights.
  EXPECT_TRUE(has(slurp(logs + "coordinator.log"), "DDS-Security as coordinator (CN=coordinator,O=firl)"));
  EXPECT_TRUE(has(slurp(logs + "learner.log"), "DDS-Security as learner (CN=learner,O=firl)"));
  for (uint32_t i = 0; i < kSwarmAgents; ++i) {
    const std::string log = slurp(logs + "agent_" + std::to_string(i) + ".log");
    EXPECT_TRUE(has(log, "DDS-Security as agent-" + std::to_string(i) + " (CN=agent-" + std::to_string(i) + ",O=firl)"))
        << log;
    EXPECT_TRUE(has(log, "from the weights topic")) << log;
    // The two are within each other's radio reach here: each hears the other every round.
    std::smatch heard;
    ASSERT_TRUE(std::regex_search(log, heard, std::regex(R"(exports heard ([0-9.]+) per round)"))) << log;
    EXPECT_GT(std::stod(heard[1]), 0.9) << log;
  }
  // The recorder (identity recorder) heard the encrypted topics.
  const std::string rec = slurp(logs + "record.log");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(rec, m, std::regex(R"(firl/weights\s+(\d+))"))) << rec;
  EXPECT_GT(std::stoul(m[1]), 0u) << rec;
  // The per-agent partitions, through the recorder's wildcard grant.
  for (const char* topic : {"perception", "export"}) {
    ASSERT_TRUE(std::regex_search(rec, m, std::regex(std::string("firl/") + topic + R"(\s+(\d+))"))) << rec;
    EXPECT_GT(std::stoul(m[1]), 0u) << topic << "\n" << rec;
  }
}

TEST(Security, MissingOrBadFilesAreNamed) {
  const std::string dir = run_dir("security_bad_files");
  make_pki(dir, 4);
  const Env env = {{"FIRL_DOMAIN", "174"}};
  // One firl-agent with a config; returns its log after it exited with `code`.
  auto agent = [&](const std::string& name, const std::string& security, const std::string& id, int code) {
    const std::string cfg = swarm_config(dir + "/" + name + ".yaml", security);
    launch::Child a({bin("firl-agent"), "--config", cfg, "--id", id}, env, dir + "/" + name + ".log");
    EXPECT_TRUE(a.wait(20s)) << name;
    EXPECT_EQ(a.status(), code) << name << ": " << slurp(dir + "/" + name + ".log");
    return slurp(dir + "/" + name + ".log");
  };
  const std::string pki = dir + "/pki";
  std::string log = agent("no_identity", "dir: " + pki + ", identity: agent-9", "0", 1);
  EXPECT_TRUE(has(log, "the certificate of identity 'agent-9' '" + pki + "/identities/agent-9/cert.pem' does not exist"))
      << log;
  log = agent("foreign_cert", "dir: " + pki + ", certificate: " + dir + "/rogue/foreign/cert.pem, private_key: " + dir +
                                  "/rogue/foreign/key.pem", "0", 1);
  EXPECT_TRUE(has(log, "the certificate '" + dir + "/rogue/foreign/cert.pem' (CN=learner,O=firl) is not accepted by "
                       "the identity CA '" + pki + "/identity_ca.pem'")) << log;
  log = agent("wrong_key", "dir: " + pki + ", private_key: " + pki + "/identities/agent-1/key.pem", "0", 1);
  EXPECT_TRUE(has(log, "the private key '" + pki + "/identities/agent-1/key.pem' does not belong to the certificate '" +
                       pki + "/identities/agent-0/cert.pem'")) << log;
  log = agent("tampered_governance", "dir: " + pki + ", governance: " + dir + "/rogue/bypass_governance.p7s", "0", 1);
  EXPECT_TRUE(has(log, "the governance file '" + dir + "/rogue/bypass_governance.p7s' is not signed by the permissions CA"))
      << log;
  log = agent("plain_permissions", "dir: " + pki + ", permissions: " + pki + "/permissions.xml", "0", 1);
  EXPECT_TRUE(has(log, "the permissions file '" + pki + "/permissions.xml' is not an S/MIME signed document")) << log;
  log = agent("no_grant", "dir: " + pki + ", certificate: " + dir + "/rogue/stranger/cert.pem, private_key: " + dir +
                              "/rogue/stranger/key.pem", "0", 1);
  EXPECT_TRUE(has(log, "the permissions file '" + pki + "/identities/agent-0/permissions.p7s' has no grant for the subject "
                       "'CN=stranger,O=firl'")) << log;
  log = agent("no_dir", "identity: agent-0", "0", 2);
  EXPECT_TRUE(has(log, "no_dir.yaml:5: key 'dir': expected the folder made by scripts/make_security.sh")) << log;

  // firl launch checks every identity first: a 3x3 swarm needs agent-4..8, which this PKI lacks.
  const std::string cfg = write_file(dir + "/swarm9.yaml", "world: {lattice_rows: 3, lattice_cols: 3}\n"
                                                           "agent: {policy: field-following}\n"
                                                           "launch: {mode: eval, out: " + dir + "/run9}\n"
                                                           "dds:\n  security: {enabled: true, dir: " + pki + "}\n");
  launch::Child firl({bin("firl"), "launch", cfg}, env, dir + "/launch9.log");
  ASSERT_TRUE(firl.wait(30s));
  EXPECT_EQ(firl.status(), 1);
  log = slurp(dir + "/launch9.log");
  EXPECT_TRUE(has(log, "'" + pki + "/identities/agent-4/cert.pem' does not exist")) << log;
  EXPECT_FALSE(std::filesystem::exists(dir + "/run9/logs")) << "processes were started";
}
