// Test tool: a rogue or helper participant on a test's domain (FIRL_DOMAIN), for the
// multi-process tests of firl-agent and the swarm.
//
//   dds_inject attack N [TIMEOUT_S]
//       Waits until the N agents (ids 0..N-1) report Status, then publishes malformed weights:
//       version 1000 with a wrong checksum, then version 1001 with a wrong tensor shape (valid
//       checksum), each once every agent counted the previous one. Prints "weights injected".
//       Then, for every real export it hears (agent j, episode e, round r), publishes bad copies:
//       NaN features, 5 features instead of 3, sender id 999; and once per round a replay of
//       every agent's export of round r-2 (an old round; to agent j itself its own id: "sender =
//       self"). After the coordinator's shutdown it listens 2 s more for the agents' last
//       heartbeats and prints per agent "agent I rejected R version V" (R the maximum reported),
//       the set of policy versions seen in decisions, and what it injected. Exits 0, or 1 on
//       timeout.
//   dds_inject weights VERSION N [TIMEOUT_S]
//       Publishes valid random weights of VERSION (reliable, transient-local) and prints
//       "published t_ns=T". Prints for each agent "first_status id=I version=V t_ns=T" and
//       "version_status id=I version=VERSION t_ns=T" (steady clock, comparable across
//       processes on this host). Exits 0 once N agents reported VERSION, 1 on timeout.
//   dds_inject wait-round R [TIMEOUT_S [AGENTS]]  (AGENTS: say when that many decision writers matched)
//       Exits 0 as soon as it hears a decision of round >= R (prints "round R seen"), 1 on timeout.
//   dds_inject wait-learner E R [TIMEOUT_S [PID SIGNAL]]
//       Exits 0 as soon as the learner's Status says it trained on (episode E, round >= R) or any
//       later episode (prints "learner at episode E round R"), 1 on timeout; prints "heard the
//       learner" at its first Status of the learner (tests start the coordinator after it).
//       With PID and SIGNAL, sends SIGNAL to PID at that moment (before this process's own DDS
//       teardown, which takes longer than many rounds of a short training).
//   dds_inject watch SECONDS
//       Prints every agent Status it hears, "status id=I version=V rejected=R", for SECONDS.
//   dds_inject intrude VERSION SECONDS [EXPORT_PARTITION]
//       Tries to reach the agents: creates a weights writer and an export writer in
//       EXPORT_PARTITION (default firl/export/*, every agent's; prints "writer TOPIC created", or
//       "writer TOPIC refused: WHY" when DDS-Security's permissions forbid it), and every 200 ms
//       for SECONDS publishes valid weights of VERSION (waiting up to 150 ms for their
//       acknowledgement), weights of VERSION+1 with a wrong checksum, and exports with NaN features claiming ids 0..3 (agents count the last two as
//       rejected). Ends with "matched weights=M export=E" (the most readers matched at once) and
//       "sent weights=W export=E". Exits 0.
//   dds_inject starve ID SECONDS
//       Plays a coordinator that never sends agent ID a perception: announces episode 0 of a run
//       (control, transient-local) and holds a perception writer on agent ID's topic
//       (dds.scope_by topic) for SECONDS. Prints "matched" each time a reader matches that writer
//       after none did, and at the end "matches=M" (agent/agent_node.cpp makes its participant
//       again when starved so, and its new reader matches anew). Exits 0.
//   dds_inject lonely ID SECONDS NEARBY...
//       The same coordinator, which also sends agent ID a perception every 100 ms (episode 0,
//       rounds from 0, no neighbours) whose radio scope names the agents NEARBY, none of which
//       exists: the agent's export readers of them never match. Ends with "matches=M
//       perceptions=P decisions=D since_last_match=S" (S: decisions heard since the perception
//       writer last matched anew; agent/agent_node.cpp makes its participant again when the
//       readers of two neighbours, made again, still have not matched). Exits 0.
//   dds_inject heartbeat ID TEXT SECONDS
//       Plays agent ID linked the way agents built before they named their coordinator were: holds
//       a perception reader in agent ID's partition and a decision writer (so a coordinator's
//       endpoints match), and every 0.5 s for SECONDS publishes agent ID's Status with TEXT
//       (e.g. a bare "linked"). Prints "heartbeats=H". Exits 0.
//
// The participant uses the dds section of the config in FIRL_INJECT_CONFIG when set (DDS-Security
// among it, as the identity in FIRL_IDENTITY), else the local profile without security.
#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "policy_fixture.hpp"
#include "config/config.hpp"
#include "dds/endpoint.hpp"
#include "policy/policy_weights.hpp"

using namespace firl;
using Clock = std::chrono::steady_clock;

namespace {

long long now_ns() {
  return static_cast<long long>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count());
}

void say(const std::string& s) {
  std::printf("%s\n", s.c_str());
  std::fflush(stdout);
}

// Valid random weights of the default FIRL network (gnn/firl, 3 -> 256 -> 256 -> 54).
policy::Weights random_weights(uint32_t version, uint32_t seed) { return firl::testing::random_weights(version, seed, 0.2f); }

config::DdsConfig dds_config() {
  if (const char* file = std::getenv("FIRL_INJECT_CONFIG"); file && *file) return config::load_file(file).dds;
  config::DdsConfig cfg;
  cfg.profile = config::Profile::kLocal;  // UDP on 127.0.0.1; domain from FIRL_DOMAIN
  return cfg;
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

int attack(uint32_t n, double timeout_s) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  firl::dds::Signal signal;
  firl::dds::Reader<Status> status_in(p, &signal);
  firl::dds::Reader<Control> control_in(p, &signal);
  firl::dds::Reader<Export> export_in(p, &signal, nullptr, 100000, firl::dds::kAllExports);
  firl::dds::Reader<Decision> decision_in(p, &signal);
  // A wildcard partition: this writer reaches every agent that listens to any agent's exports.
  firl::dds::Writer<Export> export_out(p, firl::dds::kAllExports);
  firl::dds::Writer<WeightsMsg> weights_out(p);
  const auto t0 = Clock::now();

  std::map<uint32_t, Status> agents;     // newest status per agent
  std::map<uint32_t, uint32_t> max_rejected;
  std::map<uint32_t, uint64_t> statuses;  // heard per agent
  std::set<uint32_t> decision_versions;
  uint64_t decisions = 0;
  bool shutdown = false;
  Clock::time_point shutdown_at{};

  // Real exports: the first arrival of each (agent, episode, round) with a valid body.
  std::map<uint32_t, std::map<std::pair<uint32_t, uint32_t>, Export>> real;  // agent -> (ep, round) -> export
  std::set<std::pair<uint32_t, uint32_t>> rounds_done;                       // (ep, round) with replays sent
  uint64_t injected = 0, injected_rounds = 0;
  // Pace of the episode: the longest gap between the first exports of consecutive rounds.
  std::pair<uint32_t, uint32_t> last_key{0, 0};
  Clock::time_point last_key_at{};
  double slowest = 0.0;
  uint32_t slowest_round = 0;

  enum class Stage { kWaitAgents, kChecksum, kShape, kExports } stage = Stage::kWaitAgents;
  auto all_rejected_at_least = [&](uint32_t k) {
    if (agents.size() < n) return false;
    for (uint32_t i = 0; i < n; ++i)
      if (!agents.count(i) || agents[i].rejected < k) return false;
    return true;
  };

  while (true) {
    signal.wait_for(std::chrono::milliseconds(50));
    std::vector<Status> ss;
    status_in.take(ss);
    for (auto& s : ss) {
      if (s.role != Role::kAgent || s.id >= n) continue;
      max_rejected[s.id] = std::max(max_rejected[s.id], s.rejected);
      ++statuses[s.id];
      agents[s.id] = s;
    }
    std::vector<Control> cs;
    control_in.take(cs);
    for (auto& c : cs)
      if (c.kind == ControlKind::kShutdown && !shutdown) {
        shutdown = true;
        shutdown_at = Clock::now();
      }
    std::vector<Decision> ds;
    decision_in.take(ds);
    for (auto& d : ds) {
      decision_versions.insert(d.policy_version);
      ++decisions;
    }

    // Malformed weights, one kind at a time, each once every agent has counted the previous one.
    if (stage == Stage::kWaitAgents && agents.size() >= n) {
      say("agents seen " + std::to_string(agents.size()));
      WeightsMsg m = policy::to_message(random_weights(1000, 11));
      m.checksum ^= 0x5a5a5a5au;
      weights_out.write(m);
      stage = Stage::kChecksum;
    } else if (stage == Stage::kChecksum && all_rejected_at_least(1)) {
      WeightsMsg m = policy::to_message(random_weights(1001, 12));
      for (auto& t : m.tensors)
        if (t.name == "l2.bias") {  // 53 actions instead of 54, with a matching checksum
          t.shape = {53};
          t.data.resize(53);
        }
      m.checksum = policy::checksum(m);
      weights_out.write(m);
      stage = Stage::kShape;
    } else if (stage == Stage::kShape && all_rejected_at_least(2)) {
      say("weights injected");
      stage = Stage::kExports;
    }

    std::vector<Export> es;
    export_in.take(es);
    for (auto& e : es) {
      if (stage != Stage::kExports) continue;
      // Only the real ones: known sender, well formed, first of their (episode, round).
      if (e.agent_id >= n || e.features.size() != 3 || !std::isfinite(e.features[0]) ||
          !std::isfinite(e.features[1]) || !std::isfinite(e.features[2]))
        continue;
      const auto key = std::make_pair(e.episode, e.round);
      auto& mine = real[e.agent_id];
      if (mine.count(key)) continue;
      mine[key] = e;

      Export nan_copy = e;  // same sender, episode and round, NaN features
      nan_copy.features = {std::numeric_limits<float>::quiet_NaN(), 0.0f, e.features[2]};
      export_out.write(nan_copy);
      Export size_copy = e;  // same sender, episode and round, 5 features
      size_copy.features = {0.1f, 0.2f, 0.3f, 0.4f, 0.5f};
      export_out.write(size_copy);
      Export stranger = e;  // a sender outside the swarm
      stranger.agent_id = 999;
      export_out.write(stranger);
      injected += 3;

      if (key > last_key || last_key_at == Clock::time_point{}) {
        if (last_key_at != Clock::time_point{} && seconds_since(last_key_at) > slowest) {
          slowest = seconds_since(last_key_at);
          slowest_round = e.round;
        }
        last_key = key;
        last_key_at = Clock::now();
      }
      if (e.round >= 2 && !rounds_done.count(key)) {
        rounds_done.insert(key);
        ++injected_rounds;
        // Replays of round r-2: an old round for the others, the agent's own id for itself.
        for (auto& [id, hist] : real) {
          auto old = hist.find(std::make_pair(e.episode, e.round - 2));
          if (old == hist.end()) continue;
          export_out.write(old->second);
          ++injected;
        }
      }
    }

    if (shutdown && seconds_since(shutdown_at) > 2.0) break;
    if (seconds_since(t0) > timeout_s) {
      say("timeout after " + std::to_string(timeout_s) + " s (stage " + std::to_string(static_cast<int>(stage)) + ")");
      return 1;
    }
  }
  for (uint32_t i = 0; i < n; ++i)
    say("agent " + std::to_string(i) + " rejected " + std::to_string(max_rejected[i]) + " version " +
        std::to_string(agents.count(i) ? agents[i].policy_version : 0) + " statuses " +
        std::to_string(statuses[i]));
  std::string vs;
  for (uint32_t v : decision_versions) vs += (vs.empty() ? "" : ",") + std::to_string(v);
  say("decisions " + std::to_string(decisions) + " versions " + vs);
  say("injected exports " + std::to_string(injected) + " replay_rounds " + std::to_string(injected_rounds));
  say("slowest round " + std::to_string(slowest_round) + " began " + std::to_string(slowest) + " s after the previous");
  return 0;
}

int weights(uint32_t version, uint32_t n, double timeout_s) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  firl::dds::Signal signal;
  firl::dds::Reader<Status> status_in(p, &signal);
  firl::dds::Writer<WeightsMsg> weights_out(p);
  weights_out.write(policy::to_message(random_weights(version, 5)));
  say("published t_ns=" + std::to_string(now_ns()));
  const auto t0 = Clock::now();
  std::set<uint32_t> first, done;
  while (done.size() < n) {
    signal.wait_for(std::chrono::milliseconds(20));
    std::vector<Status> ss;
    status_in.take(ss);
    const long long t = now_ns();  // statuses queue on arrival; this wakes within microseconds
    for (auto& s : ss) {
      if (s.role != Role::kAgent || s.id == 0xFFFFFFFFu) continue;
      if (first.insert(s.id).second)
        say("first_status id=" + std::to_string(s.id) + " version=" + std::to_string(s.policy_version) +
            " t_ns=" + std::to_string(t));
      if (s.policy_version == version && done.insert(s.id).second)
        say("version_status id=" + std::to_string(s.id) + " version=" + std::to_string(version) +
            " t_ns=" + std::to_string(t));
    }
    if (seconds_since(t0) > timeout_s) {
      say("timeout");
      return 1;
    }
  }
  return 0;
}

int wait_round(uint32_t round, uint32_t agents, double timeout_s) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  firl::dds::Signal signal;
  firl::dds::Reader<Decision> decision_in(p, &signal);
  const auto t0 = Clock::now();
  bool matched = agents == 0;
  while (seconds_since(t0) < timeout_s) {
    signal.wait_for(std::chrono::milliseconds(20));
    // Tests start the coordinator after this line: a watch that matched late could miss the run.
    if (!matched && decision_in.matched() >= static_cast<int>(agents)) {
      matched = true;
      say("matched " + std::to_string(agents) + " decision writers");
    }
    std::vector<Decision> ds;
    decision_in.take(ds);
    for (auto& d : ds)
      if (d.round >= round) {
        say("round " + std::to_string(d.round) + " seen");
        return 0;
      }
  }
  say("timeout");
  return 1;
}

int wait_learner(uint32_t episode, uint32_t round, double timeout_s, pid_t pid = 0, int sig = 0) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  firl::dds::Signal signal;
  firl::dds::Reader<Status> status_in(p, &signal);
  const auto t0 = Clock::now();
  bool heard = false;
  while (seconds_since(t0) < timeout_s) {
    signal.wait_for(std::chrono::milliseconds(20));
    std::vector<Status> ss;
    status_in.take(ss);
    for (auto& s : ss) {
      // Tests start the coordinator only after this line: a watch that matched the learner late
      // could miss the whole (short) training.
      if (s.role == Role::kLearner && !heard) {
        heard = true;
        say("heard the learner");
      }
      if (s.role == Role::kLearner && s.text == "ack" &&
          (s.episode > episode || (s.episode == episode && s.round >= round))) {
        if (pid > 0 && ::kill(pid, sig) != 0) say("cannot signal pid " + std::to_string(pid));
        say("learner at episode " + std::to_string(s.episode) + " round " + std::to_string(s.round) + " updates " +
            std::to_string(s.updates));
        return 0;
      }
    }
  }
  say("timeout");
  return 1;
}

int watch(double seconds) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  say("watching (" + p.describe() + ")");
  firl::dds::Signal signal;
  firl::dds::Reader<Status> status_in(p, &signal);
  const auto t0 = Clock::now();
  while (seconds_since(t0) < seconds) {
    signal.wait_for(std::chrono::milliseconds(100));
    std::vector<Status> ss;
    status_in.take(ss);
    for (const auto& s : ss)
      if (s.role == Role::kAgent && s.id != 0xFFFFFFFFu)
        say("status id=" + std::to_string(s.id) + " version=" + std::to_string(s.policy_version) +
            " rejected=" + std::to_string(s.rejected));
  }
  return 0;
}

// A writer of topic M, or none when DDS (its security permissions) refuses to create one.
template <class M>
std::unique_ptr<firl::dds::Writer<M>> try_writer(firl::dds::Participant& p, const std::string& partition = "") {
  const std::string topic = firl::dds::TopicTraits<M>::kName;
  try {
    auto w = std::make_unique<firl::dds::Writer<M>>(p, partition);
    say("writer " + topic + " created");
    return w;
  } catch (const firl::dds::DdsError& e) {
    say("writer " + topic + " refused: " + e.what());
    return nullptr;
  }
}

// starve (no `nearby`) and lonely (perceptions naming `nearby`, every 100 ms).
int starve(uint32_t id, double seconds, const std::vector<uint32_t>* nearby = nullptr) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  say((nearby ? "playing the coordinator of agent " : "starving agent ") + std::to_string(id) + " (" + p.describe() +
      ")");
  firl::dds::Writer<Control> control_out(p);
  firl::dds::Writer<Perception> perception_out(p, "", firl::dds::agent_topic<Perception>(id),
                                               firl::dds::Delivery::kTransport);
  firl::dds::Reader<Decision> decision_in(p);
  firl::dds::Reader<Status> status_in(p);
  Control start;
  start.kind = ControlKind::kEpisodeStart;
  start.mode = RunMode::kEval;
  start.run = 0x5157a2e;
  start.episode = 0;
  start.seed = 1;
  control_out.write(start);
  int matches = 0;
  bool was = false;
  uint32_t round = 0;
  size_t decisions = 0, since_match = 0;  // decisions in all, and since the last new match
  const auto t0 = Clock::now();
  auto next = t0;
  while (seconds_since(t0) < seconds) {
    const bool now = perception_out.matched() > 0;
    if (now && !was) {
      ++matches;
      since_match = 0;
      say("matched after " + std::to_string(seconds_since(t0)) + " s");
    }
    was = now;
    if (nearby && now && Clock::now() >= next) {
      Perception q;
      q.episode = 0;
      q.round = round++;
      q.run = start.run;
      q.agent_id = id;
      q.nearby = *nearby;
      perception_out.write(q);
      next = Clock::now() + std::chrono::milliseconds(100);
    }
    std::vector<Decision> ds;
    decision_in.take(ds);
    decisions += ds.size();
    since_match += ds.size();
    std::this_thread::sleep_for(std::chrono::milliseconds(nearby ? 10 : 50));
  }
  say("matches=" + std::to_string(matches) + (nearby ? " perceptions=" + std::to_string(round) +
                                                       " decisions=" + std::to_string(decisions) +
                                                       " since_last_match=" + std::to_string(since_match)
                                                 : std::string()));
  return 0;
}

int heartbeat(uint32_t id, const std::string& text, double seconds) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  say("heartbeats of agent " + std::to_string(id) + " saying '" + text + "' (" + p.describe() + ")");
  firl::dds::Reader<Perception> perception_in(p, nullptr, nullptr, 1000, firl::dds::perception_partition(id), "",
                                              firl::dds::Delivery::kTransport);
  firl::dds::Writer<Decision> decision_out(p);
  firl::dds::Writer<Status> status_out(p);
  int sent = 0;
  const auto t0 = Clock::now();
  while (seconds_since(t0) < seconds) {
    Status s;
    s.role = Role::kAgent;
    s.id = id;
    s.text = text;
    sent += status_out.write(s) ? 1 : 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  say("heartbeats=" + std::to_string(sent));
  return 0;
}

int intrude(uint32_t version, double seconds, const std::string& export_partition) {
  firl::dds::Participant p(dds_config(), "dds_inject");
  say("intruding (" + p.describe() + "), exports in partition " + export_partition);
  auto weights_out = try_writer<WeightsMsg>(p);
  auto export_out = try_writer<Export>(p, export_partition);
  uint64_t sent_weights = 0, sent_exports = 0;
  int matched_weights = 0, matched_exports = 0;
  const WeightsMsg good = policy::to_message(random_weights(version, 5));
  WeightsMsg bad = policy::to_message(random_weights(version + 1, 6));
  bad.checksum ^= 0x5a5a5a5au;
  const auto t0 = Clock::now();
  while (seconds_since(t0) < seconds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    // Both each time (the writer keeps only its last sample for readers that match late); the
    // good one acknowledged first, or the bad one may replace it before it is sent.
    if (weights_out) {
      if (weights_out->write(good)) ++sent_weights;
      weights_out->wait_acked(0.15);
      if (weights_out->write(bad)) ++sent_weights;
      matched_weights = std::max(matched_weights, weights_out->matched());
    }
    if (export_out) {
      for (uint32_t id = 0; id < 4; ++id) {
        Export e;
        e.agent_id = id;
        e.features = {std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.5f};
        if (export_out->write(e)) ++sent_exports;
      }
      matched_exports = std::max(matched_exports, export_out->matched());
    }
  }
  say("matched weights=" + std::to_string(matched_weights) + " export=" + std::to_string(matched_exports));
  say("sent weights=" + std::to_string(sent_weights) + " export=" + std::to_string(sent_exports));
  if (weights_out) weights_out->wait_acked(2.0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  try {
    if (mode == "attack" && (argc == 3 || argc == 4))
      return attack(static_cast<uint32_t>(std::atoi(argv[2])), argc == 4 ? std::atof(argv[3]) : 60.0);
    if (mode == "weights" && (argc == 4 || argc == 5))
      return weights(static_cast<uint32_t>(std::atoi(argv[2])), static_cast<uint32_t>(std::atoi(argv[3])),
                     argc == 5 ? std::atof(argv[4]) : 30.0);
    if (mode == "wait-round" && argc >= 3 && argc <= 5)
      return wait_round(static_cast<uint32_t>(std::atoi(argv[2])), argc == 5 ? static_cast<uint32_t>(std::atoi(argv[4])) : 0,
                        argc >= 4 ? std::atof(argv[3]) : 60.0);
    if (mode == "wait-learner" && (argc == 4 || argc == 5 || argc == 7))
      return wait_learner(static_cast<uint32_t>(std::atoi(argv[2])), static_cast<uint32_t>(std::atoi(argv[3])),
                          argc >= 5 ? std::atof(argv[4]) : 60.0, argc == 7 ? static_cast<pid_t>(std::atol(argv[5])) : 0,
                          argc == 7 ? std::atoi(argv[6]) : 0);
    if (mode == "watch" && argc == 3) return watch(std::atof(argv[2]));
    if (mode == "starve" && argc == 4) return starve(static_cast<uint32_t>(std::atoi(argv[2])), std::atof(argv[3]));
    if (mode == "lonely" && argc >= 5) {
      std::vector<uint32_t> nearby;
      for (int i = 4; i < argc; ++i) nearby.push_back(static_cast<uint32_t>(std::atoi(argv[i])));
      return starve(static_cast<uint32_t>(std::atoi(argv[2])), std::atof(argv[3]), &nearby);
    }
    if (mode == "heartbeat" && argc == 5)
      return heartbeat(static_cast<uint32_t>(std::atoi(argv[2])), argv[3], std::atof(argv[4]));
    if (mode == "intrude" && (argc == 4 || argc == 5))
      return intrude(static_cast<uint32_t>(std::atoi(argv[2])), std::atof(argv[3]),
                     argc == 5 ? argv[4] : firl::dds::kAllExports);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_inject: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr,
               "usage: dds_inject attack N [TIMEOUT_S] | weights VERSION N [TIMEOUT_S] | wait-round R [TIMEOUT_S [AGENTS]] | "
               "wait-learner E R [TIMEOUT_S [PID SIGNAL]] | watch SECONDS | intrude VERSION SECONDS [EXPORT_PARTITION] | "
               "starve ID SECONDS | lonely ID SECONDS NEARBY... | heartbeat ID TEXT SECONDS\n");
  return 2;
}
