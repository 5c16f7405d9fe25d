// Re-derivation: one agent's recorded inputs (its episode starts, perceptions, the neighbours'
// exports, the weights versions it used) fed again into the agent library (agent::AgentCore),
// and its exports and decisions compared with the recorded ones round by round.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "recorder/mcap_reader.hpp"

namespace firl::recorder {

// One round where the re-derived agent did not do what was recorded.
struct Divergence {
  uint32_t episode = 0;
  uint32_t round = 0;
  std::string what;  // e.g. "action 12 recorded, 13 re-derived"
};

struct RederiveReport {
  uint32_t agent = 0;
  uint32_t episodes = 0;
  uint32_t rounds = 0;           // rounds compared (a recorded perception and decision)
  uint32_t missing = 0;          // perceptions without a recorded decision (not compared)
  uint32_t incomplete = 0;       // compared rounds whose neighbour exports the recording lacks
                                 // (differences there are notes, not divergences)
  std::vector<Divergence> divergences;
  std::vector<std::string> notes;  // what could not be checked, and why
};

// Re-derives agent `agent` from `recording` with the world, agent and policy settings of `cfg`
// (agent.policy: field-following, random, or learned with the recorded weights of the version
// each decision names). Throws std::invalid_argument when the recording holds nothing of that
// agent.
RederiveReport rederive(const McapReader& recording, uint32_t agent, const config::Config& cfg);

}  // namespace firl::recorder
