#include "agent/field_following.hpp"

#include <cmath>
#include <stdexcept>

#include "agent/field.hpp"

namespace firl::agent {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
constexpr double kZeroVector = 1e-9;  // metres: shorter vectors count as no direction

// The nearest sensed neighbour, or nullptr (ties: smaller id).
const NeighbourSense* nearest(const Perception& p) {
  const NeighbourSense* best = nullptr;
  double best_d = kInfinity;
  for (const NeighbourSense& n : p.neighbours) {
    if (n.id == p.agent_id || !vec::finite(n.rel)) continue;
    const double d = vec::norm(n.rel);
    if (d < best_d || (d == best_d && best != nullptr && n.id < best->id)) {
      best = &n;
      best_d = d;
    }
  }
  return best;
}

}  // namespace

uint32_t heading_toward(const Vec2& dir, uint32_t headings) {
  if (headings == 0) throw std::invalid_argument("heading_toward: no headings");
  double a = std::atan2(dir.y, dir.x);
  if (a < 0) a += kTwoPi;
  const auto k = static_cast<uint32_t>(std::lround(a / (kTwoPi / headings)));
  return k % headings;
}

uint32_t full_speed_index(const config::WorldConfig& world) {
  uint32_t best = 0;
  for (uint32_t i = 1; i < world.speeds.size(); ++i)
    if (world.speeds[i] > world.speeds[best]) best = i;
  return best;
}

uint32_t hold_speed_index(const config::WorldConfig& world) {
  uint32_t best = 0;
  for (uint32_t i = 1; i < world.speeds.size(); ++i)
    if (std::abs(world.speeds[i]) < std::abs(world.speeds[best])) best = i;
  return best;
}

uint16_t move_action(const Vec2& dir, const config::WorldConfig& world) {
  return action_index(heading_toward(dir, world.headings), full_speed_index(world),
                      static_cast<uint32_t>(world.speeds.size()));
}

uint16_t hold_action(const config::WorldConfig& world) {
  return action_index(0, hold_speed_index(world), static_cast<uint32_t>(world.speeds.size()));
}

Choice FieldFollowingPolicy::choose(const DecisionContext& ctx) {
  const config::WorldConfig& w = ctx.world;
  const Vec2& theta = ctx.self.theta;
  const bool has_field = vec::norm(theta) > kZeroVector;
  const NeighbourSense* n = nearest(ctx.perception);
  const double d_star = w.target_distance;
  Choice c;
  c.action = hold_action(w);

  // Outside: follow the field, or keep clear of the nearest neighbour.
  if (!(ctx.perception.zeta > w.threshold)) {
    if (has_field) {
      c.action = move_action(theta, w);
    } else if (n != nullptr && vec::norm(n->rel) < d_star) {
      c.action = move_action(vec::scale(n->rel, -1.0), w);
    }
    return c;
  }

  // Inside: hold the nearest-neighbour distance near d*.
  if (n == nullptr) return c;
  const double d = vec::norm(n->rel);
  if (d < d_star) {
    if (d > kZeroVector) c.action = move_action(vec::scale(n->rel, -1.0), w);
    return c;
  }
  if (d > d_star * (1.0 + slack_)) {
    // Close in only along a heading that does not lead away from the source (ζ does not fall).
    const uint32_t k = heading_toward(n->rel, w.headings);
    const double a = k * kTwoPi / w.headings;
    const Vec2 dir{std::cos(a), std::sin(a)};
    if (!has_field || vec::dot(dir, theta) >= 0.0) c.action = move_action(n->rel, w);
  }
  return c;
}

Choice RandomPolicy::choose(const DecisionContext& ctx) {
  Choice c;
  c.action = static_cast<uint16_t>(rng_.below(ctx.world.num_actions()));
  return c;
}

}  // namespace firl::agent
