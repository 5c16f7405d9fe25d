// The agent core: Γ on hand-built cases, export validation and timeouts, early exports in
// synchronous mode, the policies, ε-greedy determinism and the learned policy's argmax.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "agent/agent_core.hpp"
#include "agent/exchange.hpp"
#include "agent/field_following.hpp"
#include "agent/firl_program.hpp"
#include "agent/learned_policy.hpp"
#include "coordinator/neighbourhood.hpp"
#include "coordinator/world.hpp"
#include "policy/qnet_eigen.hpp"

namespace firl::agent {
namespace {

constexpr double kPi = 3.14159265358979323846;

AgentCore make_core(uint32_t id, std::unique_ptr<Policy> policy = nullptr,
                    config::FeatureSet fs = config::FeatureSet::kFirl) {
  if (!policy) policy = std::make_unique<FieldFollowingPolicy>();
  return AgentCore(id, config::AgentConfig{}, config::WorldConfig{}, fs, std::move(policy));
}

Perception perception(uint32_t id, uint32_t round, Vec2 pos, double zeta,
                      std::vector<NeighbourSense> nbrs = {}, uint32_t episode = 0) {
  Perception p;
  p.episode = episode;
  p.round = round;
  p.agent_id = id;
  p.position = pos;
  p.zeta = zeta;
  p.neighbours = std::move(nbrs);
  return p;
}

Export good_export(uint32_t id, uint32_t round, uint32_t episode = 0) {
  Export e;
  e.agent_id = id;
  e.episode = episode;
  e.round = round;
  e.position = {10, 20};
  e.zeta = 0.5;
  e.distance = kInfinity;
  e.features = {0.f, 0.f, 0.5f};
  return e;
}

// Perceptions of agents on a static layout: neighbours within `range`, rel = x_u - x_v.
std::vector<Perception> perceive(const std::vector<Vec2>& pos, const std::vector<double>& zeta,
                                 uint32_t round, double range, uint32_t episode = 0) {
  std::vector<Perception> out;
  for (uint32_t v = 0; v < pos.size(); ++v) {
    std::vector<NeighbourSense> nbrs;
    for (uint32_t u = 0; u < pos.size(); ++u) {
      const Vec2 rel = vec::sub(pos[u], pos[v]);
      if (u != v && vec::norm(rel) <= range) nbrs.push_back({u, rel});
    }
    out.push_back(perception(v, round, pos[v], zeta[v], nbrs, episode));
  }
  return out;
}

InProcessSwarm field_following_swarm(uint32_t n) {
  return InProcessSwarm(n, config::AgentConfig{}, config::WorldConfig{}, config::FeatureSet::kFirl,
                        [](uint32_t) { return std::make_unique<FieldFollowingPolicy>(); });
}

// ---------------------------------------------------------------------------------------------
// Γ

TEST(FirlProgram, ThreeAgentsSourceThetaAndFeatures) {
  // A line: 0 at x=0 (ζ 0.5), 1 at x=100 (ζ 0.3), 2 at x=200 (ζ 0.1, outside); range 150.
  const std::vector<Vec2> pos = {{0, 0}, {100, 0}, {200, 0}};
  const std::vector<double> zeta = {0.5, 0.3, 0.1};
  InProcessSwarm swarm = field_following_swarm(3);
  swarm.start_episode(0, 1, 0.0f);

  // Round 1: no neighbour exports yet; both agents inside are sources of themselves.
  swarm.step(perceive(pos, zeta, 1, 150));
  const auto& e1 = swarm.exports();
  EXPECT_TRUE(e1[0].source);
  EXPECT_TRUE(e1[1].source);
  EXPECT_FALSE(e1[2].source);
  EXPECT_EQ(e1[2].distance, kInfinity);
  EXPECT_EQ(e1[2].theta.x, 0.0);

  // Round 2: agent 1 sees the larger ζ of agent 0; agent 2 follows agent 1's round-1 export.
  swarm.step(perceive(pos, zeta, 2, 150));
  const auto& e2 = swarm.exports();
  EXPECT_TRUE(e2[0].source);
  EXPECT_FALSE(e2[1].source);
  EXPECT_DOUBLE_EQ(e2[1].distance, 100.0);
  EXPECT_DOUBLE_EQ(e2[1].theta.x, -100.0);
  EXPECT_DOUBLE_EQ(e2[2].distance, 100.0);
  EXPECT_DOUBLE_EQ(e2[2].theta.x, -100.0);

  // Round 3: θ_2 = θ_1 + (x_1 - x_2) points at agent 0.
  swarm.step(perceive(pos, zeta, 3, 150));
  const auto& e3 = swarm.exports();
  EXPECT_DOUBLE_EQ(e3[2].distance, 200.0);
  EXPECT_DOUBLE_EQ(e3[2].theta.x, -200.0);
  EXPECT_DOUBLE_EQ(e3[2].theta.y, 0.0);
  // FIRL features (θx/R, θy/R, ζ), R = 300.
  ASSERT_EQ(e3[2].features.size(), 3u);
  EXPECT_FLOAT_EQ(e3[2].features[0], static_cast<float>(-200.0 / 300.0));
  EXPECT_FLOAT_EQ(e3[2].features[1], 0.0f);
  EXPECT_FLOAT_EQ(e3[2].features[2], 0.1f);
  EXPECT_EQ(e3[0].features, (std::vector<float>{0.f, 0.f, 0.5f}));
}

// An export goes to its perception's audience only; an empty audience means every other agent.
TEST(InProcessDelivery, ExportsReachTheirAudienceOnly) {
  const std::vector<Vec2> pos = {{0, 0}, {100, 0}, {200, 0}};
  const std::vector<double> zeta = {0.5, 0.3, 0.1};
  auto rounds = [&](std::vector<uint32_t> audience_of_0) {
    InProcessSwarm swarm = field_following_swarm(3);
    swarm.start_episode(0, 1, 0.0f);
    std::vector<Perception> p = perceive(pos, zeta, 1, 150);
    p[0].audience = audience_of_0;  // agents 1 and 2 name none: theirs go to everyone
    swarm.step(p);
    swarm.step(perceive(pos, zeta, 2, 150));
    return swarm.exports();
  };
  // Agent 1 senses agent 0: it follows 0's round-1 export when it got it.
  const std::vector<Export> to_1 = rounds({1});
  EXPECT_FALSE(to_1[1].source);
  EXPECT_DOUBLE_EQ(to_1[1].distance, 100.0);
  const std::vector<Export> to_2 = rounds({2});
  EXPECT_TRUE(to_2[1].source);  // no export of agent 0 in its table: a source of itself
  EXPECT_EQ(to_2[1].distance, 0.0);
  // The others' exports still reach everyone: agent 2 follows agent 1 in both.
  EXPECT_DOUBLE_EQ(to_1[2].distance, 100.0);
  EXPECT_DOUBLE_EQ(to_2[2].distance, 100.0);
  // Unknown ids and the sender itself in an audience are skipped.
  const std::vector<Export> odd = rounds({0, 7, 1});
  EXPECT_DOUBLE_EQ(odd[1].distance, 100.0);
  // The table of an agent left out holds nothing of the sender, and nothing was rejected.
  InProcessSwarm swarm = field_following_swarm(3);
  swarm.start_episode(0, 1, 0.0f);
  std::vector<Perception> p = perceive(pos, zeta, 1, 150);
  p[0].audience = {1};
  swarm.step(p);
  EXPECT_NE(swarm.agents()[1].table().find(0), nullptr);
  EXPECT_EQ(swarm.agents()[2].table().find(0), nullptr);
  EXPECT_NE(swarm.agents()[2].table().find(1), nullptr);
  for (const AgentCore& a : swarm.agents()) EXPECT_EQ(a.rejected().total(), 0u) << a.id();
  // With audiences named, an empty one reaches nobody.
  InProcessSwarm named = field_following_swarm(3);
  named.set_audiences_named(true);
  named.start_episode(0, 1, 0.0f);
  p[0].audience = {};
  p[1].audience = {0, 2};
  p[2].audience = {1};
  named.step(p);
  EXPECT_EQ(named.agents()[1].table().find(0), nullptr);
  EXPECT_EQ(named.agents()[2].table().find(0), nullptr);
  EXPECT_NE(named.agents()[0].table().find(1), nullptr);
  EXPECT_NE(named.agents()[1].table().find(2), nullptr);
  EXPECT_EQ(named.agents()[0].table().find(2), nullptr);
}

// In a moving world, exports delivered to the audiences the coordinator names
// (config::export_audience) give the rounds a broadcast gives, as neighbourhoods change.
TEST(InProcessDelivery, AudiencesGiveTheBroadcastsRoundsInAMovingWorld) {
  config::Config cfg;
  cfg.world.speeds = {0.0, 40.0, 80.0};  // fast: neighbours come and go every few rounds
  const world::Model model(cfg.world);
  const uint32_t n = model.num_agents();
  world::State state = world::reset(model, 7, 0);
  auto swarm = [&] {
    InProcessSwarm s(n, cfg.agent, cfg.world, config::FeatureSet::kFirl,
                     [](uint32_t) { return std::make_unique<FieldFollowingPolicy>(); });
    s.start_episode(0, 7, 0.0f);
    return s;
  };
  InProcessSwarm scoped = swarm(), broadcast = swarm();
  scoped.set_audiences_named(true);  // as the coordinator's in-process link
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(model.num_actions()) - 1);
  world::Neighbours before;
  int new_neighbours = 0;
  for (uint32_t r = 0; r < 150; ++r) {
    const world::Neighbours nbrs = world::neighbours(model, state);
    std::vector<Perception> all(n);
    for (uint32_t i = 0; i < n; ++i) {
      all[i] = world::perceive(model, state, nbrs, i);
      all[i].round = r;
      if (!before.empty())
        for (uint32_t u : nbrs[i])
          new_neighbours += std::find(before[i].begin(), before[i].end(), u) == before[i].end();
    }
    before = nbrs;
    std::vector<Perception> named = all;
    const auto audience = world::radius_neighbours(state.positions, config::export_audience(cfg));
    for (uint32_t i = 0; i < n; ++i) named[i].audience = audience[i];
    const std::vector<Decision> ds = scoped.step(named), db = broadcast.step(all);
    for (uint32_t i = 0; i < n; ++i) {
      const Export &a = scoped.exports()[i], &b = broadcast.exports()[i];
      ASSERT_EQ(a.source, b.source) << "round " << r << ", agent " << i;
      ASSERT_EQ(a.distance, b.distance) << "round " << r << ", agent " << i;
      ASSERT_EQ(a.features, b.features) << "round " << r << ", agent " << i;
      ASSERT_EQ(ds[i].action, db[i].action) << "round " << r << ", agent " << i;
      ASSERT_EQ(ds[i].q_values, db[i].q_values) << "round " << r << ", agent " << i;
    }
    std::vector<uint16_t> actions(n);
    for (uint16_t& a : actions) a = static_cast<uint16_t>(pick(rng));
    world::step(model, state, actions);
  }
  EXPECT_GT(new_neighbours, 50);  // the rounds did meet new neighbours
}

TEST(FirlProgram, NoFieldFeatures) {
  AgentCore core = make_core(0, nullptr, config::FeatureSet::kNoField);
  const Export e = core.begin_round(perception(0, 1, {250, 750}, 0.3));
  EXPECT_EQ(e.features, (std::vector<float>{0.25f, 0.75f, 0.3f}));
}

TEST(FirlProgram, LatticeThetaPointsToTheMaximum) {
  // The case-study lattice, no jitter, one Gaussian on agent 12 at (500, 500).
  std::vector<Vec2> pos;
  std::vector<double> zeta;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c) {
      pos.push_back({100.0 + 200 * c, 100.0 + 200 * r});
      const double dx = pos.back().x - 500, dy = pos.back().y - 500;
      zeta.push_back(std::exp(-(dx * dx + dy * dy) / (2 * 100.0 * 100.0)));
    }
  InProcessSwarm swarm = field_following_swarm(25);
  swarm.start_episode(0, 1, 0.0f);
  for (uint32_t k = 1; k <= 6; ++k) swarm.step(perceive(pos, zeta, k, 300));
  for (uint32_t v = 0; v < 25; ++v) {
    const Export& e = swarm.exports()[v];
    EXPECT_EQ(e.source, v == 12) << v;
    EXPECT_NEAR(e.theta.x, 500 - pos[v].x, 1e-9) << v;
    EXPECT_NEAR(e.theta.y, 500 - pos[v].y, 1e-9) << v;
  }
}

// ---------------------------------------------------------------------------------------------
// Export validation, timeouts, early exports

TEST(AcceptExport, MalformedExportsAreRejectedAndCounted) {
  AgentCore core = make_core(0);
  core.start_episode(2, 7, 0.0f);
  core.begin_round(perception(0, 5, {0, 0}, 0.1, {{1, {10, 0}}}, 2));

  EXPECT_TRUE(core.accept_export(good_export(1, 5, 2)));
  Export e = good_export(0, 5, 2);
  EXPECT_FALSE(core.accept_export(e));  // self
  e = good_export(25, 5, 2);
  EXPECT_FALSE(core.accept_export(e));  // unknown: outside the 25-agent swarm
  e = good_export(2, 5, 2);
  e.zeta = std::nan("");
  EXPECT_FALSE(core.accept_export(e));  // NaN
  e = good_export(2, 5, 2);
  e.theta.y = kInfinity;
  EXPECT_FALSE(core.accept_export(e));  // inf
  e = good_export(2, 5, 2);
  e.features[1] = std::nanf("");
  EXPECT_FALSE(core.accept_export(e));  // NaN feature
  e = good_export(2, 5, 2);
  e.distance = -1;
  EXPECT_FALSE(core.accept_export(e));  // negative distance
  e = good_export(2, 5, 2);
  e.features = {1.f, 2.f};
  EXPECT_FALSE(core.accept_export(e));  // wrong feature size
  e.features.clear();
  EXPECT_FALSE(core.accept_export(e));
  EXPECT_FALSE(core.accept_export(good_export(1, 5, 2)));  // duplicate round
  EXPECT_FALSE(core.accept_export(good_export(1, 4, 2)));  // old round
  EXPECT_FALSE(core.accept_export(good_export(3, 5, 1)));  // past episode
  EXPECT_FALSE(core.accept_export(good_export(3, 5, 4)));  // beyond the next episode

  const Rejections& r = core.rejected();
  EXPECT_EQ(r.self_sender, 1u);
  EXPECT_EQ(r.unknown_sender, 1u);
  EXPECT_EQ(r.non_finite, 4u);
  EXPECT_EQ(r.feature_size, 2u);
  EXPECT_EQ(r.old_round, 2u);
  EXPECT_EQ(r.wrong_episode, 2u);
  EXPECT_EQ(r.total(), 12u);
  // Only the good one is stored; d = +inf (no source) is a valid value.
  EXPECT_EQ(core.table().size(), 1u);
  EXPECT_NE(core.table().find(1), nullptr);
}

TEST(AcceptExport, NeighbourDropsOutAfterTimeoutRounds) {
  AgentCore core = make_core(0);  // timeout: 3 rounds, 5 s
  const std::vector<NeighbourSense> nbrs = {{1, {50, 0}}};
  for (uint32_t k = 1; k <= 3; ++k) {
    core.begin_round(perception(0, k, {0, 0}, 0.1, nbrs));
    ASSERT_TRUE(core.accept_export(good_export(1, k)));
  }
  // Silent from round 4 on: its round-3 export lasts through round 6.
  for (uint32_t k = 4; k <= 6; ++k) {
    core.begin_round(perception(0, k, {0, 0}, 0.1, nbrs));
    EXPECT_NE(core.table().find(1), nullptr) << "round " << k;
  }
  core.begin_round(perception(0, 7, {0, 0}, 0.1, nbrs));
  EXPECT_EQ(core.table().find(1), nullptr);
}

TEST(AcceptExport, NeighbourDropsOutAfterTimeoutSeconds) {
  AgentCore core = make_core(0);
  core.set_synchronous(false);
  const std::vector<NeighbourSense> nbrs = {{1, {50, 0}}};
  core.begin_round(perception(0, 1, {0, 0}, 0.1, nbrs), 10.0);
  ASSERT_TRUE(core.accept_export(good_export(1, 1), 10.5));
  core.begin_round(perception(0, 2, {0, 0}, 0.1, nbrs), 15.5);
  EXPECT_NE(core.table().find(1), nullptr);
  core.begin_round(perception(0, 3, {0, 0}, 0.1, nbrs), 15.6);
  EXPECT_EQ(core.table().find(1), nullptr);
}

TEST(AcceptExport, SynchronousModeHoldsExportsOfRoundsNotYetBegun) {
  AgentCore core = make_core(0);
  const std::vector<NeighbourSense> nbrs = {{1, {100, 0}}};
  Export r1 = good_export(1, 1);  // round 1: not a source
  Export r2 = good_export(1, 2);  // round 2: a source
  r2.source = true;
  r2.distance = 0;

  // Agent 1's round-1 export arrives before this agent's round 1, its round-2 one during round 1.
  EXPECT_TRUE(core.accept_export(r1));
  core.begin_round(perception(0, 1, {0, 0}, 0.1, nbrs));
  EXPECT_TRUE(core.accept_export(r2));
  EXPECT_EQ(core.table().find(1)->round, 1u);

  // Round 2 reads the round-1 export, round 3 the round-2 one.
  EXPECT_EQ(core.begin_round(perception(0, 2, {0, 0}, 0.1, nbrs)).distance, kInfinity);
  EXPECT_DOUBLE_EQ(core.begin_round(perception(0, 3, {0, 0}, 0.1, nbrs)).distance, 100.0);
  EXPECT_EQ(core.rejected().total(), 0u);
}

TEST(AcceptExport, NextEpisodeExportIsHeldUntilItStarts) {
  AgentCore core = make_core(0);
  core.start_episode(1, 3, 0.0f);
  Export e = good_export(1, 1, 2);
  e.distance = 0;
  EXPECT_TRUE(core.accept_export(e));
  EXPECT_EQ(core.table().size(), 0u);
  core.start_episode(2, 3, 0.0f);
  core.begin_round(perception(0, 1, {0, 0}, 0.1, {{1, {40, 0}}}, 2));
  EXPECT_DOUBLE_EQ(core.begin_round(perception(0, 2, {0, 0}, 0.1, {{1, {40, 0}}}, 2)).distance, 40.0);
}

TEST(BeginRound, BadPerceptionThrowsAndChangesNothing) {
  AgentCore core = make_core(3);
  EXPECT_THROW(core.begin_round(perception(4, 1, {0, 0}, 0.1)), std::invalid_argument);
  EXPECT_THROW(core.begin_round(perception(3, 1, {0, 0}, 0.1, {}, 9)), std::invalid_argument);
  EXPECT_THROW(core.begin_round(perception(3, 1, {std::nan(""), 0}, 0.1)), std::invalid_argument);
  EXPECT_THROW(core.decide({}), std::logic_error);
}

// ---------------------------------------------------------------------------------------------
// Policies

Choice field_following(double zeta, Vec2 theta, std::vector<NeighbourSense> nbrs) {
  static const config::WorldConfig world;
  const Perception p = perception(0, 1, {0, 0}, zeta, std::move(nbrs));
  Export self;
  self.zeta = zeta;
  self.theta = theta;
  const std::vector<const Export*> none;
  FieldFollowingPolicy policy;
  return policy.choose(DecisionContext{p, self, none, world});
}

uint16_t action(uint32_t heading, uint32_t speed) { return action_index(heading, speed, 3); }

TEST(FieldFollowing, OutsideMovesAlongThetaAtFullSpeed) {
  // θ at 60°: heading 3 (k·20°), speed index 2 (10 m/s).
  const Vec2 theta{100 * std::cos(kPi / 3), 100 * std::sin(kPi / 3)};
  EXPECT_EQ(field_following(0.1, theta, {}).action, action(3, 2));
  EXPECT_EQ(field_following(0.1, {-1, -0.01}, {}).action, action(9, 2));  // ~180°
  EXPECT_EQ(field_following(0.1, {0.1, -3}, {}).action, action(14, 2));   // ~272° -> 280°
}

TEST(FieldFollowing, OutsideWithoutFieldHoldsOrKeepsClear) {
  EXPECT_EQ(field_following(0.1, {0, 0}, {}).action, action(0, 0));
  EXPECT_EQ(field_following(0.1, {0, 0}, {{1, {100, 0}}}).action, action(0, 0));
  EXPECT_EQ(field_following(0.1, {0, 0}, {{1, {30, 0}}}).action, action(9, 2));  // away: 180°
}

TEST(FieldFollowing, InsideKeepsTheTargetDistance) {
  // Too close (d* = 75): away from the nearest neighbour (the one at 40 m, at 80°): 260°.
  const Vec2 at80{40 * std::cos(4 * kPi / 9), 40 * std::sin(4 * kPi / 9)};
  EXPECT_EQ(field_following(0.5, {0, 50}, {{2, {200, 0}}, {1, at80}}).action, action(13, 2));
  // Near d*: hold.
  EXPECT_EQ(field_following(0.5, {0, 50}, {{1, {80, 0}}}).action, action(0, 0));
  // Far, toward it along θ's side: move toward (0°).
  EXPECT_EQ(field_following(0.5, {50, 50}, {{1, {150, 0}}}).action, action(0, 2));
  // Far, but toward it leads away from the source: hold.
  EXPECT_EQ(field_following(0.5, {-50, 0}, {{1, {150, 0}}}).action, action(0, 0));
  // A source (θ = 0) may close in.
  EXPECT_EQ(field_following(0.5, {0, 0}, {{1, {150 * std::cos(2 * kPi / 3), 150 * std::sin(2 * kPi / 3)}}}).action,
            action(6, 2));
  // No neighbour: hold.
  EXPECT_EQ(field_following(0.5, {10, 0}, {}).action, action(0, 0));
}

TEST(FieldFollowing, CoreMovesTowardTheta) {
  // Agent 0 outside; agent 1 a source at 60°, 100 m away.
  const std::vector<Vec2> pos = {{0, 0}, {100 * std::cos(kPi / 3), 100 * std::sin(kPi / 3)}};
  InProcessSwarm swarm = field_following_swarm(2);
  swarm.start_episode(0, 1, 0.0f);
  std::vector<Decision> d = swarm.step(perceive(pos, {0.1, 0.9}, 1, 300));
  EXPECT_EQ(d[0].action, action(0, 0));  // no field yet: hold
  d = swarm.step(perceive(pos, {0.1, 0.9}, 2, 300));
  EXPECT_EQ(d[0].action, action(3, 2));
  EXPECT_FALSE(d[0].explored);
  EXPECT_EQ(d[0].policy_version, 0u);
  EXPECT_EQ(d[0].features, swarm.exports()[0].features);
}

// ---------------------------------------------------------------------------------------------
// Exploration

std::vector<Decision> run_alone(AgentCore& core, uint32_t rounds, uint32_t episode = 0) {
  std::vector<Decision> out;
  for (uint32_t k = 1; k <= rounds; ++k)
    out.push_back(core.round(perception(core.id(), k, {0, 0}, 0.5, {}, episode), {}).second);
  return out;
}

TEST(Exploration, EpsilonOneIsSeededAndIdenticalAcrossCores) {
  AgentCore a = make_core(4), b = make_core(4), other_seed = make_core(4), other_agent = make_core(5);
  a.start_episode(3, 99, 1.0f);
  b.start_episode(3, 99, 1.0f);
  other_seed.start_episode(3, 100, 1.0f);
  other_agent.start_episode(3, 99, 1.0f);
  const auto da = run_alone(a, 100, 3), db = run_alone(b, 100, 3);
  const auto ds = run_alone(other_seed, 100, 3), dg = run_alone(other_agent, 100, 3);
  std::vector<int> counts(54, 0);
  int same_seed_diff = 0, other_diff = 0, agent_diff = 0;
  for (size_t i = 0; i < da.size(); ++i) {
    EXPECT_TRUE(da[i].explored);
    ASSERT_LT(da[i].action, 54);
    ++counts[da[i].action];
    same_seed_diff += da[i].action != db[i].action;
    other_diff += da[i].action != ds[i].action;
    agent_diff += da[i].action != dg[i].action;
  }
  EXPECT_EQ(same_seed_diff, 0);
  EXPECT_GT(other_diff, 50);
  EXPECT_GT(agent_diff, 50);
  EXPECT_GT(std::count_if(counts.begin(), counts.end(), [](int c) { return c > 0; }), 30);

  // A new episode restarts the stream from (seed, id, episode).
  a.start_episode(3, 99, 1.0f);
  EXPECT_EQ(run_alone(a, 100, 3)[17].action, da[17].action);
}

TEST(Exploration, EpsilonZeroNeverExplores) {
  AgentCore a = make_core(1);
  a.start_episode(0, 5, 0.0f);
  for (const Decision& d : run_alone(a, 50)) EXPECT_FALSE(d.explored);
}

TEST(Exploration, InProcessSwarmIsDeterministic) {
  std::vector<Vec2> pos;
  std::vector<double> zeta;
  for (int i = 0; i < 9; ++i) {
    pos.push_back({100.0 * (i % 3), 100.0 * (i / 3)});
    zeta.push_back(0.1 * i);
  }
  auto run = [&](uint64_t seed) {
    InProcessSwarm s = field_following_swarm(9);
    s.start_episode(1, seed, 0.5f);
    std::vector<uint16_t> actions;
    for (uint32_t k = 1; k <= 20; ++k)
      for (const Decision& d : s.step(perceive(pos, zeta, k, 150, 1))) actions.push_back(d.action);
    return actions;
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));
}

TEST(Exploration, ArrivalOrderDoesNotChangeTheTrajectory) {
  // As over DDS: agents begin their rounds in a shuffled order and every export reaches everyone
  // at once, so many arrive before the receiver's own begin_round of that round (held back).
  std::vector<Vec2> pos;
  std::vector<double> zeta;
  for (int i = 0; i < 9; ++i) {
    pos.push_back({90.0 * (i % 3), 110.0 * (i / 3)});
    zeta.push_back(0.5 + 0.05 * ((i * 5) % 9) - 0.2);
  }
  InProcessSwarm reference = field_following_swarm(9);
  reference.start_episode(2, 77, 0.3f);
  std::vector<AgentCore> cores;
  for (uint32_t i = 0; i < 9; ++i) cores.push_back(make_core(i));
  for (AgentCore& c : cores) c.start_episode(2, 77, 0.3f);

  SplitMix64 order_rng(5);
  for (uint32_t k = 1; k <= 8; ++k) {
    const std::vector<Perception> ps = perceive(pos, zeta, k, 150, 2);
    const std::vector<Decision> want = reference.step(ps);
    std::vector<uint32_t> order = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    for (uint32_t i = 8; i > 0; --i) std::swap(order[i], order[order_rng.below(i + 1)]);
    std::vector<Export> exports(9);
    for (uint32_t i : order) {
      exports[i] = cores[i].begin_round(ps[i]);
      for (AgentCore& c : cores)
        if (c.id() != i) {
          ASSERT_TRUE(c.accept_export(exports[i]));
        }
    }
    for (uint32_t i = 0; i < 9; ++i) {
      const Decision d = cores[i].decide(exports);
      EXPECT_EQ(d.action, want[i].action) << "round " << k << " agent " << i;
      EXPECT_EQ(d.explored, want[i].explored);
      EXPECT_EQ(exports[i].distance, reference.exports()[i].distance);
      EXPECT_EQ(exports[i].features, reference.exports()[i].features);
    }
  }
}

TEST(RandomPolicy, SeededPerAgentAndEpisode) {
  AgentCore a = make_core(2, std::make_unique<RandomPolicy>());
  AgentCore b = make_core(2, std::make_unique<RandomPolicy>(12345));  // reseeded by the core
  a.start_episode(1, 8, 0.0f);
  b.start_episode(1, 8, 0.0f);
  const auto da = run_alone(a, 30, 1), db = run_alone(b, 30, 1);
  int distinct = 0;
  for (size_t i = 0; i < da.size(); ++i) {
    EXPECT_EQ(da[i].action, db[i].action);
    EXPECT_FALSE(da[i].explored);
    distinct += i > 0 && da[i].action != da[i - 1].action;
  }
  EXPECT_GT(distinct, 20);
}

// ---------------------------------------------------------------------------------------------
// Learned policy

policy::Weights tiny_weights(const std::string& arch, uint32_t version, uint32_t actions = 54) {
  policy::Weights w;
  w.version = version;
  w.spec.arch = arch;
  w.spec.feature_set = "firl";
  w.spec.in = 3;
  w.spec.hidden = 8;
  w.spec.hidden2 = 6;
  w.spec.actions = actions;
  SplitMix64 rng(version * 7919 + 1);
  for (const auto& [name, shape] : policy::expected_tensors(w.spec)) {
    Tensor t;
    t.name = name;
    t.shape = shape;
    size_t n = 1;
    for (uint32_t s : shape) n *= s;
    for (size_t i = 0; i < n; ++i) t.data.push_back(static_cast<float>(2 * rng.uniform() - 1));
    w.tensors.push_back(std::move(t));
  }
  return w;
}

void expect_argmax_of_network(const std::string& arch) {
  auto net = std::make_shared<const policy::EigenQNet>(tiny_weights(arch, 7));
  const std::vector<Vec2> pos = {{0, 0}, {100, 0}, {0, 120}};
  const std::vector<double> zeta = {0.1, 0.9, 0.4};
  InProcessSwarm swarm(3, config::AgentConfig{}, config::WorldConfig{}, config::FeatureSet::kFirl,
                       [](uint32_t) { return std::make_unique<LearnedPolicy>(config::FeatureSet::kFirl, 54); });
  swarm.start_episode(0, 1, 0.0f);
  swarm.set_network(net);
  for (uint32_t k = 1; k <= 3; ++k) {
    const std::vector<Decision> d = swarm.step(perceive(pos, zeta, k, 300));
    const auto& ex = swarm.exports();
    // Agent 0's Q-values on its features and its neighbours' features of this round (id order).
    const std::vector<float> q = net->q_values(ex[0].features, {&ex[1].features, &ex[2].features});
    ASSERT_EQ(d[0].q_values.size(), 54u);
    for (size_t a = 0; a < q.size(); ++a) EXPECT_FLOAT_EQ(d[0].q_values[a], q[a]);
    const auto best = static_cast<uint16_t>(std::max_element(q.begin(), q.end()) - q.begin());
    EXPECT_EQ(d[0].action, best);
    EXPECT_FALSE(d[0].explored);
    EXPECT_EQ(d[0].policy_version, 7u);
  }
}

TEST(LearnedPolicy, EpsilonZeroTakesArgmaxGnn) { expect_argmax_of_network("gnn"); }
TEST(LearnedPolicy, EpsilonZeroTakesArgmaxMlp) { expect_argmax_of_network("mlp"); }

TEST(LearnedPolicy, FallsBackToFieldFollowingAndSwapsNetworks) {
  AgentCore core = make_core(0, std::make_unique<LearnedPolicy>(config::FeatureSet::kFirl, 54));
  ASSERT_NE(core.learned_policy(), nullptr);
  Decision d = core.round(perception(0, 1, {0, 0}, 0.5), {}).second;
  EXPECT_EQ(d.policy_version, 0u);
  EXPECT_TRUE(d.q_values.empty());

  core.learned_policy()->set_network(std::make_shared<const policy::EigenQNet>(tiny_weights("gnn", 3)));
  d = core.round(perception(0, 2, {0, 0}, 0.5), {}).second;
  EXPECT_EQ(d.policy_version, 3u);
  EXPECT_EQ(d.q_values.size(), 54u);

  // A network that does not fit is refused and the current one kept.
  EXPECT_THROW(core.learned_policy()->set_network(
                   std::make_shared<const policy::EigenQNet>(tiny_weights("gnn", 4, 10))),
               std::invalid_argument);
  EXPECT_EQ(core.policy().version(), 3u);
  EXPECT_EQ(make_core(1).learned_policy(), nullptr);
}

}  // namespace
}  // namespace firl::agent
