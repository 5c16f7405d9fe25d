// firl-learner's process around the DqnTrainer: graph steps in over DDS, one DQN update per round
// once the buffer holds a batch, weights out (every K updates and at episode ends) on the
// reliable transient-local weights topic, an acknowledgement per graph step (the coordinator's
// deterministic mode waits for it), checkpoints and train_episodes.csv in the run folder.
#pragma once

#include <memory>
#include <string>

#include "config/config.hpp"

namespace firl::learner {

struct LearnerOptions {
  config::Config config;
  std::string out_dir = "runs/learner";  // checkpoints/, train_episodes.csv, policy.safetensors
  bool resume = false;                   // continue from out_dir/checkpoints/latest.ckpt if present
  std::string init_policy;               // optional safetensors warm start
};

class LearnerNode {
 public:
  explicit LearnerNode(LearnerOptions opt);
  ~LearnerNode();
  // Runs until stop() or a shutdown control message; writes the final policy and checkpoint.
  int run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace firl::learner
