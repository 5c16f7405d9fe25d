#include "agent/learned_policy.hpp"

#include <stdexcept>
#include <string>

#include "agent/firl_program.hpp"

namespace firl::agent {

namespace {

const char* feature_set_name(config::FeatureSet f) {
  return f == config::FeatureSet::kFirl ? "firl" : "nofield";
}

}  // namespace

LearnedPolicy::LearnedPolicy(config::FeatureSet feature_set, uint32_t num_actions,
                             std::shared_ptr<const policy::EigenQNet> net)
    : feature_set_(feature_set), num_actions_(num_actions) {
  set_network(std::move(net));
}

void LearnedPolicy::set_network(std::shared_ptr<const policy::EigenQNet> net) {
  if (net) {
    const policy::Spec& s = net->spec();
    if (s.feature_set != feature_set_name(feature_set_) || s.in != kFeatureDim ||
        s.actions != num_actions_) {
      throw std::invalid_argument("LearnedPolicy: network " + s.describe() + " does not fit agent " +
                                  feature_set_name(feature_set_) + " in=" +
                                  std::to_string(kFeatureDim) + " actions=" +
                                  std::to_string(num_actions_));
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  net_ = std::move(net);
}

std::shared_ptr<const policy::EigenQNet> LearnedPolicy::network() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return net_;
}

Choice LearnedPolicy::choose(const DecisionContext& ctx) {
  const std::shared_ptr<const policy::EigenQNet> net = network();
  if (!net) return fallback_.choose(ctx);

  // Q-values of this node over its 1-hop neighbourhood of this round.
  std::vector<const std::vector<float>*> nbr_features;
  nbr_features.reserve(ctx.neighbours.size());
  for (const Export* e : ctx.neighbours) nbr_features.push_back(&e->features);
  Choice c;
  c.q_values = net->q_values(ctx.self.features, nbr_features);

  // Greedy action, lowest index on ties.
  size_t best = 0;
  for (size_t a = 1; a < c.q_values.size(); ++a)
    if (c.q_values[a] > c.q_values[best]) best = a;
  c.action = static_cast<uint16_t>(best);
  return c;
}

uint32_t LearnedPolicy::version() const {
  const auto net = network();
  return net ? net->version() : 0;
}

}  // namespace firl::agent
