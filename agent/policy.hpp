// The decision step's interface: a policy maps what an agent knows this round to an action.
// Implementations: the hand-designed field-following policy (agent/field_following.hpp), the
// learned Q-network (agent/learned_policy.hpp) and a uniform random one. Exploration (epsilon)
// is applied by the agent core on top of any policy.
#pragma once

#include <cstdint>
#include <vector>

#include "config/config.hpp"
#include "protocol/messages.hpp"

namespace firl::agent {

// Everything a policy may look at: this round's perception, the agent's own export of this
// round, and the exports of this round from its current neighbours (sorted by id; a neighbour
// whose export did not arrive is absent).
struct DecisionContext {
  const Perception& perception;
  const Export& self;
  const std::vector<const Export*>& neighbours;
  const config::WorldConfig& world;
};

struct Choice {
  uint16_t action = 0;
  std::vector<float> q_values;  // empty for policies without Q-values
};

class Policy {
 public:
  virtual ~Policy() = default;
  // The greedy choice for this round.
  virtual Choice choose(const DecisionContext& ctx) = 0;
  // Version of the weights in use (0 for policies without weights).
  virtual uint32_t version() const = 0;
};

// Action index of a heading index and a speed index: heading * speeds + speed.
inline uint16_t action_index(uint32_t heading, uint32_t speed, uint32_t num_speeds) {
  return static_cast<uint16_t>(heading * num_speeds + speed);
}

}  // namespace firl::agent
