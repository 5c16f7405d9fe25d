#include "coordinator/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "coordinator/neighbourhood.hpp"

namespace firl::world {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr uint64_t kWorldStream = 0x776f726c64ull;  // "world": keeps this stream apart from others

bool finite(double v) { return std::isfinite(v); }
bool finite(const Vec2& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

[[noreturn]] void invalid(const std::string& field, double value, const std::string& allowed) {
  std::ostringstream msg;
  msg << "world config: " << field << " = " << value << ": expected " << allowed;
  throw std::invalid_argument(msg.str());
}

// Uniform double in [0, 1) from the top 53 bits: specified bit for bit, unlike
// std::uniform_real_distribution whose algorithm varies between standard libraries.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

double gaussian(const PhenomenonSpec& spec, const PhenomenonState& ph, Vec2 p) {
  const double dx = p.x - ph.center.x, dy = p.y - ph.center.y;
  return spec.amplitude * std::exp(-(dx * dx + dy * dy) / (2.0 * spec.sigma * spec.sigma));
}

void check_state(const Model& model, const State& state) {
  if (state.positions.size() != model.num_agents() ||
      state.phenomena.size() != model.phenomena().size()) {
    throw std::invalid_argument("world: state has " + std::to_string(state.positions.size()) +
                                " agents and " + std::to_string(state.phenomena.size()) +
                                " phenomena, model has " + std::to_string(model.num_agents()) +
                                " and " + std::to_string(model.phenomena().size()));
  }
}

}  // namespace

Model::Model(const config::WorldConfig& cfg) : cfg_(cfg) {
  // Lattice and agent count (GraphStep carries node ids as uint16).
  if (cfg.lattice_rows == 0) invalid("lattice_rows", cfg.lattice_rows, ">= 1");
  if (cfg.lattice_cols == 0) invalid("lattice_cols", cfg.lattice_cols, ">= 1");
  const uint64_t agents = uint64_t{cfg.lattice_rows} * cfg.lattice_cols;
  if (agents > 65535) invalid("lattice_rows * lattice_cols", static_cast<double>(agents), "<= 65535");
  num_agents_ = static_cast<uint32_t>(agents);
  if (!finite(cfg.lattice_spacing) || cfg.lattice_spacing < 0)
    invalid("lattice_spacing", cfg.lattice_spacing, "finite, >= 0");
  if (!finite(cfg.lattice_origin_x)) invalid("lattice_origin_x", cfg.lattice_origin_x, "finite");
  if (!finite(cfg.lattice_origin_y)) invalid("lattice_origin_y", cfg.lattice_origin_y, "finite");
  if (!finite(cfg.jitter) || cfg.jitter < 0) invalid("jitter", cfg.jitter, "finite, >= 0");

  // Sensing, radio, reward and time.
  if (!finite(cfg.comm_range) || cfg.comm_range <= 0) invalid("comm_range", cfg.comm_range, "finite, > 0");
  if (!finite(cfg.coverage_range) || cfg.coverage_range <= 0)
    invalid("coverage_range", cfg.coverage_range, "finite, > 0");
  if (!finite(cfg.threshold) || cfg.threshold <= 0) invalid("threshold", cfg.threshold, "finite, > 0");
  if (!finite(cfg.dt) || cfg.dt <= 0) invalid("dt", cfg.dt, "finite, > 0");
  if (!finite(cfg.coverage_cell) || cfg.coverage_cell <= 0 || cfg.coverage_cell > cfg.coverage_range)
    invalid("coverage_cell", cfg.coverage_cell, "finite, > 0 and <= coverage_range (<= 2 m for 0.5 %)");
  if (!finite(cfg.target_distance) || cfg.target_distance <= 0)
    invalid("target_distance", cfg.target_distance, "finite, > 0");

  // Actions: headings x speeds, index = heading * |speeds| + speed (Decision.action is uint16).
  if (cfg.headings == 0) invalid("headings", cfg.headings, ">= 1");
  if (cfg.speeds.empty()) invalid("speeds (count)", 0, "at least one speed");
  for (double s : cfg.speeds) {
    if (!finite(s) || s < 0) invalid("speeds[]", s, "finite, >= 0");
  }
  const uint64_t actions = uint64_t{cfg.headings} * cfg.speeds.size();
  if (actions > 65536) invalid("headings * |speeds|", static_cast<double>(actions), "<= 65536");
  action_velocity_.reserve(actions);
  for (uint32_t a = 0; a < actions; ++a) {
    const double angle = 2.0 * kPi * static_cast<double>(a / cfg.speeds.size()) / cfg.headings;
    const double speed = cfg.speeds[a % cfg.speeds.size()];
    action_velocity_.push_back({speed * std::cos(angle), speed * std::sin(angle)});
  }

  // Phenomena.
  if (cfg.phenomena.empty()) invalid("phenomena (count)", 0, "at least one phenomenon");
  for (std::size_t k = 0; k < cfg.phenomena.size(); ++k) {
    const config::PhenomenonConfig& pc = cfg.phenomena[k];
    const std::string at = "phenomena[" + std::to_string(k) + "].";
    PhenomenonSpec spec;
    if (pc.center_uniform.empty()) {
      if (!finite(pc.center_x)) invalid(at + "center[0]", pc.center_x, "finite");
      if (!finite(pc.center_y)) invalid(at + "center[1]", pc.center_y, "finite");
      spec.center = {pc.center_x, pc.center_y};
    } else {
      const std::vector<double>& u = pc.center_uniform;
      if (u.size() != 2 && u.size() != 4)
        invalid(at + "center_uniform (count)", static_cast<double>(u.size()), "[lo, hi] or [x_lo, x_hi, y_lo, y_hi]");
      spec.uniform_center = true;
      spec.uniform_lo = {u[0], u.size() == 4 ? u[2] : u[0]};
      spec.uniform_hi = {u[1], u.size() == 4 ? u[3] : u[1]};
      for (size_t i = 0; i < u.size(); i += 2) {
        if (!finite(u[i])) invalid(at + "center_uniform[" + std::to_string(i) + "]", u[i], "finite");
        if (!finite(u[i + 1]) || u[i + 1] < u[i])
          invalid(at + "center_uniform[" + std::to_string(i + 1) + "]", u[i + 1],
                  "finite, >= center_uniform[" + std::to_string(i) + "]");
      }
    }
    if (!finite(pc.amplitude) || pc.amplitude <= 0) invalid(at + "amplitude", pc.amplitude, "finite, > 0");
    if (!finite(pc.sigma) || pc.sigma <= 0) invalid(at + "sigma", pc.sigma, "finite, > 0");
    if (!finite(pc.speed) || pc.speed < 0) invalid(at + "speed", pc.speed, "finite, >= 0");
    if (!finite(pc.direction_deg)) invalid(at + "direction_deg", pc.direction_deg, "finite (< 0: random)");
    spec.amplitude = pc.amplitude;
    spec.sigma = pc.sigma;
    spec.speed = pc.speed;
    spec.random_direction = pc.speed > 0 && pc.direction_deg < 0;
    spec.direction = pc.direction_deg < 0 ? 0.0 : pc.direction_deg * kPi / 180.0;
    phenomena_.push_back(spec);
  }
}

Vec2 Model::action_velocity(uint32_t action) const {
  if (action >= action_velocity_.size()) {
    throw std::out_of_range("world: action " + std::to_string(action) + " >= " +
                            std::to_string(action_velocity_.size()) + " actions");
  }
  return action_velocity_[action];
}

double Model::action_angle(uint32_t action) const {
  action_velocity(action);  // range check
  return 2.0 * kPi * static_cast<double>(action / cfg_.speeds.size()) / cfg_.headings;
}

double Model::action_speed(uint32_t action) const {
  action_velocity(action);  // range check
  return cfg_.speeds[action % cfg_.speeds.size()];
}

Vec2 Model::lattice_point(uint32_t agent) const {
  if (agent >= num_agents_) throw std::out_of_range("world: agent " + std::to_string(agent));
  const uint32_t row = agent / cfg_.lattice_cols, col = agent % cfg_.lattice_cols;
  return {cfg_.lattice_origin_x + col * cfg_.lattice_spacing,
          cfg_.lattice_origin_y + row * cfg_.lattice_spacing};
}

uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

uint64_t mix_seed(uint64_t a, uint64_t b) { return splitmix64(splitmix64(a) ^ (b + 0x632BE59BD9B4E019ull)); }

uint64_t episode_seed(uint64_t seed, uint32_t episode) {
  return mix_seed(mix_seed(seed, kWorldStream), episode);
}

State reset(const Model& model, uint64_t seed, uint32_t episode) {
  std::mt19937_64 rng(episode_seed(seed, episode));
  State s;
  s.episode = episode;
  s.round = 0;

  // Phenomena: centre, then direction of motion.
  for (const PhenomenonSpec& spec : model.phenomena()) {
    PhenomenonState ph;
    ph.center = spec.center;
    if (spec.uniform_center) {
      ph.center.x = uniform(rng, spec.uniform_lo.x, spec.uniform_hi.x);
      ph.center.y = uniform(rng, spec.uniform_lo.y, spec.uniform_hi.y);
    }
    if (spec.speed > 0) {
      const double dir = spec.random_direction ? uniform(rng, 0.0, 2.0 * kPi) : spec.direction;
      ph.velocity = {spec.speed * std::cos(dir), spec.speed * std::sin(dir)};
    }
    s.phenomena.push_back(ph);
  }

  // Agents: lattice point plus uniform jitter on both axes.
  const double j = model.config().jitter;
  s.positions.reserve(model.num_agents());
  for (uint32_t i = 0; i < model.num_agents(); ++i) {
    Vec2 p = model.lattice_point(i);
    p.x += uniform(rng, -j, j);
    p.y += uniform(rng, -j, j);
    s.positions.push_back(p);
  }
  return s;
}

double zeta(const Model& model, const State& state, Vec2 p) {
  double z = 0.0;
  for (std::size_t k = 0; k < state.phenomena.size(); ++k) {
    z += gaussian(model.phenomena()[k], state.phenomena[k], p);
  }
  return z;
}

uint32_t zone_of(const Model& model, const State& state, Vec2 p) {
  uint32_t best = 0;
  double best_value = -1.0;
  for (std::size_t k = 0; k < state.phenomena.size(); ++k) {
    const double g = gaussian(model.phenomena()[k], state.phenomena[k], p);
    if (g > best_value) {
      best_value = g;
      best = static_cast<uint32_t>(k);
    }
  }
  return best;
}

Neighbours neighbours(const Model& model, const State& state) {
  return radius_neighbours(state.positions, model.comm_range());
}

Perception perceive(const Model& model, const State& state, const Neighbours& nbrs, uint32_t agent) {
  if (agent >= state.positions.size() || agent >= nbrs.size()) {
    throw std::out_of_range("world: perceive agent " + std::to_string(agent));
  }
  Perception p;
  p.episode = state.episode;
  p.round = state.round;
  p.agent_id = agent;
  p.position = state.positions[agent];
  p.zeta = zeta(model, state, p.position);
  p.neighbours.reserve(nbrs[agent].size());
  for (uint32_t u : nbrs[agent]) {
    const Vec2& xu = state.positions.at(u);
    p.neighbours.push_back({u, {xu.x - p.position.x, xu.y - p.position.y}});
  }
  return p;
}

RewardTerms reward_terms(const Model& model, double zeta_v, std::size_t num_neighbours, double d_min) {
  RewardTerms t;
  const double target = model.config().target_distance;
  t.inside = zeta_v > model.threshold() ? 1.0 : 0.0;
  t.connected = num_neighbours > 0 ? 1.0 : 0.0;
  t.spacing = num_neighbours > 0 ? std::max(0.0, 1.0 - std::abs(d_min - target) / target) : 0.0;
  t.total = (t.inside + t.connected + t.spacing) / 3.0 - 1.0;
  return t;
}

std::vector<RewardTerms> rewards(const Model& model, const State& state, const Neighbours& nbrs) {
  check_state(model, state);
  std::vector<RewardTerms> out(state.positions.size());
  for (std::size_t v = 0; v < state.positions.size(); ++v) {
    const Vec2& xv = state.positions[v];
    // Nearest neighbour among the comm-range neighbours.
    double d2 = std::numeric_limits<double>::infinity();
    for (uint32_t u : nbrs.at(v)) {
      const double ex = state.positions[u].x - xv.x, ey = state.positions[u].y - xv.y;
      d2 = std::min(d2, ex * ex + ey * ey);
    }
    out[v] = reward_terms(model, zeta(model, state, xv), nbrs[v].size(), std::sqrt(d2));
  }
  return out;
}

StepResult step(const Model& model, State& state, const std::vector<uint16_t>& actions,
                const std::vector<bool>* held) {
  check_state(model, state);
  const uint32_t n = model.num_agents();
  if (actions.size() != n) {
    throw std::invalid_argument("world: step got " + std::to_string(actions.size()) +
                                " actions for " + std::to_string(n) + " agents");
  }
  if (held != nullptr && held->size() != n) {
    throw std::invalid_argument("world: step got " + std::to_string(held->size()) +
                                " held flags for " + std::to_string(n) + " agents");
  }
  // Validate every moving agent's action before touching the state.
  for (uint32_t i = 0; i < n; ++i) {
    if ((held == nullptr || !(*held)[i]) && actions[i] >= model.num_actions()) {
      throw std::out_of_range("world: agent " + std::to_string(i) + " action " +
                              std::to_string(actions[i]) + " >= " +
                              std::to_string(model.num_actions()) + " actions");
    }
  }

  StepResult r;
  r.round = state.round;

  // Move agents (held ones stay) and phenomena.
  const double dt = model.dt();
  for (uint32_t i = 0; i < n; ++i) {
    if (held != nullptr && (*held)[i]) {
      ++r.held;
      continue;
    }
    const Vec2 v = model.action_velocity(actions[i]);
    state.positions[i].x += v.x * dt;
    state.positions[i].y += v.y * dt;
  }
  for (PhenomenonState& ph : state.phenomena) {
    ph.center.x += ph.velocity.x * dt;
    ph.center.y += ph.velocity.y * dt;
  }
  ++state.round;

  // Report numerical trouble.
  for (uint32_t i = 0; i < n; ++i) {
    if (!finite(state.positions[i])) r.non_finite_agents.push_back(i);
  }
  r.non_finite = !r.non_finite_agents.empty();
  for (const PhenomenonState& ph : state.phenomena) {
    if (!finite(ph.center)) r.non_finite = true;
  }

  // Rewards on the state after the move.
  r.neighbours = neighbours(model, state);
  r.terms = rewards(model, state, r.neighbours);
  r.rewards.resize(n);
  r.zeta.resize(n);
  double sum = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    r.rewards[i] = r.terms[i].total;
    r.zeta[i] = zeta(model, state, state.positions[i]);
    sum += r.rewards[i];
  }
  r.mean_reward = n > 0 ? sum / n : 0.0;
  return r;
}

}  // namespace firl::world
