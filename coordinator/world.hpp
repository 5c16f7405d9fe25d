// The simulated world of the case study, in the MuJoCo shape: an immutable Model built once from
// config::WorldConfig, a mutable State, and pure functions over them (reset, step, sensing,
// neighbourhood, rewards). Nothing here reads a clock or a global; every random draw comes from
// a stream seeded from (seed, episode), so the same inputs give the same episode on any run.
//
// Units: metres, seconds, radians inside (degrees only in the config). The plane is unbounded.
// Coverage metrics live in coordinator/coverage.hpp.
#pragma once

#include <cstdint>
#include <vector>

#include "config/config.hpp"
#include "protocol/messages.hpp"

namespace firl::world {

// Neighbour lists: for each agent, the ids of the agents within communication range, self
// excluded, ascending.
using Neighbours = std::vector<std::vector<uint32_t>>;

// One Gaussian phenomenon as the model sees it (validated, radians).
struct PhenomenonSpec {
  Vec2 center;                  // fixed centre (when !uniform_center)
  bool uniform_center = false;  // centre drawn uniform in [lo.x, hi.x] x [lo.y, hi.y] each episode
  Vec2 uniform_lo;
  Vec2 uniform_hi;
  double amplitude = 1.0;       // A
  double sigma = 100.0;         // metres
  double speed = 0.0;           // m/s
  bool random_direction = false;  // direction uniform in [0, 2 pi) each episode (speed > 0 only)
  double direction = 0.0;       // radians, used when !random_direction
};

// The immutable description of the world. Built from the config and validated once.
class Model {
 public:
  // Validates the config and precomputes the action table. Throws std::invalid_argument naming
  // the field and the bad value when an invariant does not hold (e.g. comm_range <= 0, an empty
  // speed list, more than 65535 agents or 65536 actions, sigma <= 0, center_uniform not [lo, hi] or
  // [x_lo, x_hi, y_lo, y_hi]).
  explicit Model(const config::WorldConfig& cfg);

  const config::WorldConfig& config() const { return cfg_; }
  const std::vector<PhenomenonSpec>& phenomena() const { return phenomena_; }
  uint32_t num_agents() const { return num_agents_; }
  uint32_t num_actions() const { return static_cast<uint32_t>(action_velocity_.size()); }
  double comm_range() const { return cfg_.comm_range; }
  double threshold() const { return cfg_.threshold; }
  double dt() const { return cfg_.dt; }

  // Velocity (m/s, world frame) of action a: heading a / |speeds| at angle heading * 2 pi /
  // headings, speed speeds[a % |speeds|]. Throws std::out_of_range when a >= num_actions().
  Vec2 action_velocity(uint32_t action) const;
  // Heading angle in radians of action a (same rule). Throws std::out_of_range.
  double action_angle(uint32_t action) const;
  // Speed in m/s of action a. Throws std::out_of_range.
  double action_speed(uint32_t action) const;
  // Lattice point of agent i before jitter (row-major: i = row * cols + col, x along cols).
  Vec2 lattice_point(uint32_t agent) const;

 private:
  config::WorldConfig cfg_;
  std::vector<PhenomenonSpec> phenomena_;
  std::vector<Vec2> action_velocity_;
  uint32_t num_agents_ = 0;
};

// A phenomenon's state in the current episode.
struct PhenomenonState {
  Vec2 center;    // metres
  Vec2 velocity;  // m/s
};

// Everything that changes during an episode.
struct State {
  uint32_t episode = 0;
  uint32_t round = 0;                      // steps taken since reset
  std::vector<Vec2> positions;             // [num_agents], agent id = index
  std::vector<PhenomenonState> phenomena;  // [model.phenomena().size()]
};

// The three reward terms of one agent and their combination R = (a + n + c) / 3 - 1.
struct RewardTerms {
  double inside = 0.0;     // R^a = [zeta > tau]
  double connected = 0.0;  // R^N = [|N_v| > 0]
  double spacing = 0.0;    // R^C = max(0, 1 - |d_min - d*| / d*), 0 with no neighbour
  double total = -1.0;     // in [-1, 0]
};

// What a step produced, on the state after the move.
struct StepResult {
  uint32_t round = 0;              // the round the actions were taken in (state.round before)
  std::vector<RewardTerms> terms;  // [num_agents]
  std::vector<double> rewards;     // [num_agents], terms[i].total
  std::vector<double> zeta;        // [num_agents], zeta at the new positions
  Neighbours neighbours;           // neighbourhood after the move (the next round's perception)
  double mean_reward = 0.0;
  uint32_t held = 0;               // agents that did not move because their decision was missing
  bool non_finite = false;         // some position or phenomenon centre is NaN/inf: reset the episode
  std::vector<uint32_t> non_finite_agents;  // ids with a non-finite position
};

// Deterministic 64-bit seed derivation (splitmix64 finaliser chain). Same inputs, same output,
// on every platform. mix_seed(a, b) != mix_seed(b, a) in general.
uint64_t splitmix64(uint64_t x);
uint64_t mix_seed(uint64_t a, uint64_t b);
// The seed of the world's random stream for one episode.
uint64_t episode_seed(uint64_t seed, uint32_t episode);

// Starts an episode: phenomena first (per phenomenon, in order: centre x, y if uniform; then the
// direction if speed > 0 and random), then agents (per id: jitter x, then y), all from one
// std::mt19937_64 seeded with episode_seed(seed, episode). round = 0.
State reset(const Model& model, uint64_t seed, uint32_t episode);

// Sum of the Gaussians at p.
double zeta(const Model& model, const State& state, Vec2 p);
// The phenomenon contributing most at p (its zone); 0 with a single phenomenon.
uint32_t zone_of(const Model& model, const State& state, Vec2 p);

// Agents within comm_range (distance <= R) of each agent, self excluded, ids ascending. Uses a
// uniform grid of cell R, so the cost is linear in the number of agents. Agents at non-finite
// positions have no neighbours.
Neighbours neighbours(const Model& model, const State& state);

// Agent i's sensing: position, zeta, neighbours' ids and relative vectors x_u - x_v, given this
// round's neighbour lists. Throws std::out_of_range for a bad id.
Perception perceive(const Model& model, const State& state, const Neighbours& nbrs, uint32_t agent);

// Reward terms of one agent from its sensed values (d_min ignored when num_neighbours == 0).
RewardTerms reward_terms(const Model& model, double zeta_v, std::size_t num_neighbours, double d_min);
// Reward terms of every agent on the given state and neighbourhood.
std::vector<RewardTerms> rewards(const Model& model, const State& state, const Neighbours& nbrs);

// Advances the world one round: every agent not flagged in *held moves by its action's velocity
// times dt, phenomena move by velocity times dt, round += 1; then rewards on the new state.
// Throws std::invalid_argument when actions (or *held) do not have num_agents entries and
// std::out_of_range for an action index >= num_actions() of an agent that moves; on a throw the
// state is unchanged. Non-finite positions are reported in the result, not hidden.
StepResult step(const Model& model, State& state, const std::vector<uint16_t>& actions,
                const std::vector<bool>* held = nullptr);

}  // namespace firl::world
