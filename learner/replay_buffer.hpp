// Replay memory of the learner: graph transitions (G_o, G_a, G_r, G'_o) paired from consecutive
// GraphStep messages, per-agent transitions for the MLP baseline, fixed-capacity ring buffers
// with seeded uniform sampling, and binary save/load for checkpoints. Torch-free.
//
// Pairing (TransitionAssembler): GraphStep t carries the observation features_t and edges_t the
// agents saw at round t, the actions_t they took and the rewards_t computed after those actions.
// The next observation is the next step's features. So, for two consecutive steps of the same
// episode (round t+1 == round t + 1, same node count and feature size),
//     transition t = (features_t, edges_t, actions_t, rewards_t, features_{t+1}, edges_{t+1}).
// A step with last = true has no successor and produces no transition of its own (an episode of
// R rounds gives R - 1 transitions); targets bootstrap through it since episodes end by time limit
// only (no terminal flag). A gap in rounds, a new episode or a change of graph size drops the
// pending step without a transition.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "learner/graph.hpp"
#include "protocol/messages.hpp"

namespace firl::learner {

struct GraphTransition {
  uint32_t episode = 0;
  uint32_t round = 0;                 // round t of the observation
  uint32_t num_nodes = 0;
  uint32_t feature_dim = 0;
  std::vector<float> features;        // [n * d] features_t
  std::vector<uint16_t> src, dst;     // edges_t
  std::vector<uint16_t> actions;      // [n] actions_t
  std::vector<float> rewards;         // [n] rewards_t
  std::vector<float> next_features;   // [n * d] features_{t+1}
  std::vector<uint16_t> next_src, next_dst;  // edges_{t+1}
  // Cache of max_a' Q_target(G'_o) per node, valid while target_stamp equals the trainer's
  // target-network generation (0: never computed). Exact: both inputs are fixed until a sync.
  std::vector<float> target_max;
  uint64_t target_stamp = 0;

  GraphRef obs() const { return {num_nodes, feature_dim, features.data(), src.data(), dst.data(), src.size()}; }
  GraphRef next_obs() const {
    return {num_nodes, feature_dim, next_features.data(), next_src.data(), next_dst.data(), next_src.size()};
  }
};

// One agent's transition for the MLP baseline (the node alone, neighbours ignored).
struct AgentTransition {
  std::vector<float> features;       // [d]
  uint16_t action = 0;
  float reward = 0.0f;
  std::vector<float> next_features;  // [d]
};

// Throws std::invalid_argument saying what is inconsistent: array sizes against num_nodes and
// feature_dim, edges naming nodes outside the graph or self loops, actions >= num_actions,
// non-finite features or rewards.
void check_graph_step(const GraphStep& step, uint32_t num_actions);

// Pairs consecutive GraphSteps into transitions (see the top of this file).
class TransitionAssembler {
 public:
  explicit TransitionAssembler(uint32_t num_actions) : num_actions_(num_actions) {}
  // Checks the step (throws std::invalid_argument, keeping the previous state) and returns the
  // transition it completes, if any.
  std::optional<GraphTransition> push(const GraphStep& step);
  bool has_pending() const { return pending_.has_value(); }
  void reset() { pending_.reset(); }

  void save(std::ostream& out) const;
  void load(std::istream& in);  // throws std::runtime_error on a malformed stream

 private:
  uint32_t num_actions_;
  std::optional<GraphStep> pending_;
};

// Splits a graph transition into its nodes' per-agent transitions.
std::vector<AgentTransition> per_agent(const GraphTransition& t);

// Fixed-capacity ring buffer; the oldest entry is overwritten when full.
template <typename T>
class RingBuffer {
 public:
  explicit RingBuffer(size_t capacity);
  void add(T item);
  size_t size() const { return items_.size(); }
  size_t capacity() const { return capacity_; }
  T& at(size_t i) { return items_.at(i); }
  const T& at(size_t i) const { return items_.at(i); }
  // `count` distinct indices drawn uniformly (without replacement) from [0, size()), in draw
  // order. Throws std::logic_error if count > size().
  std::vector<size_t> sample(size_t count, std::mt19937_64& rng) const;

  void save(std::ostream& out) const;
  void load(std::istream& in);  // throws std::runtime_error on a malformed stream

 private:
  size_t capacity_;
  size_t next_ = 0;  // slot the next add writes when full
  std::vector<T> items_;
};

using GraphReplay = RingBuffer<GraphTransition>;
using AgentReplay = RingBuffer<AgentTransition>;

// The text form of an mt19937_64 state and back (throws std::runtime_error if malformed).
std::string rng_state(const std::mt19937_64& rng);
void set_rng_state(std::mt19937_64& rng, const std::string& state);

// Little binary helpers for checkpoint streams (little-endian hosts); read_* throw
// std::runtime_error on a short or malformed stream.
void write_u64(std::ostream& out, uint64_t v);
uint64_t read_u64(std::istream& in);
void write_string(std::ostream& out, const std::string& s);
std::string read_string(std::istream& in, uint64_t max_size = uint64_t{1} << 34);

}  // namespace firl::learner
