#include "viewer/pictures.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "coordinator/world.hpp"

namespace firl::viewer {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep)) out.push_back(cur);
  return out;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && s[i] == ' ') ++i;
  return s.substr(i);
}

// A program on PATH, or "".
std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  for (const auto& dir : split(path ? path : "/usr/bin:/bin", ':')) {
    if (dir.empty()) continue;
    const std::string p = dir + "/" + name;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

int run_quiet(const std::string& cmd) {
  const int rc = std::system((cmd + " >/dev/null 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

// The world of one round: the phenomena rebuilt from (config, seed, episode) and moved to
// `round`; agent positions from the rows.
world::State state_at(const world::Model& model, uint64_t seed, uint32_t episode, uint32_t round) {
  world::State st = world::reset(model, seed, episode);
  st.round = round;
  for (auto& p : st.phenomena) {
    p.center.x += p.velocity.x * model.dt() * round;
    p.center.y += p.velocity.y * model.dt() * round;
  }
  return st;
}

struct Box {
  double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
  double w() const { return x1 - x0; }
  double h() const { return y1 - y0; }
};

struct Segment {
  double ax, ay, bx, by;
};

// Marching squares of {zeta = tau} over the box on an n x n grid.
std::vector<Segment> contour(const world::Model& model, const world::State& st, const Box& b, int n) {
  const double tau = model.threshold();
  const double dx = b.w() / n, dy = b.h() / n;
  std::vector<double> z((n + 1) * (n + 1));
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) z[j * (n + 1) + i] = world::zeta(model, st, {b.x0 + i * dx, b.y0 + j * dy}) - tau;
  std::vector<Segment> out;
  auto lerp = [](double a, double fa, double c, double fc) { return a + (c - a) * (fa / (fa - fc)); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = b.x0 + i * dx, y = b.y0 + j * dy;
      const double f00 = z[j * (n + 1) + i], f10 = z[j * (n + 1) + i + 1];
      const double f01 = z[(j + 1) * (n + 1) + i], f11 = z[(j + 1) * (n + 1) + i + 1];
      // Edge crossings: bottom, right, top, left.
      std::vector<std::pair<double, double>> pts;
      if ((f00 > 0) != (f10 > 0)) pts.push_back({lerp(x, f00, x + dx, f10), y});
      if ((f10 > 0) != (f11 > 0)) pts.push_back({x + dx, lerp(y, f10, y + dy, f11)});
      if ((f01 > 0) != (f11 > 0)) pts.push_back({lerp(x, f01, x + dx, f11), y + dy});
      if ((f00 > 0) != (f01 > 0)) pts.push_back({x, lerp(y, f00, y + dy, f01)});
      if (pts.size() == 2) {
        out.push_back({pts[0].first, pts[0].second, pts[1].first, pts[1].second});
      } else if (pts.size() == 4) {  // saddle: pair by the centre's sign
        const bool centre = (f00 + f10 + f01 + f11) / 4 > 0;
        if (centre == (f00 > 0)) {
          out.push_back({pts[0].first, pts[0].second, pts[1].first, pts[1].second});
          out.push_back({pts[2].first, pts[2].second, pts[3].first, pts[3].second});
        } else {
          out.push_back({pts[0].first, pts[0].second, pts[3].first, pts[3].second});
          out.push_back({pts[1].first, pts[1].second, pts[2].first, pts[2].second});
        }
      }
    }
  return out;
}

// A square box holding every agent position of the episode and the phenomenon contours of the
// given rounds, with a margin.
Box episode_box(const config::Config& cfg, const world::Model& model, uint32_t episode,
                const std::vector<const PositionRow*>& rows, const std::set<uint32_t>& rounds) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  auto add = [&](double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  };
  for (const auto* r : rows) add(r->x, r->y);
  for (uint32_t rd : rounds) {
    const world::State st = state_at(model, cfg.seed, episode, rd);
    for (size_t k = 0; k < st.phenomena.size(); ++k) {
      const auto& spec = model.phenomena()[k];
      const double ratio = spec.amplitude / cfg.world.threshold;
      const double rad = ratio > 1 ? spec.sigma * std::sqrt(2 * std::log(ratio)) : 0.0;
      add(st.phenomena[k].center.x - rad, st.phenomena[k].center.y - rad);
      add(st.phenomena[k].center.x + rad, st.phenomena[k].center.y + rad);
    }
  }
  if (!std::isfinite(x0)) x0 = y0 = 0, x1 = y1 = 1000;
  const double m = std::max(cfg.world.coverage_range, 0.05 * std::max(x1 - x0, y1 - y0));
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  const double half = std::max(x1 - x0, y1 - y0) / 2 + m;
  return {cx - half, cy - half, cx + half, cy + half};
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

std::string svg_of(const config::Config& cfg, const world::Model& model, uint32_t episode, uint32_t round,
                   const std::vector<const PositionRow*>& agents, const Box& b, int size) {
  const world::State st = state_at(model, cfg.seed, episode, round);
  const double s = size / b.w();
  auto X = [&](double x) { return fmt((x - b.x0) * s); };
  auto Y = [&](double y) { return fmt((b.y1 - y) * s); };  // y up
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << size << "\" height=\"" << size << "\" viewBox=\"0 0 "
    << size << ' ' << size << "\" font-family=\"sans-serif\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  // Phenomenon: the area zeta > tau filled (cells of a coarse raster, merged per row), then the
  // contour zeta = tau.
  {
    const int n = 160;
    const double dx = b.w() / n;
    o << "<g fill=\"#f6c9a8\" stroke=\"none\">\n";
    for (int j = 0; j < n; ++j) {
      const double y = b.y0 + (j + 0.5) * dx;
      int i = 0;
      while (i < n) {
        while (i < n && world::zeta(model, st, {b.x0 + (i + 0.5) * dx, y}) <= cfg.world.threshold) ++i;
        const int lo = i;
        while (i < n && world::zeta(model, st, {b.x0 + (i + 0.5) * dx, y}) > cfg.world.threshold) ++i;
        if (i > lo)
          o << "<rect x=\"" << X(b.x0 + lo * dx) << "\" y=\"" << Y(b.y0 + (j + 1) * dx) << "\" width=\""
            << fmt((i - lo) * dx * s + 0.6) << "\" height=\"" << fmt(dx * s + 0.6) << "\"/>\n";
      }
    }
    o << "</g>\n<path fill=\"none\" stroke=\"#d9480f\" stroke-width=\"2\" d=\"";
    for (const auto& sg : contour(model, st, b, 200))
      o << 'M' << X(sg.ax) << ' ' << Y(sg.ay) << 'L' << X(sg.bx) << ' ' << Y(sg.by);
    o << "\"/>\n";
    for (const auto& p : st.phenomena)
      o << "<path d=\"M" << X(p.center.x) << ' ' << Y(p.center.y) << "m-6 0h12m-6 -6v12\" stroke=\"#d9480f\" "
        << "stroke-width=\"1.5\"/>\n";
  }
  // Links (distance <= comm_range), discs, agents.
  const double R2 = cfg.world.comm_range * cfg.world.comm_range;
  o << "<g stroke=\"#9aa5b1\" stroke-width=\"1\">\n";
  for (size_t a = 0; a < agents.size(); ++a)
    for (size_t c = a + 1; c < agents.size(); ++c) {
      const double dx = agents[a]->x - agents[c]->x, dy = agents[a]->y - agents[c]->y;
      if (dx * dx + dy * dy <= R2)
        o << "<line x1=\"" << X(agents[a]->x) << "\" y1=\"" << Y(agents[a]->y) << "\" x2=\"" << X(agents[c]->x)
          << "\" y2=\"" << Y(agents[c]->y) << "\"/>\n";
    }
  o << "</g>\n<g fill=\"#1c7ed6\" fill-opacity=\"0.15\" stroke=\"#1c7ed6\" stroke-width=\"1\">\n";
  const double r = cfg.world.coverage_range / 2 * s;
  for (const auto* a : agents)
    o << "<circle cx=\"" << X(a->x) << "\" cy=\"" << Y(a->y) << "\" r=\"" << fmt(r) << "\"/>\n";
  o << "</g>\n<g>\n";
  uint32_t inside = 0;
  for (const auto* a : agents) {
    const bool in = a->zeta > cfg.world.threshold;
    inside += in;
    o << "<circle cx=\"" << X(a->x) << "\" cy=\"" << Y(a->y) << "\" r=\"4\" fill=\"" << (in ? "#2b8a3e" : "#1864ab")
      << "\"><title>agent " << a->id << " zeta " << fmt(a->zeta) << "</title></circle>\n";
  }
  o << "</g>\n<text x=\"10\" y=\"22\" font-size=\"16\">episode " << episode << " · round " << round << " · "
    << agents.size() << " agents · " << inside << " inside (ζ &gt; " << cfg.world.threshold << ")</text>\n";
  // Scale bar: 100 m.
  o << "<path d=\"M10 " << size - 14 << "h" << fmt(100 * s) << "\" stroke=\"#000\" stroke-width=\"2\"/>"
    << "<text x=\"10\" y=\"" << size - 20 << "\" font-size=\"12\">100 m</text>\n</svg>\n";
  return o.str();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace

std::vector<PositionRow> read_positions_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<PositionRow> rows;
  std::string line;
  size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    line = trim(line);
    if (line.empty()) continue;
    if (lineno == 1 && !std::isdigit(static_cast<unsigned char>(line[0]))) continue;  // header
    const auto f = split(line, ',');
    if (f.size() < 6)
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": expected episode,round,id,x,y,zeta, got '" +
                               line + "'");
    try {
      PositionRow r;
      r.episode = static_cast<uint32_t>(std::stoul(f[0]));
      r.round = static_cast<uint32_t>(std::stoul(f[1]));
      r.id = static_cast<uint32_t>(std::stoul(f[2]));
      r.x = std::stod(f[3]);
      r.y = std::stod(f[4]);
      r.zeta = std::stod(f[5]);
      rows.push_back(r);
    } catch (const std::exception&) {
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": not a number in '" + line + "'");
    }
  }
  return rows;
}

std::string render_round_svg(const config::Config& cfg, uint32_t episode, uint32_t round,
                             const std::vector<PositionRow>& agents, int size_px) {
  const world::Model model(cfg.world);
  std::vector<const PositionRow*> ptrs;
  for (const auto& a : agents) ptrs.push_back(&a);
  const Box b = episode_box(cfg, model, episode, ptrs, {round});
  return svg_of(cfg, model, episode, round, ptrs, b, size_px);
}

PictureResult write_episode_pictures(const config::Config& cfg, const std::vector<PositionRow>& rows,
                                     const PictureOptions& opt) {
  const world::Model model(cfg.world);
  std::map<uint32_t, std::vector<const PositionRow*>> by_round;
  std::vector<const PositionRow*> all;
  for (const auto& r : rows)
    if (r.episode == opt.episode) {
      by_round[r.round].push_back(&r);
      all.push_back(&r);
    }
  if (by_round.empty()) throw std::runtime_error("no positions of episode " + std::to_string(opt.episode));
  std::vector<uint32_t> rounds = opt.rounds;
  if (rounds.empty()) {
    const uint32_t first = by_round.begin()->first, lastr = by_round.rbegin()->first;
    rounds = {first, first + (lastr - first) / 2, lastr};
    rounds.erase(std::unique(rounds.begin(), rounds.end()), rounds.end());
  }
  for (uint32_t r : rounds)
    if (!by_round.count(r))
      throw std::runtime_error("no positions of episode " + std::to_string(opt.episode) + " round " + std::to_string(r) +
                               " (recorded rounds " + std::to_string(by_round.begin()->first) + ".." +
                               std::to_string(by_round.rbegin()->first) + ")");
  fs::create_directories(opt.out_dir);
  PictureResult res;

  // Check the phenomenon rebuild against the round-0 placement (the same reset places both).
  if (by_round.count(0)) {
    const world::State s0 = world::reset(model, cfg.seed, opt.episode);
    uint32_t ok = 0, bad = 0;
    for (const auto* r : by_round[0]) {
      if (r->id >= s0.positions.size()) continue;
      (std::hypot(s0.positions[r->id].x - r->x, s0.positions[r->id].y - r->y) < 1e-3 ? ok : bad)++;
    }
    res.notes.push_back(bad == 0 ? "phenomenon rebuilt from config and seed: verified on " + std::to_string(ok) +
                                       " round-0 positions"
                                 : "warning: " + std::to_string(bad) +
                                       " round-0 positions differ from the config's placement: the phenomenon drawn "
                                       "may not be the run's (wrong config or seed?)");
  }

  std::set<uint32_t> all_rounds;
  for (const auto& [r, v] : by_round) all_rounds.insert(r);
  const Box box = episode_box(cfg, model, opt.episode, all, all_rounds);
  const std::string rsvg = opt.png ? find_program("rsvg-convert") : "";
  if (opt.png && rsvg.empty()) res.notes.push_back("no PNG: rsvg-convert not found (Debian package librsvg2-bin)");
  for (uint32_t r : rounds) {
    const std::string base = opt.out_dir + "/episode_" + std::to_string(opt.episode) + "_round_" + std::to_string(r);
    write_file(base + ".svg", svg_of(cfg, model, opt.episode, r, by_round[r], box, opt.size_px));
    res.svg.push_back(base + ".svg");
    if (!rsvg.empty()) {
      if (run_quiet(shell_quote(rsvg) + " -o " + shell_quote(base + ".png") + " " + shell_quote(base + ".svg")) == 0)
        res.png.push_back(base + ".png");
      else
        res.notes.push_back("rsvg-convert failed on " + base + ".svg");
    }
  }

  if (opt.gif) {
    const std::string gnuplot = find_program("gnuplot");
    if (gnuplot.empty()) {
      res.notes.push_back("no GIF: gnuplot not found (Debian package gnuplot-nox)");
      return res;
    }
    const std::string dir = opt.out_dir + "/gif_data";
    fs::create_directories(dir);
    std::ofstream agents(dir + "/agents.dat"), links(dir + "/links.dat"), cont(dir + "/contour.dat");
    std::string words;
    const double R2 = cfg.world.comm_range * cfg.world.comm_range;
    const int grid = 120;
    uint32_t frames = 0, k = 0;
    for (const auto& [r, v] : by_round) {
      if (k++ % std::max(1u, opt.gif_every) != 0 && r != by_round.rbegin()->first) continue;
      ++frames;
      words += std::to_string(r) + " ";
      for (const auto* a : v) {
        const bool in = a->zeta > cfg.world.threshold;
        agents << a->x << ' ' << a->y << ' ' << cfg.world.coverage_range / 2 << ' ' << (in ? 0x2b8a3e : 0x1864ab)
               << '\n';
      }
      agents << "\n\n";
      bool any = false;
      for (size_t a = 0; a < v.size(); ++a)
        for (size_t c = a + 1; c < v.size(); ++c) {
          const double dx = v[a]->x - v[c]->x, dy = v[a]->y - v[c]->y;
          if (dx * dx + dy * dy <= R2) {
            links << v[a]->x << ' ' << v[a]->y << '\n' << v[c]->x << ' ' << v[c]->y << "\n\n";
            any = true;
          }
        }
      if (!any) links << "NaN NaN\n\n";
      links << '\n';
      const auto segs = contour(model, state_at(model, cfg.seed, opt.episode, r), box, grid);
      for (const auto& s : segs) cont << s.ax << ' ' << s.ay << '\n' << s.bx << ' ' << s.by << "\n\n";
      if (segs.empty()) cont << "NaN NaN\n\n";
      cont << '\n';
    }
    agents.close();
    links.close();
    cont.close();
    const std::string gif = opt.out_dir + "/episode_" + std::to_string(opt.episode) + ".gif";
    std::ostringstream g;
    g << "set terminal gif animate delay " << std::max(1, int(std::lround(opt.gif_delay_s * 100))) << " size "
      << opt.size_px << ',' << opt.size_px << " optimize\n"
      << "set output '" << gif << "'\n"
      << "set size ratio -1\nunset key\n"
      << "set xrange [" << box.x0 << ':' << box.x1 << "]\nset yrange [" << box.y0 << ':' << box.y1 << "]\n"
      << "set xlabel 'x (m)'\nset ylabel 'y (m)'\n"
      << "rounds = '" << words << "'\n"
      << "do for [i=0:" << frames - 1 << "] {\n"
      << "  set title sprintf('episode " << opt.episode << "  round %s', word(rounds, i + 1))\n"
      << "  plot '" << dir << "/contour.dat' index i with lines lw 2 lc rgb '#d9480f', \\\n"
      << "       '" << dir << "/links.dat' index i with lines lc rgb '#9aa5b1', \\\n"
      << "       '" << dir << "/agents.dat' index i using 1:2:3 with circles lc rgb '#1c7ed6' fs empty, \\\n"
      << "       '" << dir << "/agents.dat' index i using 1:2:4 with points pt 7 ps 1 lc rgb variable\n"
      << "}\nunset output\n";
    write_file(dir + "/episode.gp", g.str());
    if (run_quiet(shell_quote(gnuplot) + " " + shell_quote(dir + "/episode.gp")) == 0 && fs::exists(gif) &&
        fs::file_size(gif) > 0)
      res.gif = gif;
    else
      res.notes.push_back("gnuplot failed on " + dir + "/episode.gp");
  }
  return res;
}

}  // namespace firl::viewer
