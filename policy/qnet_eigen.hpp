// The agents' Q-network forward in Eigen (no libtorch): the same mathematics as the learner's
// libtorch networks, evaluated on one node and its 1-hop neighbourhood only. For the GNN, the
// node's output equals the whole-graph forward's row for that node (decentralised execution).
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "policy/policy_weights.hpp"

namespace firl::policy {

class EigenQNet {
 public:
  // Builds from weights; throws PolicyError if validate(w) fails.
  explicit EigenQNet(const Weights& w);
  ~EigenQNet();
  EigenQNet(EigenQNet&&) noexcept;
  EigenQNet& operator=(EigenQNet&&) noexcept;

  // Q-values (spec().actions of them) of a node with features `self` (spec().in floats) and its
  // neighbours' features (each spec().in floats; the MLP ignores them). Self-loop added inside.
  // Throws std::invalid_argument on a wrong feature size.
  std::vector<float> q_values(const std::vector<float>& self,
                              const std::vector<const std::vector<float>*>& neighbours) const;

  // Same without allocating: `self` holds spec().in floats, `neighbours` n_neighbours rows of
  // spec().in floats (row-major, may be null when n_neighbours is 0), `out` receives
  // spec().actions floats. Safe to call from several threads at once (scratch is per thread).
  void q_values(const float* self, const float* neighbours, size_t n_neighbours, float* out) const;

  const Spec& spec() const;
  uint32_t version() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace firl::policy
