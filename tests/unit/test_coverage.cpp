// Unit tests of coverage and metrics: shapes with an analytic answer, a brute-force raster, the
// mask cache, zones and the learner's graph step.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "coordinator/coverage.hpp"
#include "coordinator/world.hpp"

namespace firl::world {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Phenomenon radius for A = 1, sigma = 100, tau = 0.18, and its area.
const double kRp = 100.0 * std::sqrt(2.0 * std::log(1.0 / 0.18));
const double kAreaP = kPi * kRp * kRp;
constexpr double kR = 37.5;  // disc radius omega / 2
// The design asks for 0.5 % absolute; the raster of 1 m cells does ten times better, and the
// tighter bound catches errors that are small only because the disc is small next to P.
constexpr double kSpec = 0.005;
constexpr double kTight = 0.0005;

// Area of the intersection of two discs of radii r1, r2 with centres d apart.
double lens(double r1, double r2, double d) {
  if (d >= r1 + r2) return 0.0;
  if (d <= std::abs(r1 - r2)) return kPi * std::min(r1, r2) * std::min(r1, r2);
  const double a1 = r1 * r1 * std::acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1));
  const double a2 = r2 * r2 * std::acos((d * d + r2 * r2 - r1 * r1) / (2 * d * r2));
  const double k = 0.5 * std::sqrt((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2));
  return a1 + a2 - k;
}

// `n` agents (placed by the test), one static phenomenon at (750, 750).
struct Fixture {
  explicit Fixture(uint32_t n, double cell = 1.0) : model(make(n, cell)), state(reset(model, 1, 0)) {}
  static config::WorldConfig make(uint32_t n, double cell) {
    config::WorldConfig cfg;
    cfg.lattice_rows = 1;
    cfg.lattice_cols = n;
    cfg.jitter = 0;
    cfg.coverage_cell = cell;
    return cfg;
  }
  Metrics measure() { return raster.measure(model, state); }
  Model model;
  State state;
  CoverageRaster raster;
};

// Reference: every cell of a square around everything, evaluated directly.
struct Brute {
  int64_t covered = 0, area = 0;
};
Brute brute_force(const Model& m, const State& s, double x0, double y0, double x1, double y1) {
  const double h = m.config().coverage_cell, r = m.config().coverage_range / 2;
  Brute b;
  for (auto iy = static_cast<int64_t>(std::floor(y0 / h)); (iy + 0.5) * h < y1; ++iy) {
    for (auto ix = static_cast<int64_t>(std::floor(x0 / h)); (ix + 0.5) * h < x1; ++ix) {
      const double x = (ix + 0.5) * h, y = (iy + 0.5) * h;
      if (zeta(m, s, {x, y}) <= m.threshold()) continue;
      ++b.area;
      for (const Vec2& a : s.positions) {
        if ((x - a.x) * (x - a.x) + (y - a.y) * (y - a.y) <= r * r) {
          ++b.covered;
          break;
        }
      }
    }
  }
  return b;
}

TEST(Coverage, PhenomenonAreaIsTheDisc) {
  Fixture f(1);
  f.state.positions[0] = {5000, 5000};
  const Metrics m = f.measure();
  EXPECT_NEAR(m.area / kAreaP, 1.0, 0.001);
  EXPECT_EQ(m.coverage, 0.0);  // far-away disc
  EXPECT_EQ(m.inside, 0u);
  EXPECT_TRUE(m.zones.empty());
}

TEST(Coverage, OneDiscFullyInside) {
  Fixture f(1);
  for (Vec2 p : {Vec2{750, 750}, Vec2{850.3, 700.7}, Vec2{750 - kRp + kR + 0.5, 750}}) {
    f.state.positions[0] = p;
    const Metrics m = f.measure();
    const double expected = kPi * kR * kR / kAreaP;
    EXPECT_NEAR(m.coverage, expected, kTight) << p.x << "," << p.y;
    EXPECT_NEAR(m.covered_area / (kPi * kR * kR), 1.0, 0.01);
    EXPECT_EQ(m.inside, 1u);
  }
}

TEST(Coverage, DiscOnTheBoundaryIsALens) {
  Fixture f(1);
  for (double angle : {0.0, 0.7, 2.0, 4.0}) {
    f.state.positions[0] = {750 + kRp * std::cos(angle), 750 + kRp * std::sin(angle)};
    const double expected = lens(kRp, kR, kRp) / kAreaP;  // a little under half the disc
    EXPECT_LT(lens(kRp, kR, kRp), 0.5 * kPi * kR * kR);
    EXPECT_NEAR(f.measure().coverage, expected, kTight) << angle;
  }
}

TEST(Coverage, TwoOverlappingDiscsCountTheUnion) {
  Fixture f(2);
  for (double d : {0.0, 10.0, 40.0, 74.0, 75.0, 100.0}) {
    f.state.positions[0] = {700, 760};
    f.state.positions[1] = {700 + d * 0.6, 760 + d * 0.8};
    const double uni = 2 * kPi * kR * kR - lens(kR, kR, d);
    EXPECT_NEAR(f.measure().coverage, uni / kAreaP, kTight) << "d = " << d;
  }
}

TEST(Coverage, FarAwayAndJustOutsideAreZero) {
  Fixture f(2);
  f.state.positions[0] = {-1e6, 3e7};
  f.state.positions[1] = {750 + kRp + kR + 0.5, 750};
  EXPECT_EQ(f.measure().coverage, 0.0);
  f.state.positions[1] = {1e300, -1e300};
  EXPECT_EQ(f.measure().coverage, 0.0);
}

TEST(Coverage, DenseGridCoversEverything) {
  config::WorldConfig cfg;
  cfg.lattice_rows = cfg.lattice_cols = 11;  // 500 ... 1000, spacing 50 < r sqrt(2)
  cfg.lattice_spacing = 50;
  cfg.lattice_origin_x = cfg.lattice_origin_y = 500;
  cfg.jitter = 0;
  const Model model{cfg};
  const State state = reset(model, 1, 0);
  CoverageRaster raster;
  const Metrics m = raster.measure(model, state);
  EXPECT_NEAR(m.coverage, 1.0, kTight);
  EXPECT_EQ(m.inside, 45u);  // lattice points (i, j) * 50 m from the centre with i^2 + j^2 <= 13
}

TEST(Coverage, TwoMetreCellsStayWithinSpec) {
  Fixture f(2, 2.0);
  f.state.positions[0] = {750, 750};
  f.state.positions[1] = {750 + kRp, 750};
  const double expected = (kPi * kR * kR + lens(kRp, kR, kRp)) / kAreaP;
  EXPECT_NEAR(f.measure().coverage, expected, kSpec);
}

TEST(Coverage, MatchesABruteForceRaster) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 6; ++trial) {
    config::WorldConfig cfg;
    cfg.lattice_rows = 4;
    cfg.lattice_cols = 10;
    cfg.coverage_cell = trial % 2 ? 1.0 : 1.7;
    config::PhenomenonConfig a, b;
    a.center_x = 400, a.center_y = 450;
    b.center_x = 560 + 20 * trial, b.center_y = 520, b.sigma = 70, b.amplitude = 0.8;
    cfg.phenomena = trial < 3 ? std::vector<config::PhenomenonConfig>{a}
                              : std::vector<config::PhenomenonConfig>{a, b};
    const Model model{cfg};
    State s = reset(model, 1, 0);
    std::uniform_real_distribution<double> u(150, 800);
    for (Vec2& p : s.positions) p = {u(rng), u(rng)};
    CoverageRaster raster;
    const Metrics m = raster.measure(model, s);
    const Brute ref = brute_force(model, s, -200, -200, 1300, 1300);
    const double h2 = cfg.coverage_cell * cfg.coverage_cell;
    // Same cells, up to a few ties on the boundary (separable vs direct exp).
    EXPECT_NEAR(m.area / h2, ref.area, 3) << trial;
    EXPECT_NEAR(m.covered_area / h2, ref.covered, 3) << trial;
    EXPECT_GT(ref.covered, 1000);
  }
}

TEST(Coverage, ZonesSplitAreaCoverageAndInside) {
  config::WorldConfig cfg;
  cfg.lattice_rows = 1;
  cfg.lattice_cols = 3;
  cfg.jitter = 0;
  config::PhenomenonConfig a, b;
  a.center_x = a.center_y = 700;
  b.center_x = b.center_y = 200;
  cfg.phenomena = {a, b};
  const Model model{cfg};
  State s = reset(model, 1, 0);
  s.positions = {{700, 700}, {690, 720}, {5000, 0}};
  CoverageRaster raster;
  const Metrics m = raster.measure(model, s);
  ASSERT_EQ(m.zones.size(), 2u);
  EXPECT_NEAR(m.zones[0].area / kAreaP, 1.0, 0.001);
  EXPECT_NEAR(m.zones[1].area / kAreaP, 1.0, 0.001);
  EXPECT_NEAR(m.area, m.zones[0].area + m.zones[1].area, 1e-6);
  const double uni = 2 * kPi * kR * kR - lens(kR, kR, std::hypot(10, 20));
  EXPECT_NEAR(m.zones[0].coverage, uni / kAreaP, kTight);
  EXPECT_EQ(m.zones[1].coverage, 0.0);
  EXPECT_NEAR(m.coverage, uni / (2 * kAreaP), kTight);
  EXPECT_EQ(m.zones[0].inside, 2u);
  EXPECT_EQ(m.zones[1].inside, 0u);
  EXPECT_EQ(m.inside, 2u);
  // Move one agent to the other zone.
  s.positions[2] = {200, 200};
  const Metrics m2 = raster.measure(model, s);
  EXPECT_EQ(m2.zones[1].inside, 1u);
  EXPECT_NEAR(m2.zones[1].coverage, kPi * kR * kR / kAreaP, kTight);
  EXPECT_EQ(raster.mask_builds(), 1u);  // agents moved, phenomena did not
}

TEST(Coverage, MaskIsCachedWhileStaticAndRebuiltWhenMoving) {
  config::WorldConfig cfg;
  const Model fixed{cfg};
  State s = reset(fixed, 1, 0);
  CoverageRaster raster;
  for (int k = 0; k < 5; ++k) {
    step(fixed, s, std::vector<uint16_t>(25, 2));
    raster.measure(fixed, s);
  }
  EXPECT_EQ(raster.mask_builds(), 1u);

  cfg.phenomena[0].center_uniform = {200, 800};
  cfg.phenomena[0].speed = 5;
  const Model moving{cfg};
  s = reset(moving, 3, 1);
  // Agents hold still next to the phenomenon's path; a fresh raster each time is the reference.
  for (int k = 0; k < 30; ++k) {
    const StepResult r = step(moving, s, std::vector<uint16_t>(25, 0));
    const Metrics cached = metrics(moving, s, r, raster);
    CoverageRaster fresh;
    const Metrics ref = fresh.measure(moving, s);
    EXPECT_EQ(cached.covered_area, ref.covered_area) << k;
    EXPECT_EQ(cached.area, ref.area) << k;
    EXPECT_EQ(cached.mean_reward, r.mean_reward);
  }
  EXPECT_EQ(raster.mask_builds(), 31u);
}

TEST(Coverage, EmptyPhenomenonAreaGivesZero) {
  config::WorldConfig cfg;
  cfg.phenomena[0].amplitude = 0.1;  // never above tau
  const Model model{cfg};
  const State s = reset(model, 1, 0);
  CoverageRaster raster;
  const Metrics m = raster.measure(model, s);
  EXPECT_EQ(m.area, 0.0);
  EXPECT_EQ(m.coverage, 0.0);
}

TEST(Coverage, NonFiniteCentreIsNaN) {
  const Model model{config::WorldConfig{}};
  State s = reset(model, 1, 0);
  s.phenomena[0].center.x = std::nan("");
  CoverageRaster raster;
  EXPECT_TRUE(std::isnan(raster.measure(model, s).coverage));
}

TEST(Coverage, HugeMaskIsRefusedOnlyWhenCellByCell) {
  config::WorldConfig cfg;
  cfg.phenomena[0].sigma = 1e5;  // one Gaussian: closed form per row, 370 k rows are fine
  const Model one{cfg};
  CoverageRaster raster;
  const Metrics m = raster.measure(one, reset(one, 1, 0));
  EXPECT_NEAR(m.area / (kPi * 1e3 * 1e3 * kRp * kRp), 1.0, 1e-4);
  EXPECT_NEAR(m.coverage, 25 * kPi * kR * kR / m.area, 1e-8);
  cfg.phenomena.push_back(cfg.phenomena[0]);  // two: evaluated cell by cell
  const Model two{cfg};
  EXPECT_THROW(raster.measure(two, reset(two, 1, 0)), std::runtime_error);
}

TEST(GraphStepHelper, EdgesBothWaysRewardsAndMetrics) {
  config::WorldConfig cfg;
  cfg.lattice_rows = 1;
  cfg.lattice_cols = 4;
  cfg.lattice_spacing = 250;  // 0-1, 1-2, 2-3 within 300 m
  cfg.jitter = 0;
  const Model model{cfg};
  State s = reset(model, 1, 4);
  const Neighbours observed = neighbours(model, s);
  const std::vector<uint16_t> actions = {0, 5, 10, 53};
  std::vector<float> features(4 * 3);
  for (std::size_t i = 0; i < features.size(); ++i) features[i] = static_cast<float>(i);
  const StepResult r = step(model, s, actions);
  CoverageRaster raster;
  const Metrics m = metrics(model, s, r, raster);
  const GraphStep g = make_graph_step(model, s, r, m, observed, features, actions);
  EXPECT_EQ(g.episode, 4u);
  EXPECT_EQ(g.round, 0u);
  EXPECT_EQ(g.num_nodes, 4u);
  EXPECT_EQ(g.feature_dim, 3u);
  EXPECT_EQ(g.features, features);
  EXPECT_EQ(g.actions, actions);
  ASSERT_EQ(g.rewards.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_FLOAT_EQ(g.rewards[i], static_cast<float>(r.rewards[i]));
  EXPECT_EQ(g.edge_src, (std::vector<uint16_t>{1, 0, 2, 1, 3, 2}));
  EXPECT_EQ(g.edge_dst, (std::vector<uint16_t>{0, 1, 1, 2, 2, 3}));
  EXPECT_FLOAT_EQ(g.coverage, static_cast<float>(m.coverage));
  EXPECT_FLOAT_EQ(g.inside, static_cast<float>(m.inside));
  EXPECT_FLOAT_EQ(g.mean_reward, static_cast<float>(r.mean_reward));
  EXPECT_EQ(g.policy_versions.size(), 4u);
  EXPECT_THROW(make_graph_step(model, s, r, m, observed, std::vector<float>(7), actions),
               std::invalid_argument);
  EXPECT_THROW(make_graph_step(model, s, r, m, observed, features, {0, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace firl::world
