// The viewer without DDS or a browser: ViewState frames from hand-fed messages (agents, missing
// ids, links, the phenomenon rebuild and its check, episodes) and the episode pictures (SVG
// content, CSV errors, GIF via gnuplot when installed).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "coordinator/world.hpp"
#include "viewer/pictures.hpp"
#include "viewer/view_state.hpp"

using namespace firl;
namespace fs = std::filesystem;

namespace {

config::Config small() {
  config::Config c;
  c.world.lattice_rows = 3;
  c.world.lattice_cols = 3;
  c.world.phenomena[0].center_x = 300;
  c.world.phenomena[0].center_y = 300;
  return c;
}

Export export_of(uint32_t ep, uint32_t round, uint32_t id, Vec2 p, double zeta) {
  Export e;
  e.agent_id = id;
  e.episode = ep;
  e.round = round;
  e.position = p;
  e.zeta = zeta;
  e.theta = {1.0, 0.0};
  e.distance = 1.0;
  return e;
}

size_t count(const std::string& s, const std::string& needle) {
  size_t n = 0;
  for (size_t i = s.find(needle); i != std::string::npos; i = s.find(needle, i + 1)) ++n;
  return n;
}

}  // namespace

TEST(ViewState, DrawsEveryExportingAgentWithLinksAndAVerifiedPhenomenon) {
  const auto cfg = small();
  viewer::ViewState vs(cfg);
  const world::Model model(cfg.world);
  const world::State st = world::reset(model, cfg.seed, 0);
  for (uint32_t i = 0; i < 9; ++i) vs.on_export(export_of(0, 0, i, st.positions[i], world::zeta(model, st, st.positions[i])));
  const auto j = vs.snapshot();
  EXPECT_EQ(j["agents"].size(), 9u);
  EXPECT_EQ(j["expected"], 9);
  EXPECT_TRUE(j["missing"].empty());
  EXPECT_EQ(j["phenomena_check"]["status"], "verified");
  EXPECT_EQ(j["phenomena"][0]["x"], 300.0);
  // Links: the coordinator's neighbourhood rule on the same positions.
  const auto nb = world::neighbours(model, st);
  size_t undirected = 0;
  for (uint32_t i = 0; i < 9; ++i)
    for (uint32_t u : nb[i]) undirected += u > i;
  EXPECT_EQ(j["links"].size(), undirected);
  // Inside and the viewer's coverage agree with the world's own measure.
  world::CoverageRaster raster;
  const auto m = raster.measure(model, st);
  EXPECT_EQ(j["inside"], m.inside);
  EXPECT_NEAR(j["coverage_viewer"].get<double>(), m.coverage, 1e-12);
  EXPECT_EQ(j["coverage_source"], "viewer");
}

TEST(ViewState, MissingAreTheAgentsSilentInTheLastRound) {
  const auto cfg = small();
  viewer::ViewState vs(cfg);
  for (uint32_t r = 0; r <= 3; ++r)
    for (uint32_t i = 0; i < 9; ++i)
      if (i != 4 || r == 0) vs.on_export(export_of(0, r, i, {100.0 * i, 0}, 0.0));
  auto j = vs.snapshot();
  EXPECT_EQ(j["round"], 3);
  ASSERT_EQ(j["missing"].size(), 1u);
  EXPECT_EQ(j["missing"][0], 4);
  EXPECT_EQ(j["agents"].size(), 9u);  // still drawn (stale) at its last position
  // A new episode starts from nothing.
  vs.on_export(export_of(1, 0, 0, {0, 0}, 0.0));
  j = vs.snapshot();
  EXPECT_EQ(j["episode"], 1);
  EXPECT_EQ(j["agents"].size(), 1u);
  EXPECT_EQ(j["missing"].size(), 8u);
  // Late samples of the old episode are ignored.
  vs.on_export(export_of(0, 4, 3, {0, 0}, 0.0));
  EXPECT_EQ(vs.snapshot()["agents"].size(), 1u);
}

TEST(ViewState, PlacementThatDiffersFromTheConfigIsAMismatch) {
  const auto cfg = small();
  viewer::ViewState vs(cfg);
  vs.on_export(export_of(0, 0, 0, {-999, -999}, 0.0));
  EXPECT_EQ(vs.snapshot()["phenomena_check"]["status"], "mismatch");
}

TEST(ViewState, ControlSeedAndGraphStepTakePrecedence) {
  auto cfg = small();
  cfg.world.phenomena[0].center_uniform = {200, 800};
  viewer::ViewState vs(cfg);
  Control c;
  c.kind = ControlKind::kEpisodeStart;
  c.episode = 2;
  c.seed = 77;
  c.mode = RunMode::kEval;
  vs.on_control(c);
  auto j = vs.snapshot();
  EXPECT_EQ(j["seed"], 77);
  EXPECT_EQ(j["seed_source"], "control");
  EXPECT_EQ(j["mode"], "eval");
  const world::Model model(cfg.world);
  const auto st = world::reset(model, 77, 2);
  EXPECT_DOUBLE_EQ(j["phenomena"][0]["x"].get<double>(), st.phenomena[0].center.x);
  GraphStep g;
  g.episode = 2;
  g.round = 0;
  g.coverage = 0.5f;
  vs.on_graph_step(g);
  j = vs.snapshot();
  EXPECT_EQ(j["coverage_source"], "coordinator");
  EXPECT_DOUBLE_EQ(j["coverage"].get<double>(), 0.5);
}

TEST(Pictures, SvgShowsEveryAgentAndTheContour) {
  const auto cfg = small();
  const world::Model model(cfg.world);
  const auto st = world::reset(model, cfg.seed, 0);
  std::vector<viewer::PositionRow> rows;
  for (uint32_t r = 0; r < 20; ++r)
    for (uint32_t i = 0; i < 9; ++i) {
      const Vec2 p{st.positions[i].x + r * 3.0, st.positions[i].y};
      rows.push_back({0, r, i, p.x, p.y, world::zeta(model, st, p)});
    }
  std::vector<viewer::PositionRow> r0(rows.begin(), rows.begin() + 9);
  const std::string svg = viewer::render_round_svg(cfg, 0, 0, r0);
  EXPECT_EQ(count(svg, "<title>agent "), 9u);
  EXPECT_NE(svg.find("stroke=\"#d9480f\" stroke-width=\"2\" d=\"M"), std::string::npos);  // a contour path

  const std::string dir = fs::temp_directory_path() / ("firl_pictures_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    std::ofstream csv(dir + ".csv");
    csv << "episode,round,id,x,y,zeta\n";
    for (const auto& r : rows) csv << r.episode << ',' << r.round << ',' << r.id << ',' << r.x << ',' << r.y << ',' << r.zeta << '\n';
  }
  const auto back = viewer::read_positions_csv(dir + ".csv");
  ASSERT_EQ(back.size(), rows.size());
  viewer::PictureOptions opt;
  opt.out_dir = dir;
  opt.rounds = {0, 10, 19};
  opt.gif = true;
  opt.gif_every = 2;
  const auto res = viewer::write_episode_pictures(cfg, back, opt);
  ASSERT_EQ(res.svg.size(), 3u);
  for (const auto& f : res.svg) EXPECT_TRUE(fs::exists(f));
  bool verified = false;
  for (const auto& n : res.notes) verified |= n.find("verified on 9") != std::string::npos;
  EXPECT_TRUE(verified);
  if (::access("/usr/bin/gnuplot", X_OK) == 0) {
    ASSERT_FALSE(res.gif.empty());
    std::ifstream g(res.gif, std::ios::binary);
    char magic[6] = {};
    g.read(magic, 6);
    EXPECT_EQ(std::string(magic, 6), "GIF89a");
  }
  opt.rounds = {50};
  EXPECT_THROW(viewer::write_episode_pictures(cfg, back, opt), std::runtime_error);
  std::ofstream(dir + "_bad.csv") << "episode,round,id,x,y,zeta\n0,0,0,1,2\n";
  try {
    viewer::read_positions_csv(dir + "_bad.csv");
    FAIL() << "no error on a short row";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("_bad.csv:2:"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
  fs::remove(dir + ".csv");
  fs::remove(dir + "_bad.csv");
}
