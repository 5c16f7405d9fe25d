// Random policy files for multi-process tests (links firl_policy).
#pragma once

#include <random>
#include <string>

#include "policy/policy_weights.hpp"

namespace firl::testing {

// Valid weights of the default FIRL network (gnn/firl) with uniform random values in [-scale, scale].
inline policy::Weights random_weights(uint32_t version, uint32_t seed, float scale) {
  policy::Weights w;
  w.version = version;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-scale, scale);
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
  return w;
}

// Such a policy (scale 0.3) as a safetensors file.
inline void write_random_policy(const std::string& path, uint32_t version, uint32_t seed) {
  policy::save_safetensors(path, random_weights(version, seed, 0.3f));
}

}  // namespace firl::testing
