// config::scale_swarm: the case study with more agents on a proportionally larger area.
#include <cmath>
#include <string>

#include "config/config.hpp"

namespace firl::config {

void scale_swarm(Config& cfg, uint32_t agents) {
  WorldConfig& w = cfg.world;
  const std::string what = "--agents " + std::to_string(agents);
  if (agents == 0) throw ConfigError(what + ": expected at least 1 agent");
  uint32_t rows = static_cast<uint32_t>(std::sqrt(static_cast<double>(agents)));
  while (rows > 1 && agents % rows != 0) --rows;
  while (rows * rows > agents) --rows;  // sqrt rounding
  const uint32_t cols = agents / rows;
  if (cols > 4 * rows)
    throw ConfigError(what + ": no lattice of rows x cols = " + std::to_string(agents) +
                      " agents with cols <= 4 rows (the nearest is " + std::to_string(rows) + " x " +
                      std::to_string(cols) + "); use a number such as 50 (5 x 10) or 100 (10 x 10)");
  const double sx = static_cast<double>(cols) / w.lattice_cols;
  const double sy = static_cast<double>(rows) / w.lattice_rows;
  // The base area's lower-left corner: half a lattice cell before the first lattice point.
  const double x0 = w.lattice_origin_x - w.lattice_spacing / 2;
  const double y0 = w.lattice_origin_y - w.lattice_spacing / 2;
  auto X = [&](double x) { return x0 + (x - x0) * sx; };
  auto Y = [&](double y) { return y0 + (y - y0) * sy; };
  for (PhenomenonConfig& p : w.phenomena) {
    p.center_x = X(p.center_x);
    p.center_y = Y(p.center_y);
    std::vector<double>& u = p.center_uniform;
    if (u.size() == 2) u = {u[0], u[1], u[0], u[1]};
    if (u.size() == 4) u = {X(u[0]), X(u[1]), Y(u[2]), Y(u[3])};
  }
  w.lattice_rows = rows;
  w.lattice_cols = cols;
}

}  // namespace firl::config
