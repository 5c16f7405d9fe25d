// How the coordinator reaches its agents for one synchronous round, behind one interface: real
// firl-agent processes over DDS, or the agents' own code hosted in-process over the in-memory
// exchange. For the same seed and policy both give the same trajectory.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "agent/exchange.hpp"
#include "agent/resend_schedule.hpp"
#include "config/config.hpp"
#include "dds/endpoint.hpp"
#include "dds/rematch.hpp"
#include "policy/qnet_eigen.hpp"
#include "protocol/messages.hpp"

namespace firl::coordinator {

class SwarmLink {
 public:
  virtual ~SwarmLink() = default;
  // Announces the episode (control message or direct call).
  virtual void start_episode(const Control& c) = 0;
  // Runs one round: delivers the perceptions (index = agent id) and returns each agent's decision
  // for this round, or nothing where it did not arrive before the deadline.
  virtual std::vector<std::optional<Decision>> round(const std::vector<Perception>& perceptions) = 0;
  virtual std::string describe() const = 0;
  // True once every agent can be reached and heard (processes: each agent's perception writer
  // has matched its reader, and the decision reader as many writers as there are agents).
  virtual bool ready() const { return true; }
  // What ready() still waits for, for error messages.
  virtual std::string describe_unready() const { return ""; }
  // This round's exports, index = agent id, where known (trace output). Processes: what the
  // coordinator heard on the export topic; in-process: every agent's.
  virtual std::vector<std::optional<Export>> exports(uint32_t episode, uint32_t round) = 0;
  // Perceptions sent again so far because an agent's decision had not come (processes only).
  virtual uint64_t perceptions_resent() const { return 0; }
  // Makes again the endpoints that should have matched and have not (dds/rematch.hpp), at
  // `now_s` (dds::monotonic_s); returns what it made again ("perception writers of agents 3, 7"),
  // or "".
  virtual std::string remake_unmatched(double now_s) {
    (void)now_s;
    return "";
  }
};

// Real agent processes: perceptions and control out, decisions in.
class DdsSwarmLink : public SwarmLink {
 public:
  // `per_agent_topics` (config::per_agent_topics): each agent's perceptions (and, for traces,
  // exports) on a topic of its own, else in a partition of its own. `control`: the owner's
  // control writer, which it may make again. `rematch_after_s`: remake_unmatched()'s first wait
  // (config::rematch_after_s; 0: never).
  DdsSwarmLink(dds::Participant& p, std::unique_ptr<dds::Writer<Control>>& control, uint32_t num_agents,
               double deadline_ms, bool per_agent_topics = false, double rematch_after_s = 0);
  void start_episode(const Control& c) override;
  std::vector<std::optional<Decision>> round(const std::vector<Perception>& perceptions) override;
  std::string describe() const override { return "processes"; }
  bool ready() const override;
  std::string describe_unready() const override;
  // Decisions that came late (a past round or another coordinator run) or from unknown ids, ignored.
  uint64_t stale() const { return stale_; }
  uint64_t perceptions_resent() const override { return resent_; }
  // A perception writer without its agent's reader, or the decision reader without any writer.
  std::string remake_unmatched(double now_s) override;
  // Starts listening to exports (only for traces: it costs a delivery per agent and round).
  void listen_exports(dds::Participant& p);
  std::vector<std::optional<Export>> exports(uint32_t episode, uint32_t round) override;

 private:
  dds::Participant& participant_;
  std::unique_ptr<dds::Writer<Control>>& control_;
  std::unique_ptr<dds::Writer<Perception>> make_perception_writer(uint32_t agent);
  std::unique_ptr<dds::Reader<Decision>> make_decision_reader();
  std::vector<std::unique_ptr<dds::Writer<Perception>>> perception_;  // one per agent, in its partition or topic
  dds::Signal signal_;
  // Decisions arrive on the DDS listener thread and queue here; the round is woken once, when the
  // last agent's decision of the round it waits for has come (not once per decision), or at its
  // deadline.
  void on_decision(Decision&& d);
  std::mutex inbox_mu_;
  std::vector<Decision> inbox_;
  uint64_t await_run_ = 0;
  uint32_t await_episode_ = 0, await_round_ = 0;
  bool awaiting_ = false;
  std::vector<bool> heard_;  // agents whose decision of the awaited round is in the inbox
  uint32_t heard_count_ = 0;
  std::unique_ptr<dds::Reader<Decision>> decision_;
  uint32_t num_agents_;
  double deadline_ms_;
  bool per_agent_topics_;
  std::vector<dds::Rematch> rm_perception_;  // remake_unmatched()
  dds::Rematch rm_decision_;
  uint64_t stale_ = 0;
  // Perceptions sent again to agents whose decision had not come (agent/resend_schedule.hpp),
  // timed by when the last decision before the round's first repair came (the round's last, if
  // none was needed): what a round takes without loss, whatever the repairs of lossy rounds take.
  static constexpr int kRepairMinMs = 20;
  agent::ResendSchedule repair_{kRepairMinMs, agent::ResendSchedule::kMaxMs};
  std::chrono::steady_clock::time_point last_heard_{};  // the awaited round's last decision before a repair
  bool repairing_ = false;                              // the awaited round has been repaired
  uint64_t resent_ = 0;
  std::unique_ptr<dds::AllAgentsReader<Export>> exports_in_;
  std::map<uint32_t, Export> latest_exports_;
};

// The agents' code in this process, over the in-memory exchange.
class InProcessSwarmLink : public SwarmLink {
 public:
  InProcessSwarmLink(const config::Config& cfg);
  void start_episode(const Control& c) override;
  std::vector<std::optional<Decision>> round(const std::vector<Perception>& perceptions) override;
  std::string describe() const override { return "inproc"; }
  std::vector<std::optional<Export>> exports(uint32_t episode, uint32_t round) override;
  // Gives every agent this network (learned policies only).
  void set_network(const std::shared_ptr<const policy::EigenQNet>& net) { swarm_.set_network(net); }

 private:
  agent::InProcessSwarm swarm_;
};

// Policy for an agent of the given kind (learned starts without a network).
std::unique_ptr<agent::Policy> make_policy(const config::Config& cfg, uint32_t id);

}  // namespace firl::coordinator
