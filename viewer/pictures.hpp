// Episode pictures in the manner of the paper's Figure 3: agents, their monitoring discs
// (radius coverage_range / 2), the links of the radio neighbourhood and the phenomenon's
// threshold contour {zeta = tau}, for chosen rounds of one episode, as SVG (written here, no
// library), PNG (rsvg-convert, Debian's librsvg2-bin, when installed) and an animated GIF of the
// whole episode (gnuplot's `gif animate` terminal, Debian's gnuplot-nox).
//
// Input: the per-round agent positions a run recorded in positions.csv, one row per agent and
// round, header `episode,round,id,x,y,zeta`; positions are those the agents were at when the
// round was perceived (after `round` steps). The phenomena are rebuilt from the run's config
// and seed (world::reset is deterministic in (config, seed, episode)), moved by velocity * dt
// per round; the rebuild is checked against the round-0 positions (same reset).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "protocol/messages.hpp"

namespace firl::viewer {

struct PositionRow {
  uint32_t episode = 0;
  uint32_t round = 0;
  uint32_t id = 0;
  double x = 0.0;
  double y = 0.0;
  double zeta = 0.0;
};

// Reads positions.csv. Throws std::runtime_error naming the file and line on a malformed row.
std::vector<PositionRow> read_positions_csv(const std::string& path);

struct PictureOptions {
  uint32_t episode = 0;
  std::vector<uint32_t> rounds;  // rounds to draw; empty: first, middle and last recorded
  std::string out_dir;           // created when missing
  bool png = false;              // also PNG via rsvg-convert (skipped with a note when missing)
  bool gif = false;              // animated GIF of the episode via gnuplot
  uint32_t gif_every = 1;        // GIF: every k-th round
  double gif_delay_s = 0.08;     // GIF: time per frame
  int size_px = 800;             // picture width and height
};

struct PictureResult {
  std::vector<std::string> svg;
  std::vector<std::string> png;
  std::string gif;                 // empty when not asked or not made
  std::vector<std::string> notes;  // what was skipped and why; the phenomenon check
};

// One round as an SVG document (positions: the agents of that round).
std::string render_round_svg(const config::Config& cfg, uint32_t episode, uint32_t round,
                             const std::vector<PositionRow>& agents, int size_px = 800);

// Writes the pictures of `opt.episode`. Throws std::runtime_error when the episode or a chosen
// round has no rows, or a file cannot be written; a missing tool (rsvg-convert, gnuplot) is a
// note, not an error.
PictureResult write_episode_pictures(const config::Config& cfg, const std::vector<PositionRow>& rows,
                                     const PictureOptions& opt);

}  // namespace firl::viewer
