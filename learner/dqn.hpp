// The DQN trainer of firl-learner: replay memory fed from GraphStep messages, an online and a
// target Q-network (libtorch, hidden behind this torch-free header), one update per call,
// epsilon schedule, weights export and exact checkpoints.
//
// Methods (config::Method): firl and gnn train the GNN on the graph replay buffer (batches of
// graphs merged into padded dense blocks); mlp trains the MLP on per-agent transitions.
// Update: y_v = r_v + gamma * max_a' Q_target(G'_o)[v] (no terminal mask: episodes end by time
// limit only), Huber loss (delta) averaged over every node of the batch, gradient values
// clipped to [-clip, clip], RMSprop(lr, alpha, eps), target copied every target_sync updates.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "config/config.hpp"
#include "learner/replay_buffer.hpp"
#include "policy/policy_weights.hpp"
#include "protocol/messages.hpp"

namespace firl::learner {

struct UpdateStats {
  double loss = 0.0;       // mean Huber loss of the batch, before the step
  double mean_q = 0.0;     // mean Q(s, a) of the batch, before the step
  uint64_t updates = 0;    // updates done, this one included
  bool target_synced = false;  // the target network was copied after this update
};

class DqnTrainer {
 public:
  // Builds the networks for cfg.method (spec: see spec_for), seeded by cfg.seed (network init
  // and sampling), and sets libtorch's thread count to cfg.learner.threads.
  explicit DqnTrainer(const config::Config& cfg, uint32_t feature_dim = 3);
  ~DqnTrainer();
  DqnTrainer(const DqnTrainer&) = delete;
  DqnTrainer& operator=(const DqnTrainer&) = delete;

  // The network spec a config asks for: firl -> gnn/firl, gnn -> gnn/nofield (hidden, hidden2),
  // mlp -> mlp/firl (mlp_hidden twice); actions = world.num_actions().
  static policy::Spec spec_for(const config::Config& cfg, uint32_t feature_dim = 3);

  // Feeds one graph step (pairs it with the previous one, see replay_buffer.hpp) and returns
  // how many transitions entered the buffer (GNN: 0 or 1; MLP: 0 or num_nodes). Throws
  // std::invalid_argument on a malformed step, leaving the trainer unchanged.
  size_t observe(const GraphStep& step);
  // Adds a ready-made transition (MLP: split per agent).
  void add(const GraphTransition& t);
  // True once the buffer holds a batch.
  bool ready() const;
  // One DQN update. Throws std::logic_error if !ready().
  UpdateStats update();

  // eps_min + (eps_max - eps_min) * exp(-eps_decay * episode)
  double epsilon(uint32_t episode) const;
  // The online network as Weights of `version`.
  policy::Weights weights(uint32_t version) const;
  policy::Weights target_weights() const;
  // Sets online and target networks (e.g. a warm start). Throws policy::PolicyError on a spec
  // other than spec().
  void set_weights(const policy::Weights& w);

  // Writes online and target nets, optimizer state, counters, replay contents, the pending
  // graph step and the sampling RNG atomically (temp file + rename). Throws std::runtime_error.
  void save_checkpoint(const std::string& path) const;
  // Restores all of it; a trainer loaded from a checkpoint continues exactly as the one that
  // wrote it. Throws std::runtime_error (naming the file) on an unreadable, foreign or corrupt
  // file or one written for another spec or buffer size; the trainer is then unchanged.
  void load_checkpoint(const std::string& path);

  const policy::Spec& spec() const;
  config::Method method() const;
  uint64_t updates() const;
  size_t buffer_size() const;
  uint32_t episode() const;          // last episode seen in a graph step (or set)
  void set_episode(uint32_t episode);
  uint32_t version() const;          // last published weights version (kept in checkpoints)
  void set_version(uint32_t version);

  // Cache max_a' Q_target(G'_o) per buffered transition between target syncs (exact; default
  // on). Off recomputes the target forward on every update (for benchmarks).
  void set_target_cache(bool on);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace firl::learner
