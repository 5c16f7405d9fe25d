// A read-only view of one graph as the learner stores it: node features [num_nodes, feature_dim]
// row-major and directed edges src -> dst (self-loops excluded; the networks add them).
// Torch-free, so the replay buffer and the batch builders share it.
#pragma once

#include <cstddef>
#include <cstdint>

namespace firl::learner {

struct GraphRef {
  uint32_t num_nodes = 0;
  uint32_t feature_dim = 0;
  const float* features = nullptr;  // [num_nodes * feature_dim]
  const uint16_t* src = nullptr;    // [num_edges]
  const uint16_t* dst = nullptr;    // [num_edges]
  size_t num_edges = 0;
};

}  // namespace firl::learner
