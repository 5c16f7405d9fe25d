// Plain C++ forms of every message firl exchanges. These are what the agent core, the world
// and the learner work with; the DDS layer converts them to and from the IDL-generated types
// (idl/firl.idl), and the in-memory exchange passes them as they are. Keep the two in step.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace firl {

// A 2-D vector in metres (world frame).
struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

// What the radio gives an agent about one neighbour: who, and where relative to the agent.
struct NeighbourSense {
  uint32_t id = 0;
  Vec2 rel;  // x_u - x_v, metres
};

// Coordinator -> agent, once per round: the agent's sensing of the world.
struct Perception {
  uint32_t episode = 0;
  uint32_t round = 0;
  uint64_t run = 0;                     // the coordinator run that sent it (see Control::run)
  uint32_t agent_id = 0;
  Vec2 position;                        // metres
  double zeta = 0.0;                    // phenomenon value at the agent
  std::vector<NeighbourSense> neighbours;  // within communication range, self excluded
  uint32_t min_policy_version = 0;      // deterministic training: decide only with >= this, and
                                        // wait for every neighbour's export (kDeterministicWait)
  // The radio's scope: agents within comm range + the export margin (a superset of neighbours),
  // whose exports this agent listens to. Empty when exports are not scoped. Not used by the
  // aggregate program: it only tells the agent's DDS layer which partitions to subscribe to.
  std::vector<uint32_t> nearby;
  // Who may use this round's export (the agent names them in Export::recipients): the agents
  // within comm range + what two agents close in one round, since the next round's Γ runs on the
  // exports of this one, heard from the next round's neighbours. Empty when exports are not scoped.
  std::vector<uint32_t> audience;
};

// Agent -> neighbours, once per round: the agent's share of the aggregate program.
struct Export {
  uint32_t agent_id = 0;
  uint32_t episode = 0;
  uint32_t round = 0;
  uint64_t run = 0;            // the run of the perception it answers
  Vec2 position;
  double zeta = 0.0;
  bool source = false;
  double distance = 0.0;       // G's distance d (infinity when no source is reachable)
  Vec2 theta;                  // G's vector: from this agent to its nearest source
  std::vector<float> features; // GNN input f_v of this round
  // The agents it is for: the perception's audience (dds/recipient_filter.hpp sends it only to
  // them); empty: for everyone. Set by the agent's DDS layer, not by the aggregate program.
  std::vector<uint32_t> recipients;
};

// Agent -> coordinator, once per round: what the agent does.
struct Decision {
  uint32_t agent_id = 0;
  uint32_t episode = 0;
  uint32_t round = 0;
  uint64_t run = 0;             // the run of the perception it answers
  uint16_t action = 0;          // heading * speeds + speed
  bool explored = false;        // true when the action was drawn by epsilon
  uint32_t policy_version = 0;  // 0: the hand-designed policy, no weights
  std::vector<float> features;  // f_v used for the decision
  std::vector<float> q_values;  // empty for non-learned policies
};

// Coordinator -> learner, once per round: the whole graph after the agents' actions.
// Nodes are agents in id order; edges are directed (src -> dst), self-loops excluded.
struct GraphStep {
  uint32_t episode = 0;
  uint32_t round = 0;
  uint64_t run = 0;                  // the coordinator run (see Control::run)
  bool last = false;                 // last round of the episode
  uint16_t num_nodes = 0;
  uint16_t feature_dim = 0;
  std::vector<float> features;       // [num_nodes * feature_dim], observation G_o at this round
  std::vector<uint16_t> actions;     // [num_nodes], G_a
  std::vector<float> rewards;        // [num_nodes], G_r, computed on the state after the actions
  std::vector<uint16_t> edge_src;    // [num_edges]
  std::vector<uint16_t> edge_dst;    // [num_edges]
  std::vector<uint32_t> policy_versions;  // [num_nodes]
  float coverage = 0.0f;             // after the actions
  float inside = 0.0f;               // agents inside the phenomenon, after the actions
  float mean_reward = 0.0f;
  float epsilon = 0.0f;
};

// One named float32 tensor.
struct Tensor {
  std::string name;
  std::vector<uint32_t> shape;
  std::vector<float> data;
};

// Learner -> agents: a policy's weights. Reliable, transient-local, keep-last 1.
struct WeightsMsg {
  uint32_t version = 0;
  std::string arch;          // "gnn" | "mlp"
  std::string feature_set;   // "firl" | "nofield"
  std::vector<Tensor> tensors;
  uint32_t checksum = 0;     // CRC-32 over names, shapes and data (policy/weights.hpp)
};

enum class ControlKind : uint8_t {
  kEpisodeStart = 0,
  kEpisodeEnd = 1,
  kShutdown = 2,
  kAssignId = 3,   // reply to an agent asking for an id (value = id, text = request token)
};

enum class RunMode : uint8_t { kTrain = 0, kEval = 1, kDeploy = 2 };

// Coordinator -> everyone: episode lifecycle, mode and exploration.
//
// Runs: every start of firl-coordinator draws a fresh non-zero run id, and everything of its
// rounds carries it (control, perceptions, graph steps; agents copy it from the perception into
// their exports and decisions; the learner's acknowledgements name the run they belong to).
// A coordinator that was killed and started again may play episode numbers it has played
// before (from 0 again, or the unfinished episode with --resume), so episode and round cannot
// tell a new coordinator's traffic from the dead one's: the run can. 0 means no run (tools).
struct Control {
  ControlKind kind = ControlKind::kEpisodeStart;
  RunMode mode = RunMode::kTrain;
  uint32_t episode = 0;
  uint64_t run = 0;             // the coordinator run that sent it
  uint32_t num_agents = 0;
  uint64_t seed = 0;
  float epsilon = 0.0f;
  uint32_t value = 0;
  std::string text;
};

enum class Role : uint8_t { kAgent = 0, kCoordinator = 1, kLearner = 2, kTool = 3 };

// Everyone -> everyone, periodically and on progress: who is alive and where it is.
struct Status {
  Role role = Role::kAgent;
  uint32_t id = 0;               // agent id; 0 for singletons
  uint32_t episode = 0;
  uint32_t round = 0;            // last round handled (learner: last graph step trained on)
  uint64_t run = 0;              // agent: the run it is in; learner: run of that graph step;
                                 // coordinator: its own
  uint32_t policy_version = 0;
  uint64_t updates = 0;          // learner: DQN updates done
  float loss = 0.0f;             // learner: last mean loss
  uint32_t rejected = 0;         // malformed inputs rejected so far
  std::string text;              // free form (e.g. an id request token); an agent's heartbeat says
                                 // kLinked once its perception and decision endpoints are matched
};

inline constexpr const char* kLinked = "linked";
// An agent's heartbeat text once linked: kLinked and the participants (GUID prefixes) whose
// perception writer and decision reader it has both matched, "linked 01.0f.78.fd...". A
// coordinator counts an agent linked to it only when its own participant is named: a killed
// coordinator stays matched until its DDS lease (10 s) ends, and a restarted one that took a
// bare "linked" for its own sent round 0 before the agents had matched it (CI, session 19: the
// first 3 rounds held by every agent).
inline std::string linked_text(const std::vector<std::string>& participants) {
  std::string text = kLinked;
  for (const auto& p : participants) text += " " + p;
  return text;
}
inline bool links_to(const std::string& text, const std::string& participant) {
  const std::string head = std::string(kLinked) + " ";
  if (text.rfind(head, 0) != 0 || participant.empty()) return false;
  for (size_t at = head.size(); at < text.size();) {
    size_t end = text.find(' ', at);
    if (end == std::string::npos) end = text.size();
    if (text.compare(at, end - at, participant) == 0) return true;
    at = end + 1;
  }
  return false;
}
// What an agent logs (stderr, its log file under firl launch) when it first links; the launcher
// starts the next batch of agents when every one of the previous batch has (launch/supervisor.cpp).
inline constexpr const char* kLinkedLine = "linked to the coordinator";

// A random non-zero Status.id for a process that is one of a kind (learner, recorder): a
// restarted one is told from its predecessor by it.
inline uint32_t new_instance_id() {
  std::random_device rd;
  uint32_t v = 0;
  while (v == 0) v = rd();
  return v;
}

// A recorder's Status (role kTool) text once it has matched every writer of round 0: the
// coordinator's and each agent's of the swarm in its config. A coordinator started with
// --wait-recorder starts round 0 only after it (so the recording holds the whole run); until
// then the recorder's text says which writers it still waits for.
inline constexpr const char* kRecorderReady = "recorder ready";

// Deterministic training (Perception::min_policy_version > 0) trades speed for repeatability: an
// agent waits this long for its neighbours' exports and for the weights asked for (instead of
// agent.export_deadline_ms), and the coordinator this long beyond its decision deadline, so that
// a loaded machine slows the run down rather than changing it. Seconds.
inline constexpr double kDeterministicWaitS = 30.0;

// Deterministic training, learner side: for each graph step, before training on it (as the step
// arrives, once its replay buffer holds a batch), the learner sends a Status with this text, the
// step's (run, episode, round), and as policy_version the version its updates on that step and the
// episode end will leave. The coordinator starts the next round on it (asking the agents for that
// version), so the updates overlap the next rounds and the trajectory is the same as waiting for
// the "ack" sent after the update. An "ack" can arrive after a later step's "next": the
// coordinator goes by the furthest step it heard of.
inline constexpr const char* kLearnerNext = "next";

}  // namespace firl
