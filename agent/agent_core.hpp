// The agent's logic as a pure step, with no transport and no clock inside: the same object runs
// inside the firl-agent process (over DDS) and inside the coordinator (in-process swarm).
//
// One round has two phases, because the GNN needs the neighbours' features of this round:
//   1. begin_round(perception)  evaluates Γ on the neighbours' exports of the previous round (the
//                               neighbour table) and returns this round's export, features included;
//   2. decide(exports)          picks the action from the policy on this round's neighbour exports,
//                               ε-greedy on top from the agent's own seeded stream.
// Between the two the caller stores the neighbours' new exports with accept_export(); they feed
// the next round's begin_round.
//
// Synchronous mode (the default: training, evaluation, tests) keeps rounds exact whatever the
// arrival order: an export of a round this agent has not begun yet (or of the next episode) is
// held back and enters the table only after this agent's begin_round of that round, so
// begin_round always reads the previous round's exports. A transport may therefore call
// accept_export for every export it hears, as soon as it hears it. Asynchronous mode
// (set_synchronous(false), deployment) stores every export at once: rounds use the latest ones.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "agent/field.hpp"
#include "agent/policy.hpp"
#include "agent/splitmix.hpp"
#include "config/config.hpp"
#include "protocol/messages.hpp"

namespace firl::agent {

class LearnedPolicy;

// Why neighbour exports were refused, counted since construction.
struct Rejections {
  uint32_t self_sender = 0;     // an export claiming to come from this agent
  uint32_t unknown_sender = 0;  // sender id outside the swarm (>= world.num_agents())
  uint32_t non_finite = 0;      // NaN/inf in position, ζ, θ or features; NaN or negative d
  uint32_t feature_size = 0;    // features not of kFeatureDim floats
  uint32_t old_round = 0;       // round not newer than the one stored for that sender
  uint32_t wrong_episode = 0;   // export of a past episode, or beyond the next one
  uint32_t total() const {
    return self_sender + unknown_sender + non_finite + feature_size + old_round + wrong_episode;
  }
};

// Salts of the agent's independent streams (see stream_seed).
inline constexpr uint64_t kExplorationSalt = 0x45505349ULL;  // "EPSI"
inline constexpr uint64_t kRandomPolicySalt = 0x52414E44ULL;  // "RAND"

class AgentCore {
 public:
  // `policy` must not be null (std::invalid_argument).
  AgentCore(uint32_t id, config::AgentConfig agent, config::WorldConfig world,
            config::FeatureSet features, std::unique_ptr<Policy> policy);

  // Starts an episode: clears the neighbour table and the rep state, reseeds the exploration
  // stream from stream_seed(seed, id, episode, kExplorationSalt) (and a RandomPolicy's from
  // kRandomPolicySalt), and sets ε.
  void start_episode(uint32_t episode, uint64_t seed, float epsilon);
  // Forgets every held-back export, of any episode: a new coordinator run has begun and nothing
  // heard in the old one counts (start_episode keeps those of this and the next episode).
  void drop_held() { held_.clear(); }

  // Phase 1: evaluates Γ with the neighbour table and returns this round's export. Neighbours
  // silent for longer than the configured rounds or seconds (as of p.round and now_s) drop out
  // first. Throws std::invalid_argument, changing nothing, when the perception is for another
  // agent or another episode, or its position or ζ is not finite.
  Export begin_round(const Perception& p, double now_s = 0.0);

  // Phase 2: the decision of this round. Uses those of `neighbour_exports_this_round` that come
  // from neighbours in this round's perception, for this episode and round, with well-formed
  // features (others are ignored; the first of duplicates counts). Throws std::logic_error when
  // called before begin_round of the round.
  Decision decide(const std::vector<Export>& neighbour_exports_this_round);

  // Both phases for the in-memory case: begin_round, accept_export of each of `exports` (this
  // round's neighbour exports), decide.
  std::pair<Export, Decision> round(const Perception& p, const std::vector<Export>& exports,
                                    double now_s = 0.0);

  // Stores a neighbour's export for the next round (or holds it back, see synchronous mode).
  // Returns false and counts the reason when it is refused (see Rejections); nothing is stored
  // then. An export of the next episode is held until start_episode of it. Never throws.
  bool accept_export(const Export& e, double now_s = 0.0);

  // Synchronous (default) or asynchronous handling of early exports (see above).
  void set_synchronous(bool synchronous) { synchronous_ = synchronous; }
  bool synchronous() const { return synchronous_; }

  void set_policy(std::unique_ptr<Policy> policy);  // not null (std::invalid_argument)
  Policy& policy() { return *policy_; }
  // The policy as a LearnedPolicy (for weight swaps), or nullptr when it is another kind.
  LearnedPolicy* learned_policy();

  uint32_t id() const { return id_; }
  uint32_t episode() const { return episode_; }
  float epsilon() const { return epsilon_; }
  const Rejections& rejected() const { return rejected_; }
  const NeighbourTable<Export>& table() const { return table_; }
  // This round's export (valid after begin_round).
  const Export& last_export() const { return export_; }
  const config::WorldConfig& world() const { return world_; }

 private:
  uint32_t id_;
  config::AgentConfig agent_;
  config::WorldConfig world_;
  config::FeatureSet features_;
  std::unique_ptr<Policy> policy_;

  uint32_t episode_ = 0;
  uint64_t seed_ = 0;
  float epsilon_ = 0.0f;
  SplitMix64 explore_;
  NeighbourTable<Export> table_;
  RepStore reps_;
  Rejections rejected_;

  // An export held back until this agent reaches its round or episode, with its arrival time.
  struct Held {
    Export e;
    double time_s = 0.0;
  };
  // Moves into the table the held exports of this episode whose round is <= `round` (< when
  // `strictly_before`).
  void release_held(uint32_t round, bool strictly_before);
  // True when `e` must be held back: next episode, or (synchronous) a round not yet begun.
  bool is_ahead(const Export& e) const;

  bool synchronous_ = true;
  std::map<uint32_t, Held> held_;  // by sender id: at most one per agent of the swarm
  bool has_round_ = false;  // a begin_round happened in this episode
  bool in_round_ = false;   // begin_round done, decide pending or done for this round
  Perception perception_;
  Export export_;
};

}  // namespace firl::agent
