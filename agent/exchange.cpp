#include "agent/exchange.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "agent/learned_policy.hpp"

namespace firl::agent {

std::vector<Export> InMemoryExchange::collect(const std::vector<uint32_t>& ids) const {
  std::vector<uint32_t> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  std::vector<Export> out;
  for (uint32_t id : sorted) {
    auto it = latest_.find(id);
    if (it != latest_.end()) out.push_back(it->second);
  }
  return out;
}

namespace {

std::vector<AgentCore> make_agents(uint32_t n, const config::AgentConfig& agent,
                                   const config::WorldConfig& world, config::FeatureSet features,
                                   const InProcessSwarm::PolicyFactory& make_policy) {
  if (n == 0) throw std::invalid_argument("InProcessSwarm: no agents");
  std::vector<AgentCore> agents;
  agents.reserve(n);
  for (uint32_t id = 0; id < n; ++id) agents.emplace_back(id, agent, world, features, make_policy(id));
  return agents;
}

}  // namespace

InProcessSwarm::InProcessSwarm(uint32_t n, const config::AgentConfig& agent,
                               const config::WorldConfig& world, config::FeatureSet features,
                               const PolicyFactory& make_policy)
    : InProcessSwarm(make_agents(n, agent, world, features, make_policy)) {}

InProcessSwarm::InProcessSwarm(std::vector<AgentCore> agents) : agents_(std::move(agents)) {
  for (size_t i = 0; i < agents_.size(); ++i) {
    ids_.push_back(agents_[i].id());
    if (!index_.emplace(agents_[i].id(), i).second) throw std::invalid_argument("InProcessSwarm: duplicate agent ids");
  }
}

void InProcessSwarm::start_episode(uint32_t episode, uint64_t seed, float epsilon) {
  exchange_.clear();
  exports_.clear();
  for (AgentCore& a : agents_) a.start_episode(episode, seed, epsilon);
}

std::vector<Decision> InProcessSwarm::step(const std::vector<Perception>& perceptions, double now_s) {
  if (perceptions.size() != agents_.size())
    throw std::invalid_argument("InProcessSwarm::step: " + std::to_string(perceptions.size()) +
                                " perceptions for " + std::to_string(agents_.size()) + " agents");
  for (size_t i = 0; i < agents_.size(); ++i)
    if (perceptions[i].agent_id != ids_[i])
      throw std::invalid_argument("InProcessSwarm::step: perception " + std::to_string(i) +
                                  " is for agent " + std::to_string(perceptions[i].agent_id) +
                                  ", expected " + std::to_string(ids_[i]));

  // Phase 1: every agent computes its export from the previous round's table and publishes it.
  exchange_.clear();
  exports_.clear();
  exports_.reserve(agents_.size());
  for (size_t i = 0; i < agents_.size(); ++i) {
    exports_.push_back(agents_[i].begin_round(perceptions[i], now_s));
    exchange_.publish(exports_.back());
  }

  // Delivery (kept for the next round): each export to its audience, or to every other agent
  // when it names none and audiences are not named. An export touches only its sender's entry
  // of each table, so the order of senders does not matter.
  for (size_t j = 0; j < exports_.size(); ++j) {
    const Export& e = exports_[j];
    const std::vector<uint32_t>& audience = perceptions[j].audience;
    if (audience.empty() && !audiences_named_) {
      for (AgentCore& a : agents_)
        if (a.id() != e.agent_id) a.accept_export(e, now_s);
      continue;
    }
    for (uint32_t id : audience) {
      const auto it = index_.find(id);
      if (it != index_.end() && id != e.agent_id) agents_[it->second].accept_export(e, now_s);
    }
  }

  // Phase 2: every agent decides on its sensed neighbours' exports of this round.
  std::vector<Decision> decisions;
  decisions.reserve(agents_.size());
  for (size_t i = 0; i < agents_.size(); ++i) {
    std::vector<uint32_t> nbr_ids;
    for (const NeighbourSense& s : perceptions[i].neighbours) nbr_ids.push_back(s.id);
    decisions.push_back(agents_[i].decide(exchange_.collect(nbr_ids)));
  }
  return decisions;
}

void InProcessSwarm::set_network(const std::shared_ptr<const policy::EigenQNet>& net) {
  for (AgentCore& a : agents_)
    if (LearnedPolicy* p = a.learned_policy()) p->set_network(net);
}

}  // namespace firl::agent
