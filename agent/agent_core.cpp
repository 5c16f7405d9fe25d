#include "agent/agent_core.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "agent/field_following.hpp"
#include "agent/firl_program.hpp"
#include "agent/learned_policy.hpp"

namespace firl::agent {

namespace {

bool all_finite(const std::vector<float>& v) {
  return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

// True when every number of the export is usable: d may be +inf (no source) but not NaN or < 0.
bool well_formed_numbers(const Export& e) {
  return vec::finite(e.position) && std::isfinite(e.zeta) && vec::finite(e.theta) &&
         !std::isnan(e.distance) && e.distance >= 0.0 && all_finite(e.features);
}

}  // namespace

AgentCore::AgentCore(uint32_t id, config::AgentConfig agent, config::WorldConfig world,
                     config::FeatureSet features, std::unique_ptr<Policy> policy)
    : id_(id),
      agent_(std::move(agent)),
      world_(std::move(world)),
      features_(features),
      table_(agent_.neighbour_timeout_rounds, agent_.neighbour_timeout_s) {
  set_policy(std::move(policy));
  start_episode(0, 0, static_cast<float>(agent_.epsilon));
}

void AgentCore::start_episode(uint32_t episode, uint64_t seed, float epsilon) {
  episode_ = episode;
  seed_ = seed;
  epsilon_ = epsilon;
  explore_.seed(stream_seed(seed, id_, episode, kExplorationSalt));
  if (auto* r = dynamic_cast<RandomPolicy*>(policy_.get()))
    r->reseed(stream_seed(seed, id_, episode, kRandomPolicySalt));
  table_.clear();
  reps_.clear();
  has_round_ = false;
  in_round_ = false;
  // Held exports of past episodes are void; asynchronous mode stores this episode's at once.
  for (auto it = held_.begin(); it != held_.end();)
    it = it->second.e.episode < episode ? held_.erase(it) : std::next(it);
  if (!synchronous_) release_held(UINT32_MAX, false);
}

bool AgentCore::is_ahead(const Export& e) const {
  if (e.episode > episode_) return true;
  return synchronous_ && (!has_round_ || e.round > perception_.round);
}

void AgentCore::release_held(uint32_t round, bool strictly_before) {
  for (auto it = held_.begin(); it != held_.end();) {
    const Export& e = it->second.e;
    const bool due = e.episode == episode_ && (strictly_before ? e.round < round : e.round <= round);
    if (!due) {
      ++it;
      continue;
    }
    if (!table_.put(e.agent_id, e, e.round, it->second.time_s)) ++rejected_.old_round;
    it = held_.erase(it);
  }
}

Export AgentCore::begin_round(const Perception& p, double now_s) {
  // Check the perception before touching any state.
  if (p.agent_id != id_)
    throw std::invalid_argument("begin_round: perception for agent " + std::to_string(p.agent_id) +
                                ", this is agent " + std::to_string(id_));
  if (p.episode != episode_)
    throw std::invalid_argument("begin_round: perception of episode " + std::to_string(p.episode) +
                                ", current episode " + std::to_string(episode_));
  if (!vec::finite(p.position) || !std::isfinite(p.zeta))
    throw std::invalid_argument("begin_round: non-finite position or zeta in perception");

  // Take in held exports of earlier rounds, forget silent neighbours, then evaluate Γ on the
  // previous round's exports.
  release_held(p.round, true);
  table_.expire(p.round, now_s);
  perception_ = p;
  has_round_ = true;
  Round<Export> r(perception_, table_, reps_);
  const FirlField f = firl_program(r, p.zeta, world_.threshold);
  // Exports of this round that arrived early now count for the next round.
  release_held(p.round, false);

  // This round's export.
  export_ = Export{};
  export_.agent_id = id_;
  export_.episode = episode_;
  export_.round = p.round;
  export_.run = p.run;
  export_.position = p.position;
  export_.zeta = p.zeta;
  export_.source = f.source;
  export_.distance = f.distance;
  export_.theta = f.theta;
  export_.features = make_features(features_, export_, world_);
  in_round_ = true;
  return export_;
}

Decision AgentCore::decide(const std::vector<Export>& neighbour_exports_this_round) {
  if (!in_round_) throw std::logic_error("decide: no begin_round for this round");

  // This round's exports of this round's neighbours, ascending id, first of duplicates.
  std::vector<const Export*> nbrs;
  for (const Export& e : neighbour_exports_this_round) {
    // Asynchronous rounds use the latest export of each neighbour, whatever its round.
    if (e.agent_id == id_ || e.episode != episode_ || (synchronous_ && e.round != perception_.round)) continue;
    if (e.features.size() != kFeatureDim || !all_finite(e.features)) continue;
    const bool sensed = std::any_of(perception_.neighbours.begin(), perception_.neighbours.end(),
                                    [&](const NeighbourSense& s) { return s.id == e.agent_id; });
    if (sensed) nbrs.push_back(&e);
  }
  std::stable_sort(nbrs.begin(), nbrs.end(),
                   [](const Export* a, const Export* b) { return a->agent_id < b->agent_id; });
  nbrs.erase(std::unique(nbrs.begin(), nbrs.end(),
                         [](const Export* a, const Export* b) { return a->agent_id == b->agent_id; }),
             nbrs.end());

  // Greedy choice, then ε-greedy: one uniform draw per decision, one more when exploring.
  const DecisionContext ctx{perception_, export_, nbrs, world_};
  Choice c = policy_->choose(ctx);
  Decision d;
  d.agent_id = id_;
  d.episode = episode_;
  d.round = perception_.round;
  d.run = perception_.run;
  if (explore_.uniform() < epsilon_) {
    d.action = static_cast<uint16_t>(explore_.below(world_.num_actions()));
    d.explored = true;
  } else {
    d.action = c.action;
  }
  d.policy_version = policy_->version();
  d.features = export_.features;
  d.q_values = std::move(c.q_values);
  return d;
}

std::pair<Export, Decision> AgentCore::round(const Perception& p, const std::vector<Export>& exports,
                                             double now_s) {
  Export e = begin_round(p, now_s);
  for (const Export& x : exports) accept_export(x, now_s);
  Decision d = decide(exports);
  return {std::move(e), std::move(d)};
}

bool AgentCore::accept_export(const Export& e, double now_s) {
  if (e.agent_id == id_) {
    ++rejected_.self_sender;
    return false;
  }
  if (e.agent_id >= world_.num_agents()) {
    ++rejected_.unknown_sender;
    return false;
  }
  if (e.episode < episode_ || e.episode > episode_ + 1) {
    ++rejected_.wrong_episode;
    return false;
  }
  if (!well_formed_numbers(e)) {
    ++rejected_.non_finite;
    return false;
  }
  if (e.features.size() != kFeatureDim) {
    ++rejected_.feature_size;
    return false;
  }
  // Early: hold back the newest one per sender.
  if (is_ahead(e)) {
    auto it = held_.find(e.agent_id);
    if (it != held_.end() && (it->second.e.episode > e.episode ||
                              (it->second.e.episode == e.episode && it->second.e.round >= e.round))) {
      ++rejected_.old_round;
      return false;
    }
    held_[e.agent_id] = Held{e, now_s};
    return true;
  }
  // Refuse a round not newer than the stored one, also if a newer one is held back.
  const auto held = held_.find(e.agent_id);
  if ((held != held_.end() && held->second.e.episode == e.episode && held->second.e.round >= e.round) ||
      !table_.put(e.agent_id, e, e.round, now_s)) {
    ++rejected_.old_round;
    return false;
  }
  return true;
}

void AgentCore::set_policy(std::unique_ptr<Policy> policy) {
  if (!policy) throw std::invalid_argument("AgentCore: null policy");
  policy_ = std::move(policy);
  if (auto* r = dynamic_cast<RandomPolicy*>(policy_.get()))
    r->reseed(stream_seed(seed_, id_, episode_, kRandomPolicySalt));
}

LearnedPolicy* AgentCore::learned_policy() { return dynamic_cast<LearnedPolicy*>(policy_.get()); }

}  // namespace firl::agent
