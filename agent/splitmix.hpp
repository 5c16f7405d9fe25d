// SplitMix64: the small seeded random stream every agent-side draw comes from. Plain integer
// arithmetic, so in-process and multi-process runs draw identical numbers for the same seed.
#pragma once

#include <cstdint>

namespace firl::agent {

// One SplitMix64 output step (Steele, Lea, Flood 2014): a bijective 64-bit mix.
inline uint64_t splitmix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// The seed of one agent's stream in one episode: mix(mix(mix(seed) ^ agent) ^ episode) ^ salt.
// `salt` separates independent streams of the same agent (exploration, random policy, ...).
inline uint64_t stream_seed(uint64_t seed, uint32_t agent_id, uint32_t episode, uint64_t salt = 0) {
  uint64_t z = splitmix64(seed);
  z = splitmix64(z ^ agent_id);
  z = splitmix64(z ^ episode);
  return splitmix64(z ^ salt);
}

class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed = 0) : state_(seed) {}
  void seed(uint64_t s) { state_ = s; }

  uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ULL;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1), 53 bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform integer in [0, n); n > 0. Rejection sampling, so exactly uniform.
  uint32_t below(uint32_t n) {
    const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    uint64_t x = next();
    while (x >= limit) x = next();
    return static_cast<uint32_t>(x % n);
  }

 private:
  uint64_t state_;
};

}  // namespace firl::agent
