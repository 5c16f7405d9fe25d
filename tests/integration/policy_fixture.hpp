// Random policy files for multi-process tests (links firl_policy).
#pragma once

#include <random>
#include <string>

#include "policy/policy_weights.hpp"

namespace firl::testing {

// A GNN/FIRL policy of the default spec with uniform random weights in [-0.3, 0.3].
inline void write_random_policy(const std::string& path, uint32_t version, uint32_t seed) {
  policy::Weights w;
  w.version = version;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (const auto& [name, shape] : policy::expected_tensors(w.spec)) {
    Tensor t;
    t.name = name;
    t.shape = shape;
    size_t n = 1;
    for (uint32_t d : shape) n *= d;
    t.data.resize(n);
    for (float& x : t.data) x = u(rng);
    w.tensors.push_back(std::move(t));
  }
  policy::save_safetensors(path, w);
}

}  // namespace firl::testing
