// How agents' exports travel, behind one small interface: the DDS exchange (dds/) and the
// in-memory one here. Plus InProcessSwarm: N AgentCores run in synchronous rounds over the
// in-memory exchange, which is what the coordinator's in-process mode calls.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include "agent/agent_core.hpp"
#include "agent/policy.hpp"
#include "config/config.hpp"
#include "protocol/messages.hpp"

namespace firl::policy {
class EigenQNet;
}

namespace firl::agent {

class Exchange {
 public:
  virtual ~Exchange() = default;
  // Makes `e` available to the other agents (replacing the sender's previous export).
  virtual void publish(const Export& e) = 0;
  // The latest published export of each of `ids` that has one, in ascending id order.
  virtual std::vector<Export> collect(const std::vector<uint32_t>& ids) const = 0;
};

// Exports kept in a map by sender: a broadcast medium, every agent can collect every export.
class InMemoryExchange : public Exchange {
 public:
  void publish(const Export& e) override { latest_[e.agent_id] = e; }
  std::vector<Export> collect(const std::vector<uint32_t>& ids) const override;
  void clear() { latest_.clear(); }

 private:
  std::map<uint32_t, Export> latest_;
};

// N agent cores run in synchronous rounds: all begin_round, each export is delivered to its
// audience (the perception's: the agents that may sense its sender next round, as the export
// filter does over DDS), or to every other agent when the perception names none (unless
// audiences are named: set_audiences_named); all decide on their sensed neighbours' exports of
// the round. Each agent's rounds use only the neighbours it senses, so the two deliveries give
// the same rounds when the audience holds every agent that senses the sender in the next round:
// N x audience deliveries a round instead of N². An audience's ids are expected distinct; ids
// of no agent, and the sender's own, are skipped.
class InProcessSwarm {
 public:
  // Makes the policy of agent `id`.
  using PolicyFactory = std::function<std::unique_ptr<Policy>(uint32_t id)>;

  // Agents with ids 0..n-1. Throws std::invalid_argument when n == 0 or the factory gives null.
  InProcessSwarm(uint32_t n, const config::AgentConfig& agent, const config::WorldConfig& world,
                 config::FeatureSet features, const PolicyFactory& make_policy);
  // Given agents; their ids must be distinct (std::invalid_argument).
  explicit InProcessSwarm(std::vector<AgentCore> agents);

  // start_episode on every agent.
  void start_episode(uint32_t episode, uint64_t seed, float epsilon);

  // One synchronous round. perceptions[i] is for agents()[i] (same agent id, else
  // std::invalid_argument before any agent runs). Returns the decisions in agents() order;
  // exports() then holds this round's exports in the same order.
  std::vector<Decision> step(const std::vector<Perception>& perceptions, double now_s = 0.0);

  // True: every perception names its export's audience, and an empty one reaches no agent (an
  // agent with nobody in reach); false (the default): an empty audience reaches every agent.
  void set_audiences_named(bool named) { audiences_named_ = named; }

  // Gives every agent whose policy is a LearnedPolicy this network (std::invalid_argument from
  // LearnedPolicy::set_network when it does not fit).
  void set_network(const std::shared_ptr<const policy::EigenQNet>& net);

  size_t size() const { return agents_.size(); }
  std::vector<AgentCore>& agents() { return agents_; }
  const std::vector<AgentCore>& agents() const { return agents_; }
  const std::vector<Export>& exports() const { return exports_; }
  const InMemoryExchange& exchange() const { return exchange_; }

 private:
  std::vector<AgentCore> agents_;
  std::vector<uint32_t> ids_;  // agents_[i].id()
  std::unordered_map<uint32_t, size_t> index_;  // agent id -> its index in agents_
  bool audiences_named_ = false;
  InMemoryExchange exchange_;
  std::vector<Export> exports_;
};

}  // namespace firl::agent
