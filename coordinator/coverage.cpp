#include "coordinator/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace firl::world {
namespace {

constexpr uint64_t kMaxMaskCells = 32ull << 20;

bool finite(const Vec2& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

}  // namespace

void CoverageRaster::build_mask(const Model& model, const State& state) {
  const auto& specs = model.phenomena();
  const auto k_count = static_cast<uint32_t>(specs.size());
  const double h = model.config().coverage_cell;
  const double tau = model.threshold();
  ++builds_;
  cell_ = h;
  zones_ = k_count >= 2 ? k_count : 1;
  zone_area_.assign(zones_, 0.0);
  width_ = height_ = 0;
  runs_.clear();
  run_start_.assign(1, 0);

  // Bounding box: where the sum of K Gaussians exceeds tau, one of them exceeds tau / K, so P lies
  // in the union of the discs A_k exp(-r^2 / 2 sigma_k^2) > tau / K (exact for K = 1).
  double xmin = std::numeric_limits<double>::infinity(), ymin = xmin;
  double xmax = -xmin, ymax = -xmin;
  for (uint32_t k = 0; k < k_count; ++k) {
    const double scaled = k_count * specs[k].amplitude / tau;
    if (scaled <= 1.0) continue;
    const double r = specs[k].sigma * std::sqrt(2.0 * std::log(scaled));
    const Vec2 c = state.phenomena[k].center;
    xmin = std::min(xmin, c.x - r);
    xmax = std::max(xmax, c.x + r);
    ymin = std::min(ymin, c.y - r);
    ymax = std::max(ymax, c.y + r);
  }
  if (!(xmin <= xmax)) return;  // no phenomenon reaches tau: P is empty
  x0_ = static_cast<int64_t>(std::floor(xmin / h));
  y0_ = static_cast<int64_t>(std::floor(ymin / h));
  const int64_t w = static_cast<int64_t>(std::floor(xmax / h)) - x0_ + 1;
  const int64_t hh = static_cast<int64_t>(std::floor(ymax / h)) - y0_ + 1;
  const double cells = k_count == 1 ? static_cast<double>(std::max(w, hh))  // closed form: per row
                                    : static_cast<double>(w) * static_cast<double>(hh) * zones_;
  if (cells > static_cast<double>(kMaxMaskCells)) {
    throw std::runtime_error("coverage: phenomenon mask of " + std::to_string(w) + " x " +
                             std::to_string(hh) + " cells of " + std::to_string(h) +
                             " m is too large; raise coverage_cell");
  }
  width_ = static_cast<uint32_t>(w);
  height_ = static_cast<uint32_t>(hh);
  run_start_.assign(std::size_t{zones_} * height_ + 1, 0);

  // One Gaussian: the cells of a row inside the disc |p - c|^2 < R^2, R^2 = 2 sigma^2 ln(A / tau),
  // i.e. column centres strictly within half-width sqrt(R^2 - dy^2) of the centre.
  if (k_count == 1) {
    const Vec2 c = state.phenomena[0].center;
    const double r2 = 2.0 * specs[0].sigma * specs[0].sigma * std::log(specs[0].amplitude / tau);
    const double cx = c.x / h - static_cast<double>(x0_) - 0.5;  // in box column units
    const double last_col = width_ - 1.0;
    double count = 0.0;
    for (uint32_t row = 0; row < height_; ++row) {
      const double dy = (static_cast<double>(y0_ + row) + 0.5) * h - c.y;
      const double w2 = r2 - dy * dy;
      if (w2 > 0.0) {
        const double half = std::sqrt(w2) / h;
        const double lo = std::max(0.0, std::floor(cx - half) + 1.0);
        const double hi = std::min(last_col, std::ceil(cx + half) - 1.0);
        if (lo <= hi) {
          runs_.push_back({static_cast<int32_t>(lo), static_cast<int32_t>(hi)});
          count += hi - lo + 1.0;
        }
      }
      run_start_[row + 1] = static_cast<uint32_t>(runs_.size());
    }
    zone_area_[0] = count * h * h;
    return;
  }

  // Several Gaussians, separable: g_k(x, y) = A_k gx_k(x) gy_k(y), one exp per column and row.
  gx_.resize(std::size_t{k_count} * width_);
  gy_.resize(std::size_t{k_count} * height_);
  for (uint32_t k = 0; k < k_count; ++k) {
    const double inv2s2 = 1.0 / (2.0 * specs[k].sigma * specs[k].sigma);
    const Vec2 c = state.phenomena[k].center;
    for (uint32_t col = 0; col < width_; ++col) {
      const double dx = (static_cast<double>(x0_ + col) + 0.5) * h - c.x;
      gx_[k * width_ + col] = std::exp(-dx * dx * inv2s2);
    }
    for (uint32_t row = 0; row < height_; ++row) {
      const double dy = (static_cast<double>(y0_ + row) + 0.5) * h - c.y;
      gy_[k * height_ + row] = specs[k].amplitude * std::exp(-dy * dy * inv2s2);
    }
  }

  // Cell by cell: inside when the sum exceeds tau, in the zone of the largest term; runs of equal
  // zone are collected per row, then regrouped by (zone, row).
  std::vector<std::pair<uint32_t, Run>> found;  // (zone * height + row, run)
  std::vector<int32_t> label(width_);
  for (uint32_t row = 0; row < height_; ++row) {
    for (uint32_t col = 0; col < width_; ++col) {
      double sum = 0.0, best_value = -1.0;
      int32_t best = 0;
      for (uint32_t k = 0; k < k_count; ++k) {
        const double g = gx_[k * width_ + col] * gy_[k * height_ + row];
        sum += g;
        if (g > best_value) {
          best_value = g;
          best = static_cast<int32_t>(k);
        }
      }
      label[col] = sum > tau ? best : -1;
    }
    for (uint32_t col = 0; col < width_;) {
      const int32_t z = label[col];
      uint32_t end = col + 1;
      while (end < width_ && label[end] == z) ++end;
      if (z >= 0) {
        found.push_back({static_cast<uint32_t>(z) * height_ + row,
                         {static_cast<int32_t>(col), static_cast<int32_t>(end - 1)}});
        zone_area_[z] += (end - col) * h * h;
      }
      col = end;
    }
  }
  for (const auto& f : found) ++run_start_[f.first + 1];
  for (std::size_t i = 0; i + 1 < run_start_.size(); ++i) run_start_[i + 1] += run_start_[i];
  runs_.resize(found.size());
  std::vector<uint32_t> fill(run_start_.begin(), run_start_.end() - 1);
  for (const auto& f : found) runs_[fill[f.first]++] = f.second;
}

Metrics CoverageRaster::measure(const Model& model, const State& state) {
  if (state.positions.size() != model.num_agents() ||
      state.phenomena.size() != model.phenomena().size()) {
    throw std::invalid_argument("coverage: state does not fit the model");
  }
  const auto k_count = static_cast<uint32_t>(model.phenomena().size());
  const double tau = model.threshold();
  Metrics m;
  if (k_count >= 2) m.zones.resize(k_count);

  // Agents inside, and in which zone.
  for (const Vec2& p : state.positions) {
    if (zeta(model, state, p) > tau) {
      ++m.inside;
      if (k_count >= 2) ++m.zones[zone_of(model, state, p)].inside;
    }
  }

  // Numerical trouble in the phenomena: report, do not build a mask from it.
  for (const PhenomenonState& ph : state.phenomena) {
    if (!finite(ph.center)) {
      m.coverage = std::numeric_limits<double>::quiet_NaN();
      for (ZoneMetrics& z : m.zones) z.coverage = m.coverage;
      return m;
    }
  }

  // Rebuild the mask when what it depends on changed.
  std::vector<double> key = {model.config().coverage_cell, tau};
  for (uint32_t k = 0; k < k_count; ++k) {
    const PhenomenonSpec& s = model.phenomena()[k];
    key.insert(key.end(), {state.phenomena[k].center.x, state.phenomena[k].center.y, s.amplitude, s.sigma});
  }
  if (key != key_) {
    key_.clear();  // stays invalid if build_mask throws
    build_mask(model, state);
    key_ = std::move(key);
  }
  for (double a : zone_area_) m.area += a;
  if (width_ == 0 || m.area <= 0.0) {
    for (uint32_t z = 0; z < m.zones.size(); ++z) m.zones[z].area = zone_area_[z];
    return m;
  }

  // Agents whose disc meets the box, by disc centre x: spans of a row then come nearly sorted.
  const double h = cell_;
  const double r = 0.5 * model.config().coverage_range, r2 = r * r;
  const double bx0 = static_cast<double>(x0_) * h, bx1 = static_cast<double>(x0_ + width_) * h;
  const double by0 = static_cast<double>(y0_) * h, by1 = static_cast<double>(y0_ + height_) * h;
  order_.clear();
  for (uint32_t i = 0; i < state.positions.size(); ++i) {
    const Vec2& a = state.positions[i];
    if (finite(a) && a.x + r >= bx0 && a.x - r <= bx1 && a.y + r >= by0 && a.y - r <= by1) order_.push_back(i);
  }
  std::sort(order_.begin(), order_.end(),
            [&](uint32_t a, uint32_t b) { return state.positions[a].x < state.positions[b].x; });

  // One span of cells per disc and row (cells whose centre is in the disc), clipped to the box.
  const double last_col = width_ - 1.0, last_row = height_ - 1.0;
  const double rr = r / h, inv_h = 1.0 / h;
  // Room for every span up front, written field by field (no temporaries to store and reload).
  const std::size_t max_rows = static_cast<std::size_t>(2.0 * rr) + 2;
  if (spans_.size() < order_.size() * max_rows) spans_.resize(order_.size() * max_rows);
  std::size_t num_spans = 0;
  for (uint32_t i : order_) {
    const Vec2& a = state.positions[i];
    const double ax = a.x / h - static_cast<double>(x0_) - 0.5;  // in box column units
    const double ay = a.y / h - static_cast<double>(y0_) - 0.5;
    const double row_lo = std::max(0.0, std::ceil(ay - rr));
    const double row_hi = std::min(last_row, std::floor(ay + rr));
    if (row_lo > row_hi) continue;
    // Half-widths first (a loop the compiler vectorises), then the spans.
    const auto rows = std::min(static_cast<uint32_t>(row_hi - row_lo) + 1, static_cast<uint32_t>(max_rows));
    half_.resize(rows);
    for (uint32_t k = 0; k < rows; ++k) {
      const double dy = (row_lo + k - ay) * h;
      half_[k] = std::sqrt(std::max(0.0, r2 - dy * dy)) * inv_h;
    }
    const auto first_row = static_cast<uint32_t>(row_lo);
    for (uint32_t k = 0; k < rows; ++k) {
      const double lo = std::max(0.0, std::ceil(ax - half_[k]));
      const double hi = std::min(last_col, std::floor(ax + half_[k]));
      Span& s = spans_[num_spans];
      s.row = first_row + k;
      s.lo = static_cast<int32_t>(lo);
      s.hi = static_cast<int32_t>(hi);
      num_spans += lo <= hi ? 1 : 0;
    }
  }

  // Group spans by row (stable counting sort).
  row_start_.assign(height_ + 1, 0);
  for (std::size_t i = 0; i < num_spans; ++i) ++row_start_[spans_[i].row + 1];
  for (uint32_t row = 0; row < height_; ++row) row_start_[row + 1] += row_start_[row];
  sorted_.resize(num_spans);
  row_fill_.assign(row_start_.begin(), row_start_.end() - 1);
  for (std::size_t i = 0; i < num_spans; ++i) sorted_[row_fill_[spans_[i].row]++] = spans_[i];

  // Per row: sort spans by start, merge overlapping or touching ones, intersect each merged span
  // with the row's mask runs of every zone.
  std::vector<int64_t> covered(zones_, 0);
  auto count = [&](uint32_t row, int32_t lo, int32_t hi) {
    for (uint32_t z = 0; z < zones_; ++z) {
      const std::size_t at = std::size_t{z} * height_ + row;
      for (uint32_t k = run_start_[at]; k < run_start_[at + 1]; ++k) {
        const int32_t a = std::max(lo, runs_[k].lo), b = std::min(hi, runs_[k].hi);
        if (a <= b) covered[z] += b - a + 1;
      }
    }
  };
  for (uint32_t row = 0; row < height_; ++row) {
    const uint32_t b = row_start_[row], e = row_start_[row + 1];
    if (b == e) continue;
    for (uint32_t i = b + 1; i < e; ++i) {  // insertion sort: spans are nearly sorted already
      const Span s = sorted_[i];
      uint32_t j = i;
      while (j > b && sorted_[j - 1].lo > s.lo) {
        sorted_[j] = sorted_[j - 1];
        --j;
      }
      sorted_[j] = s;
    }
    int32_t lo = sorted_[b].lo, hi = sorted_[b].hi;
    for (uint32_t i = b + 1; i < e; ++i) {
      if (sorted_[i].lo <= hi + 1) {
        hi = std::max(hi, sorted_[i].hi);
      } else {
        count(row, lo, hi);
        lo = sorted_[i].lo;
        hi = sorted_[i].hi;
      }
    }
    count(row, lo, hi);
  }

  // Ratios.
  int64_t total = 0;
  for (int64_t c : covered) total += c;
  m.covered_area = static_cast<double>(total) * h * h;
  m.coverage = m.covered_area / m.area;
  for (uint32_t z = 0; z < m.zones.size(); ++z) {
    m.zones[z].area = zone_area_[z];
    m.zones[z].coverage = zone_area_[z] > 0.0 ? static_cast<double>(covered[z]) * h * h / zone_area_[z] : 0.0;
  }
  return m;
}

Metrics metrics(const Model& model, const State& after, const StepResult& result, CoverageRaster& raster) {
  Metrics m = raster.measure(model, after);
  m.mean_reward = result.mean_reward;
  return m;
}

GraphStep make_graph_step(const Model& model, const State& after, const StepResult& result,
                          const Metrics& metrics, const Neighbours& observed,
                          std::vector<float> features, std::vector<uint16_t> actions) {
  const uint32_t n = model.num_agents();
  if (actions.size() != n || observed.size() != n || result.rewards.size() != n ||
      features.size() % n != 0 || features.size() / n > 65535) {
    throw std::invalid_argument("make_graph_step: " + std::to_string(features.size()) + " features, " +
                                std::to_string(actions.size()) + " actions, " +
                                std::to_string(observed.size()) + " neighbour lists, " +
                                std::to_string(result.rewards.size()) + " rewards for " +
                                std::to_string(n) + " agents");
  }
  GraphStep g;
  g.episode = after.episode;
  g.round = result.round;
  g.num_nodes = static_cast<uint16_t>(n);
  g.feature_dim = static_cast<uint16_t>(features.size() / n);
  g.features = std::move(features);
  g.actions = std::move(actions);
  g.rewards.assign(result.rewards.begin(), result.rewards.end());
  g.policy_versions.assign(n, 0);

  // Edges u -> v for every neighbour u of v, by dst then src.
  std::size_t edges = 0;
  for (const auto& list : observed) edges += list.size();
  g.edge_src.reserve(edges);
  g.edge_dst.reserve(edges);
  for (uint32_t v = 0; v < n; ++v) {
    for (uint32_t u : observed[v]) {
      if (u >= n || u == v) {
        throw std::invalid_argument("make_graph_step: agent " + std::to_string(v) +
                                    " lists neighbour " + std::to_string(u));
      }
      g.edge_src.push_back(static_cast<uint16_t>(u));
      g.edge_dst.push_back(static_cast<uint16_t>(v));
    }
  }

  g.coverage = static_cast<float>(metrics.coverage);
  g.inside = static_cast<float>(metrics.inside);
  g.mean_reward = static_cast<float>(metrics.mean_reward);
  return g;
}

}  // namespace firl::world
