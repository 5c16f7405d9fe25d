// Hand-designed policies: FieldFollowingPolicy (follow θ into the phenomenon, then spread to
// the target distance d*) and RandomPolicy (uniform, seeded). Plus the action-index helpers.
#pragma once

#include <cstdint>

#include "agent/policy.hpp"
#include "agent/splitmix.hpp"

namespace firl::agent {

// Heading index (0..headings-1) whose direction k·360°/headings is nearest the angle of `dir`.
uint32_t heading_toward(const Vec2& dir, uint32_t headings);
// Index of the largest speed and of the smallest (the hold speed, 0 m/s by default).
uint32_t full_speed_index(const config::WorldConfig& world);
uint32_t hold_speed_index(const config::WorldConfig& world);
// Action moving along `dir` at full speed.
uint16_t move_action(const Vec2& dir, const config::WorldConfig& world);
// Action holding position (heading 0, hold speed).
uint16_t hold_action(const config::WorldConfig& world);

// Outside the phenomenon (ζ ≤ τ): with a field (θ ≠ 0) move along θ at full speed; without, move
// away from the nearest neighbour if it is closer than d*, else hold.
// Inside: closer than d* to the nearest neighbour: move away from it; farther than d*·(1 + slack):
// move toward it, but only if that heading does not point away from the source (θ · dir ≥ 0; a
// source itself, θ = 0, may move) so ζ does not fall; otherwise hold. No neighbour: hold.
// The nearest neighbour is taken from the perception (ties: smaller id).
class FieldFollowingPolicy : public Policy {
 public:
  explicit FieldFollowingPolicy(double slack = 0.2) : slack_(slack) {}
  Choice choose(const DecisionContext& ctx) override;
  uint32_t version() const override { return 0; }

 private:
  double slack_;  // fraction of d* tolerated above d* before closing in
};

// Uniformly random actions from a seeded SplitMix64 stream.
class RandomPolicy : public Policy {
 public:
  explicit RandomPolicy(uint64_t seed = 0) : rng_(seed) {}
  void reseed(uint64_t seed) { rng_.seed(seed); }
  Choice choose(const DecisionContext& ctx) override;
  uint32_t version() const override { return 0; }

 private:
  SplitMix64 rng_;
};

}  // namespace firl::agent
