#include "coordinator/neighbourhood.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace firl::world {
namespace {

bool finite(const Vec2& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// Bucket of grid cell (cx, cy) in a power-of-two table.
uint32_t bucket_of(int64_t cx, int64_t cy, uint32_t mask) {
  uint64_t h = static_cast<uint64_t>(cx) * 0x9E3779B97F4A7C15ull ^
               static_cast<uint64_t>(cy) * 0xC2B2AE3D27D4EB4Full;
  h ^= h >> 29;
  return static_cast<uint32_t>(h) & mask;
}

void check_radius(double radius) {
  if (!(std::isfinite(radius) && radius > 0.0)) {
    throw std::invalid_argument("radius_neighbours: radius must be finite and > 0, got " +
                                std::to_string(radius));
  }
}

}  // namespace

std::vector<std::vector<uint32_t>> radius_neighbours(const std::vector<Vec2>& points, double radius) {
  check_radius(radius);
  const auto n = static_cast<uint32_t>(points.size());
  std::vector<std::vector<uint32_t>> out(n);
  if (n == 0) return out;

  // Grid cell of every finite point; cells far beyond int range are clamped (still correct:
  // candidates are filtered by exact distance, and points that far apart are never neighbours
  // of a point in a normal cell).
  const double inv = 1.0 / radius;
  constexpr double kLimit = 4.0e18;
  std::vector<int64_t> cx(n), cy(n);
  std::vector<uint8_t> ok(n);
  for (uint32_t i = 0; i < n; ++i) {
    ok[i] = finite(points[i]);
    if (!ok[i]) continue;
    cx[i] = static_cast<int64_t>(std::clamp(std::floor(points[i].x * inv), -kLimit, kLimit));
    cy[i] = static_cast<int64_t>(std::clamp(std::floor(points[i].y * inv), -kLimit, kLimit));
  }

  // Counting sort of the points into hash buckets (ids stay ascending inside a bucket).
  uint32_t buckets = 1;
  while (buckets < 2 * n) buckets <<= 1;
  const uint32_t mask = buckets - 1;
  std::vector<uint32_t> start(buckets + 1, 0), slot(n), order(n);
  for (uint32_t i = 0; i < n; ++i) {
    if (!ok[i]) continue;
    slot[i] = bucket_of(cx[i], cy[i], mask);
    ++start[slot[i] + 1];
  }
  for (uint32_t b = 0; b < buckets; ++b) start[b + 1] += start[b];
  std::vector<uint32_t> fill(start.begin(), start.end() - 1);
  for (uint32_t i = 0; i < n; ++i) {
    if (ok[i]) order[fill[slot[i]]++] = i;
  }

  // Each point scans the 3x3 cells around its own; a candidate counts only when it really sits in
  // the scanned cell (buckets may hold several cells) and only once per pair (u > v).
  const double r2 = radius * radius;
  for (uint32_t v = 0; v < n; ++v) {
    if (!ok[v]) continue;
    // out[v] already holds its smaller neighbours, ascending (pushed while they were v); the
    // larger ones found now arrive cell by cell and are sorted on their own.
    const std::size_t smaller = out[v].size();
    for (int64_t dy = -1; dy <= 1; ++dy) {
      for (int64_t dx = -1; dx <= 1; ++dx) {
        const int64_t qx = cx[v] + dx, qy = cy[v] + dy;
        const uint32_t b = bucket_of(qx, qy, mask);
        for (uint32_t k = start[b]; k < start[b + 1]; ++k) {
          const uint32_t u = order[k];
          if (u <= v || cx[u] != qx || cy[u] != qy) continue;
          const double ex = points[u].x - points[v].x, ey = points[u].y - points[v].y;
          if (ex * ex + ey * ey <= r2) {
            out[v].push_back(u);
            out[u].push_back(v);
          }
        }
      }
    }
    std::sort(out[v].begin() + static_cast<std::ptrdiff_t>(smaller), out[v].end());
  }
  return out;
}

std::vector<std::vector<uint32_t>> radius_neighbours_brute(const std::vector<Vec2>& points,
                                                           double radius) {
  check_radius(radius);
  const auto n = static_cast<uint32_t>(points.size());
  std::vector<std::vector<uint32_t>> out(n);
  const double r2 = radius * radius;
  for (uint32_t v = 0; v < n; ++v) {
    if (!finite(points[v])) continue;
    for (uint32_t u = 0; u < n; ++u) {
      if (u == v || !finite(points[u])) continue;
      const double ex = points[u].x - points[v].x, ey = points[u].y - points[v].y;
      if (ex * ex + ey * ey <= r2) out[v].push_back(u);
    }
  }
  return out;
}

}  // namespace firl::world
