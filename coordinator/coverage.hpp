// What the coordinator measures after each step: coverage of the phenomenon area by the agents'
// discs, agents inside, mean reward, per-zone values with several phenomena, and the GraphStep
// the learner trains on.
//
// Coverage C = |Omega ∩ P| / |P|, Omega the union of the agents' discs of radius omega/2 and
// P = {p : zeta(p) > tau}, on a raster of coverage_cell metres (a cell counts when its centre
// is in the set). The phenomenon mask is built over its bounding box as runs of cells per row
// (per zone), and reused while the phenomena stay where they are; one Gaussian gives one run per
// row in closed form, several are evaluated cell by cell. Each disc then becomes one span of
// cells per row, the spans of a row are merged, and each merged span is intersected with the
// row's runs: the cost is the number of disc rows, not the number of cells.
#pragma once

#include <cstdint>
#include <vector>

#include "coordinator/world.hpp"
#include "protocol/messages.hpp"

namespace firl::world {

// One zone: the points and agents where phenomenon k contributes most.
struct ZoneMetrics {
  double coverage = 0.0;  // |Omega ∩ P ∩ Z_k| / |P ∩ Z_k|; 0 when that area is empty
  double area = 0.0;      // |P ∩ Z_k|, m^2
  uint32_t inside = 0;    // agents in Z_k with zeta > tau
};

struct Metrics {
  double coverage = 0.0;         // |Omega ∩ P| / |P|; 0 when P is empty; NaN when the state is non-finite
  double area = 0.0;             // |P|, m^2 (raster)
  double covered_area = 0.0;     // |Omega ∩ P|, m^2 (raster)
  uint32_t inside = 0;           // agents with zeta > tau
  double mean_reward = 0.0;      // mean of the step's rewards (0 from measure() alone)
  std::vector<ZoneMetrics> zones;  // one per phenomenon when there are >= 2; empty otherwise
};

// The coverage raster and its cache. One per coordinator (or per thread); not thread-safe.
class CoverageRaster {
 public:
  // Coverage, inside counts and zones on the state. Rebuilds the phenomenon mask when the
  // phenomena (centres, shapes), tau or the cell size differ from the cached ones. Throws
  // std::invalid_argument when the state does not fit the model and std::runtime_error when the
  // mask would exceed 32 M rows (one phenomenon) or 32 M cells x zones (several; raise
  // coverage_cell). Non-finite centres give coverage NaN.
  Metrics measure(const Model& model, const State& state);

  // How many times the mask was built (to check the cache).
  uint64_t mask_builds() const { return builds_; }
  // Raster size of the current mask, cells.
  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }

 private:
  struct Span {
    uint32_t row;
    int32_t lo;
    int32_t hi;  // inclusive
  };
  struct Run {
    int32_t lo;
    int32_t hi;  // inclusive
  };

  void build_mask(const Model& model, const State& state);

  std::vector<double> key_;     // what the mask was built for
  double cell_ = 0.0;
  int64_t x0_ = 0, y0_ = 0;     // global cell index of the box's first column / row
  uint32_t width_ = 0, height_ = 0;
  uint32_t zones_ = 0;          // prefix tables: 1, or one per phenomenon
  std::vector<Run> runs_;           // mask runs, grouped by (zone, row)
  std::vector<uint32_t> run_start_; // [zones * height + 1]: runs of (z, row) start at z * height + row
  std::vector<double> zone_area_;
  uint64_t builds_ = 0;
  // Scratch reused across calls.
  std::vector<Span> spans_, sorted_;
  std::vector<uint32_t> row_start_, row_fill_, order_;
  std::vector<double> gx_, gy_, half_;
};

// measure() plus the step's mean reward.
Metrics metrics(const Model& model, const State& after, const StepResult& result, CoverageRaster& raster);

// The learner's graph for one round: nodes are agents in id order, features [n * dim] and actions
// [n] as the coordinator collected them from the decisions, rewards from the step, an edge u -> v
// (src u, dst v) for every u in observed[v] (the neighbourhood the features were computed on:
// this round's perception, i.e. before the step), ordered by dst then src; coverage, inside and
// mean reward from the metrics; episode from the state, round = result.round. The caller sets
// last, epsilon and policy_versions (filled with zeros here). Throws std::invalid_argument when
// sizes do not match the model (features not a multiple of n, actions or observed not n).
GraphStep make_graph_step(const Model& model, const State& after, const StepResult& result,
                          const Metrics& metrics, const Neighbours& observed,
                          std::vector<float> features, std::vector<uint16_t> actions);

}  // namespace firl::world
