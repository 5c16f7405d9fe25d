// The learned policy: greedy on the Eigen Q-network's values for this agent and its neighbours'
// features of this round. Until a network is set it acts as the field-following policy.
#pragma once

#include <memory>
#include <mutex>

#include "agent/field_following.hpp"
#include "agent/policy.hpp"
#include "policy/qnet_eigen.hpp"

namespace firl::agent {

class LearnedPolicy : public Policy {
 public:
  // `feature_set` and `num_actions` are what the agent produces and needs; set_network() refuses
  // networks built for others. `net` may be null (field-following until one is set).
  LearnedPolicy(config::FeatureSet feature_set, uint32_t num_actions,
                std::shared_ptr<const policy::EigenQNet> net = nullptr);

  // Replaces the network; the next choose() uses it (a choose() in progress keeps the old one).
  // Null clears it. Throws std::invalid_argument, keeping the current network, when the net's
  // spec does not fit (feature set, input size or number of actions).
  void set_network(std::shared_ptr<const policy::EigenQNet> net);
  std::shared_ptr<const policy::EigenQNet> network() const;

  // argmax of q_values(self features, neighbours' features) (lowest index on ties), with the
  // Q-values; the field-following choice without a network. Throws std::invalid_argument on a
  // feature vector of the wrong size.
  Choice choose(const DecisionContext& ctx) override;
  // The network's weights version; 0 without a network.
  uint32_t version() const override;

 private:
  config::FeatureSet feature_set_;
  uint32_t num_actions_;
  mutable std::mutex mutex_;  // guards net_ (swapped from another thread)
  std::shared_ptr<const policy::EigenQNet> net_;
  FieldFollowingPolicy fallback_;
};

}  // namespace firl::agent
