// Unit tests of the world: model validation, reset, motion, phenomena, neighbourhood, rewards.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "coordinator/neighbourhood.hpp"
#include "coordinator/world.hpp"

namespace firl::world {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A world of `n` agents in one row, no jitter, one static phenomenon at `c`.
config::WorldConfig row_config(uint32_t n, Vec2 c = {750, 750}) {
  config::WorldConfig cfg;
  cfg.lattice_rows = 1;
  cfg.lattice_cols = n;
  cfg.jitter = 0.0;
  cfg.phenomena = {config::PhenomenonConfig{}};
  cfg.phenomena[0].center_x = c.x;
  cfg.phenomena[0].center_y = c.y;
  return cfg;
}

// ---- model validation ----

TEST(WorldModel, DefaultsAreTheCaseStudy) {
  const Model m{config::WorldConfig{}};
  EXPECT_EQ(m.num_agents(), 25u);
  EXPECT_EQ(m.num_actions(), 54u);
  EXPECT_DOUBLE_EQ(m.comm_range(), 300.0);
  ASSERT_EQ(m.phenomena().size(), 1u);
  EXPECT_FALSE(m.phenomena()[0].uniform_center);
}

TEST(WorldModel, RejectsNonsense) {
  auto bad = [](auto edit) {
    config::WorldConfig cfg;
    edit(cfg);
    EXPECT_THROW(Model{cfg}, std::invalid_argument);
  };
  bad([](config::WorldConfig& c) { c.lattice_rows = 0; });
  bad([](config::WorldConfig& c) { c.lattice_rows = 300; c.lattice_cols = 300; });
  bad([](config::WorldConfig& c) { c.comm_range = 0; });
  bad([](config::WorldConfig& c) { c.comm_range = std::nan(""); });
  bad([](config::WorldConfig& c) { c.coverage_range = -1; });
  bad([](config::WorldConfig& c) { c.threshold = 0; });
  bad([](config::WorldConfig& c) { c.dt = 0; });
  bad([](config::WorldConfig& c) { c.jitter = -1; });
  bad([](config::WorldConfig& c) { c.headings = 0; });
  bad([](config::WorldConfig& c) { c.speeds.clear(); });
  bad([](config::WorldConfig& c) { c.speeds = {0, -5}; });
  bad([](config::WorldConfig& c) { c.coverage_cell = 0; });
  bad([](config::WorldConfig& c) { c.target_distance = 0; });
  bad([](config::WorldConfig& c) { c.phenomena.clear(); });
  bad([](config::WorldConfig& c) { c.phenomena[0].sigma = 0; });
  bad([](config::WorldConfig& c) { c.phenomena[0].amplitude = -1; });
  bad([](config::WorldConfig& c) { c.phenomena[0].speed = -1; });
  bad([](config::WorldConfig& c) { c.phenomena[0].center_uniform = {200}; });
  bad([](config::WorldConfig& c) { c.phenomena[0].center_uniform = {800, 200}; });
  bad([](config::WorldConfig& c) { c.phenomena[0].center_uniform = {0, 100, 900, 200}; });
}

// ---- reset ----

TEST(WorldReset, LatticeCentresWithoutJitter) {
  config::WorldConfig cfg;
  cfg.jitter = 0.0;
  const Model m{cfg};
  const State s = reset(m, 7, 0);
  ASSERT_EQ(s.positions.size(), 25u);
  std::set<double> xs, ys;
  for (const Vec2& p : s.positions) {
    xs.insert(p.x);
    ys.insert(p.y);
  }
  EXPECT_EQ(xs, (std::set<double>{100, 300, 500, 700, 900}));
  EXPECT_EQ(ys, (std::set<double>{100, 300, 500, 700, 900}));
  EXPECT_DOUBLE_EQ(s.positions[0].x, 100.0);
  EXPECT_DOUBLE_EQ(s.positions[0].y, 100.0);
  EXPECT_DOUBLE_EQ(s.positions[1].x, 300.0);   // x runs along columns
  EXPECT_DOUBLE_EQ(s.positions[5].y, 300.0);   // next row
  EXPECT_DOUBLE_EQ(s.positions[24].x, 900.0);
  EXPECT_DOUBLE_EQ(s.positions[24].y, 900.0);
  EXPECT_EQ(s.round, 0u);
}

TEST(WorldReset, JitterWithinBoundsAndUsed) {
  const Model m{config::WorldConfig{}};
  double max_dev = 0.0;
  for (uint32_t ep = 0; ep < 20; ++ep) {
    const State s = reset(m, 1, ep);
    for (uint32_t i = 0; i < m.num_agents(); ++i) {
      const Vec2 l = m.lattice_point(i);
      const double dx = std::abs(s.positions[i].x - l.x), dy = std::abs(s.positions[i].y - l.y);
      EXPECT_LE(dx, 12.5);
      EXPECT_LE(dy, 12.5);
      max_dev = std::max({max_dev, dx, dy});
    }
  }
  EXPECT_GT(max_dev, 10.0);  // 1000 draws: some come close to the bound
}

TEST(WorldReset, DeterministicPerSeedAndEpisode) {
  config::WorldConfig cfg;
  cfg.phenomena[0].center_uniform = {200, 800};
  cfg.phenomena[0].speed = 5;
  const Model m{cfg};
  const State a = reset(m, 42, 3), b = reset(m, 42, 3);
  const State c = reset(m, 42, 4), d = reset(m, 43, 3);
  for (uint32_t i = 0; i < m.num_agents(); ++i) {
    EXPECT_EQ(a.positions[i].x, b.positions[i].x);
    EXPECT_EQ(a.positions[i].y, b.positions[i].y);
  }
  EXPECT_EQ(a.phenomena[0].center.x, b.phenomena[0].center.x);
  EXPECT_EQ(a.phenomena[0].velocity.y, b.phenomena[0].velocity.y);
  EXPECT_EQ(a.episode, 3u);
  int differ_episode = 0, differ_seed = 0;
  for (uint32_t i = 0; i < m.num_agents(); ++i) {
    differ_episode += a.positions[i].x != c.positions[i].x;
    differ_seed += a.positions[i].x != d.positions[i].x;
  }
  EXPECT_EQ(differ_episode, 25);
  EXPECT_EQ(differ_seed, 25);
  EXPECT_NE(a.phenomena[0].center.x, c.phenomena[0].center.x);
}

TEST(WorldReset, SeedMixerIsAFixedFunction) {
  // Pinned values: a change here changes every recorded episode.
  EXPECT_EQ(splitmix64(0), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(episode_seed(1, 0), episode_seed(1, 0));
  EXPECT_NE(episode_seed(1, 0), episode_seed(1, 1));
  EXPECT_NE(episode_seed(1, 0), episode_seed(0, 1));
  EXPECT_NE(mix_seed(1, 2), mix_seed(2, 1));
}

TEST(WorldReset, UniformCentreAndRandomDirection) {
  config::WorldConfig cfg;
  cfg.phenomena[0].center_uniform = {200, 800};
  cfg.phenomena[0].speed = 5;
  const Model m{cfg};
  double lo = 1e9, hi = -1e9;
  double angle_lo = 10, angle_hi = -10;
  for (uint32_t ep = 0; ep < 200; ++ep) {
    const State s = reset(m, 9, ep);
    const PhenomenonState& ph = s.phenomena[0];
    for (double v : {ph.center.x, ph.center.y}) {
      EXPECT_GE(v, 200.0);
      EXPECT_LE(v, 800.0);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    EXPECT_NEAR(std::hypot(ph.velocity.x, ph.velocity.y), 5.0, 1e-12);
    const double angle = std::atan2(ph.velocity.y, ph.velocity.x);
    angle_lo = std::min(angle_lo, angle);
    angle_hi = std::max(angle_hi, angle);
  }
  EXPECT_LT(lo, 230.0);
  EXPECT_GT(hi, 770.0);
  EXPECT_LT(angle_lo, -2.8);  // directions spread over the whole circle
  EXPECT_GT(angle_hi, 2.8);
}

TEST(WorldReset, StaticPhenomenonHasNoVelocity) {
  const Model m{config::WorldConfig{}};
  const State s = reset(m, 1, 0);
  EXPECT_DOUBLE_EQ(s.phenomena[0].center.x, 750.0);
  EXPECT_DOUBLE_EQ(s.phenomena[0].center.y, 750.0);
  EXPECT_EQ(s.phenomena[0].velocity.x, 0.0);
  EXPECT_EQ(s.phenomena[0].velocity.y, 0.0);
}

// ---- phenomenon ----

TEST(WorldPhenomenon, ZetaIsASumOfGaussians) {
  config::WorldConfig cfg = row_config(1);
  config::PhenomenonConfig second;
  second.center_x = 200;
  second.center_y = 200;
  second.amplitude = 0.5;
  second.sigma = 50;
  cfg.phenomena.push_back(second);
  const Model m{cfg};
  const State s = reset(m, 1, 0);
  const Vec2 p{400, 300};
  const double g1 = std::exp(-(350.0 * 350 + 450.0 * 450) / (2 * 100.0 * 100));
  const double g2 = 0.5 * std::exp(-(200.0 * 200 + 100.0 * 100) / (2 * 50.0 * 50));
  EXPECT_NEAR(zeta(m, s, p), g1 + g2, 1e-15);
  EXPECT_DOUBLE_EQ(zeta(m, s, {750, 750}), 1.0 + 0.5 * std::exp(-(550.0 * 550 * 2) / 5000.0));
  EXPECT_EQ(zone_of(m, s, {700, 700}), 0u);
  EXPECT_EQ(zone_of(m, s, {210, 190}), 1u);
}

TEST(WorldPhenomenon, MovingCentreAfterKSteps) {
  config::WorldConfig cfg = row_config(1, {300, 400});
  cfg.phenomena[0].speed = 5;
  cfg.phenomena[0].direction_deg = 90;
  const Model m{cfg};
  State s = reset(m, 1, 0);
  for (int k = 0; k < 17; ++k) step(m, s, {0});
  EXPECT_NEAR(s.phenomena[0].center.x, 300.0, 1e-9);
  EXPECT_NEAR(s.phenomena[0].center.y, 400.0 + 17 * 5.0, 1e-9);
  EXPECT_EQ(s.round, 17u);
}

TEST(WorldPhenomenon, RandomDirectionMovesInAStraightLine) {
  config::WorldConfig cfg = row_config(1);
  cfg.phenomena[0].center_uniform = {200, 800};
  cfg.phenomena[0].speed = 5;
  cfg.dt = 0.5;
  const Model m{cfg};
  State s = reset(m, 5, 2);
  const PhenomenonState start = s.phenomena[0];
  for (int k = 0; k < 40; ++k) step(m, s, {0});
  EXPECT_NEAR(s.phenomena[0].center.x, start.center.x + 40 * 0.5 * start.velocity.x, 1e-9);
  EXPECT_NEAR(s.phenomena[0].center.y, start.center.y + 40 * 0.5 * start.velocity.y, 1e-9);
  EXPECT_NEAR(std::hypot(s.phenomena[0].center.x - start.center.x, s.phenomena[0].center.y - start.center.y),
              100.0, 1e-9);
}

// ---- motion ----

TEST(WorldMotion, EveryOneOf54Actions) {
  config::WorldConfig cfg = row_config(1);
  cfg.lattice_origin_x = 10;
  cfg.lattice_origin_y = -20;
  const Model m{cfg};
  ASSERT_EQ(m.num_actions(), 54u);
  const double speeds[3] = {0.0, 5.0, 10.0};
  for (uint16_t a = 0; a < 54; ++a) {
    State s = reset(m, 1, 0);
    step(m, s, {a});
    const double angle = (a / 3) * 20.0 * kPi / 180.0;
    const double v = speeds[a % 3];
    EXPECT_NEAR(s.positions[0].x, 10 + v * std::cos(angle), 1e-12) << "action " << a;
    EXPECT_NEAR(s.positions[0].y, -20 + v * std::sin(angle), 1e-12) << "action " << a;
    EXPECT_NEAR(m.action_angle(a), angle, 1e-15);
    EXPECT_EQ(m.action_speed(a), v);
  }
}

TEST(WorldMotion, DtScalesTheMove) {
  config::WorldConfig cfg = row_config(1);
  cfg.dt = 2.0;
  const Model m{cfg};
  State s = reset(m, 1, 0);
  step(m, s, {3 * 9 + 2});  // heading 180 deg, 10 m/s, 2 s
  EXPECT_NEAR(s.positions[0].x, 100.0 - 20.0, 1e-9);
  EXPECT_NEAR(s.positions[0].y, 100.0, 1e-9);
}

TEST(WorldMotion, HeldAgentStaysAndOthersMove) {
  const Model m{row_config(3)};
  State s = reset(m, 1, 0);
  const State before = s;
  const std::vector<bool> held = {false, true, false};
  const StepResult r = step(m, s, {2, 2, 2}, &held);  // heading 0, 10 m/s
  EXPECT_EQ(r.held, 1u);
  EXPECT_DOUBLE_EQ(s.positions[0].x, before.positions[0].x + 10);
  EXPECT_DOUBLE_EQ(s.positions[1].x, before.positions[1].x);
  EXPECT_DOUBLE_EQ(s.positions[2].x, before.positions[2].x + 10);
}

TEST(WorldMotion, BadInputThrowsAndLeavesStateUnchanged) {
  const Model m{row_config(3)};
  State s = reset(m, 1, 0);
  const State before = s;
  EXPECT_THROW(step(m, s, {2, 54, 2}), std::out_of_range);
  EXPECT_THROW(step(m, s, {2, 2}), std::invalid_argument);
  const std::vector<bool> short_held = {true};
  EXPECT_THROW(step(m, s, {2, 2, 2}, &short_held), std::invalid_argument);
  EXPECT_THROW(m.action_velocity(54), std::out_of_range);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(s.positions[i].x, before.positions[i].x);
  EXPECT_EQ(s.round, 0u);
  // A held agent's action is not looked at.
  const std::vector<bool> held = {false, true, false};
  EXPECT_NO_THROW(step(m, s, {2, 999, 2}, &held));
}

TEST(WorldMotion, NonFinitePositionIsReported) {
  const Model m{row_config(3)};
  State s = reset(m, 1, 0);
  StepResult r = step(m, s, {0, 0, 0});
  EXPECT_FALSE(r.non_finite);
  s.positions[1].y = std::nan("");
  r = step(m, s, {0, 0, 0});
  EXPECT_TRUE(r.non_finite);
  EXPECT_EQ(r.non_finite_agents, std::vector<uint32_t>{1});
  EXPECT_TRUE(r.neighbours[1].empty());
  s.positions[1].y = 100;
  s.phenomena[0].center.x = std::numeric_limits<double>::infinity();
  r = step(m, s, {0, 0, 0});
  EXPECT_TRUE(r.non_finite);
  EXPECT_TRUE(r.non_finite_agents.empty());
}

// ---- neighbourhood ----

TEST(WorldNeighbourhood, GridEqualsBruteForceOn200RandomAgents) {
  std::mt19937_64 rng(123);
  for (int trial = 0; trial < 40; ++trial) {
    const double extent = trial % 4 == 0 ? 400 : trial % 4 == 1 ? 1500 : trial % 4 == 2 ? 4000 : 20000;
    const double radius = trial % 3 == 0 ? 300 : trial % 3 == 1 ? 75 : 1000;
    std::uniform_real_distribution<double> u(-extent / 2, extent);
    std::vector<Vec2> pts(200);
    for (Vec2& p : pts) p = {u(rng), u(rng)};
    // Some exact-distance pairs and coincident points.
    pts[9] = {1000, 500};
    pts[10] = {1000 + radius, 500};
    pts[11] = pts[9];
    const auto grid = radius_neighbours(pts, radius);
    const auto brute = radius_neighbours_brute(pts, radius);
    ASSERT_EQ(grid, brute) << "trial " << trial;
    EXPECT_NE(std::find(grid[9].begin(), grid[9].end(), 10u), grid[9].end());
  }
}

TEST(WorldNeighbourhood, SelfExcludedAscendingSymmetricAndNaNIsolated) {
  std::vector<Vec2> pts = {{0, 0}, {300, 0}, {300.0001, 0}, {0, 0}, {std::nan(""), 0}, {-100, -100}};
  const auto nb = radius_neighbours(pts, 300);
  EXPECT_EQ(nb[0], (std::vector<uint32_t>{1, 3, 5}));
  EXPECT_EQ(nb[1], (std::vector<uint32_t>{0, 2, 3}));
  EXPECT_EQ(nb[2], (std::vector<uint32_t>{1}));
  EXPECT_EQ(nb[3], (std::vector<uint32_t>{0, 1, 5}));
  EXPECT_TRUE(nb[4].empty());
  EXPECT_EQ(nb, radius_neighbours_brute(pts, 300));
  EXPECT_THROW(radius_neighbours(pts, 0), std::invalid_argument);
}

TEST(WorldNeighbourhood, PerceptionCarriesRelativeVectors) {
  const Model m{row_config(3)};  // agents at x = 100, 300, 500, y = 100
  State s = reset(m, 1, 0);
  const Neighbours nb = neighbours(m, s);
  const Perception p = perceive(m, s, nb, 1);
  EXPECT_EQ(p.agent_id, 1u);
  EXPECT_DOUBLE_EQ(p.position.x, 300);
  EXPECT_DOUBLE_EQ(p.zeta, zeta(m, s, {300, 100}));
  ASSERT_EQ(p.neighbours.size(), 2u);
  EXPECT_EQ(p.neighbours[0].id, 0u);
  EXPECT_DOUBLE_EQ(p.neighbours[0].rel.x, -200);
  EXPECT_DOUBLE_EQ(p.neighbours[0].rel.y, 0);
  EXPECT_EQ(p.neighbours[1].id, 2u);
  EXPECT_DOUBLE_EQ(p.neighbours[1].rel.x, 200);
  EXPECT_EQ(perceive(m, s, nb, 0).neighbours.size(), 1u);  // 400 m to agent 2
  EXPECT_THROW(perceive(m, s, nb, 3), std::out_of_range);
}

// ---- rewards ----

// Two agents at distance d on the x axis, the phenomenon centred on agent 0 or far away.
std::vector<RewardTerms> pair_rewards(double d, bool inside) {
  config::WorldConfig cfg = row_config(2, inside ? Vec2{100, 100} : Vec2{5000, 5000});
  cfg.lattice_spacing = d;
  const Model m{cfg};
  const State s = reset(m, 1, 0);
  return rewards(m, s, neighbours(m, s));
}

TEST(WorldReward, AgentAlone) {
  const Model m{row_config(1, {100, 100})};
  State s = reset(m, 1, 0);
  RewardTerms t = rewards(m, s, neighbours(m, s))[0];
  EXPECT_EQ(t.inside, 1.0);
  EXPECT_EQ(t.connected, 0.0);
  EXPECT_EQ(t.spacing, 0.0);
  EXPECT_DOUBLE_EQ(t.total, 1.0 / 3.0 - 1.0);
  s.positions[0] = {5000, 5000};
  t = rewards(m, s, neighbours(m, s))[0];
  EXPECT_DOUBLE_EQ(t.total, -1.0);
}

TEST(WorldReward, PairAtTargetDistanceGetsFullSpacing) {
  const auto t = pair_rewards(75.0, false);
  for (const RewardTerms& r : t) {
    EXPECT_EQ(r.inside, 0.0);
    EXPECT_EQ(r.connected, 1.0);
    EXPECT_DOUBLE_EQ(r.spacing, 1.0);
    EXPECT_DOUBLE_EQ(r.total, 2.0 / 3.0 - 1.0);
  }
}

TEST(WorldReward, PairAtTwiceTheTargetGetsNoSpacing) {
  const auto t = pair_rewards(150.0, false);
  EXPECT_EQ(t[0].connected, 1.0);
  EXPECT_DOUBLE_EQ(t[0].spacing, 0.0);
  EXPECT_DOUBLE_EQ(t[0].total, 1.0 / 3.0 - 1.0);
  EXPECT_DOUBLE_EQ(pair_rewards(37.5, false)[0].spacing, 0.5);
  EXPECT_DOUBLE_EQ(pair_rewards(112.5, false)[0].spacing, 0.5);
  EXPECT_DOUBLE_EQ(pair_rewards(0.0, false)[0].spacing, 0.0);
  EXPECT_DOUBLE_EQ(pair_rewards(250.0, false)[0].spacing, 0.0);  // clamped at 0
}

TEST(WorldReward, BeyondCommRangeIsAlone) {
  EXPECT_EQ(pair_rewards(300.0, false)[0].connected, 1.0);  // distance <= R counts
  const auto t = pair_rewards(300.5, false);
  EXPECT_EQ(t[0].connected, 0.0);
  EXPECT_EQ(t[0].spacing, 0.0);
}

TEST(WorldReward, AllThreeTermsGiveZeroRegret) {
  const auto t = pair_rewards(75.0, true);  // both within 75 m of the centre
  EXPECT_DOUBLE_EQ(t[0].total, 0.0);
  EXPECT_DOUBLE_EQ(t[1].total, 0.0);
}

TEST(WorldReward, InsideAndOutsideTau) {
  const double radius = 100.0 * std::sqrt(2.0 * std::log(1.0 / 0.18));  // zeta = tau there
  const Model m{row_config(1, {0, 0})};
  State s = reset(m, 1, 0);
  s.positions[0] = {radius - 0.01, 0};
  EXPECT_EQ(rewards(m, s, neighbours(m, s))[0].inside, 1.0);
  s.positions[0] = {0, radius + 0.01};
  EXPECT_EQ(rewards(m, s, neighbours(m, s))[0].inside, 0.0);
}

TEST(WorldReward, StepRewardsAreOnTheStateAfterTheMove) {
  const Model m{row_config(2, {5000, 5000})};  // agents 200 m apart, outside
  State s = reset(m, 1, 0);
  // Agent 0 moves 10 m/s along +x for 12 s: ends 80 m from agent 1.
  StepResult r;
  for (int k = 0; k < 12; ++k) r = step(m, s, {2, 0});
  EXPECT_NEAR(s.positions[1].x - s.positions[0].x, 80.0, 1e-9);
  EXPECT_NEAR(r.terms[0].spacing, 1.0 - 5.0 / 75.0, 1e-9);
  r = step(m, s, {1, 0});  // 5 m more: exactly the target distance
  EXPECT_NEAR(r.terms[0].spacing, 1.0, 1e-9);
  EXPECT_NEAR(r.mean_reward, 2.0 / 3.0 - 1.0, 1e-9);
  EXPECT_EQ(r.round, 12u);
  EXPECT_EQ(s.round, 13u);
  EXPECT_EQ(r.neighbours, neighbours(m, s));
  EXPECT_DOUBLE_EQ(r.zeta[1], zeta(m, s, s.positions[1]));
}

TEST(WorldReset, UniformCentrePerAxis) {
  config::WorldConfig cfg;
  cfg.phenomena[0].center_uniform = {1000, 1100, 0, 50};
  const Model m{cfg};
  double x_hi = 0, y_hi = 0;
  for (uint32_t ep = 0; ep < 100; ++ep) {
    const Vec2 c = reset(m, 5, ep).phenomena[0].center;
    EXPECT_GE(c.x, 1000.0);
    EXPECT_LE(c.x, 1100.0);
    EXPECT_GE(c.y, 0.0);
    EXPECT_LE(c.y, 50.0);
    x_hi = std::max(x_hi, c.x);
    y_hi = std::max(y_hi, c.y);
  }
  EXPECT_GT(x_hi, 1080.0);
  EXPECT_GT(y_hi, 40.0);
}

}  // namespace
}  // namespace firl::world
