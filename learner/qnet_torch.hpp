// The learner's Q-networks in libtorch: the FIRL GNN (SuperGAT-MX -> ReLU -> Linear -> ReLU ->
// Linear) and the MLP baseline, the two batch forms of a list of graphs (padded dense blocks and
// one block-diagonal edge list), and conversion to and from policy::Weights by tensor name.
// Same mathematics as policy/qnet_eigen.cpp; the unit tests hold the two to 1e-5.
#pragma once

#include <cstdint>
#include <vector>

#include <torch/torch.h>

#include "learner/graph.hpp"
#include "policy/policy_weights.hpp"

namespace firl::learner {

// A list of graphs as padded dense blocks, the fast form for training.
struct DenseBatch {
  torch::Tensor x;        // [B, Nmax, in] float; padding rows zero
  torch::Tensor blocked;  // [B, Nmax, Nmax] bool (dst, src): true where there is NO edge; self
                          // loops are edges, padding nodes are connected to themselves only
  torch::Tensor index;    // [T] int64 into B*Nmax: the real nodes in graph order; undefined
                          // when no graph is padded (then the real nodes are all B*Nmax rows)
  int64_t graphs = 0;
  int64_t max_nodes = 0;
  int64_t total_nodes = 0;  // T
};

// A list of graphs merged into one block-diagonal graph (PyG-style mini-batch).
struct BlockBatch {
  torch::Tensor x;    // [T, in] float
  torch::Tensor src;  // [E + T] int64, node indices offset per graph, self loops appended
  torch::Tensor dst;  // [E + T] int64
  std::vector<int64_t> offsets;  // [B + 1] first node of each graph, then T
};

// Build the two forms. Throws std::invalid_argument on a feature size other than `in` or an
// edge naming a node outside its graph.
DenseBatch make_dense_batch(const std::vector<GraphRef>& graphs, int64_t in);
BlockBatch make_block_batch(const std::vector<GraphRef>& graphs, int64_t in);

// SuperGAT layer, attention type MX, one head, self-loops, LeakyReLU slope 0.2, no dropout, no
// attention loss; parameters lin.weight [out, in] (no bias), att_l [out], att_r [out], bias [out].
struct SuperGatMxImpl : torch::nn::Module {
  SuperGatMxImpl(int64_t in, int64_t out);
  // Dense: x [B, N, in], blocked [B, N, N] (dst, src) -> [B, N, out].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& blocked);
  // Edge list: x [n, in], src/dst [E] int64 including self loops -> [n, out].
  torch::Tensor forward_edges(const torch::Tensor& x, const torch::Tensor& src,
                              const torch::Tensor& dst);
  void reset_parameters();

  torch::nn::Linear lin{nullptr};
  torch::Tensor att_l, att_r, bias;
};
TORCH_MODULE(SuperGatMx);

// FIRL / GNN-without-field Q-network: conv -> ReLU -> l1 -> ReLU -> l2.
struct GnnQNetImpl : torch::nn::Module {
  explicit GnnQNetImpl(const policy::Spec& spec);
  // Dense: [B, N, in] -> [B, N, actions].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& blocked);
  // Q-values of the real nodes of a dense batch: [T, actions].
  torch::Tensor forward_nodes(const DenseBatch& batch);
  // Block-diagonal edge list: [T, in] -> [T, actions].
  torch::Tensor forward_edges(const torch::Tensor& x, const torch::Tensor& src,
                              const torch::Tensor& dst);
  // The layers below l2 on a dense batch, real nodes only: [T, hidden2].
  torch::Tensor trunk_nodes(const DenseBatch& batch);

  policy::Spec spec;
  SuperGatMx conv{nullptr};
  torch::nn::Linear l1{nullptr}, l2{nullptr};
};
TORCH_MODULE(GnnQNet);

// Q-values of the taken actions, q_i = z_i . w[a_i] + b[a_i], for z [T, C], w [A, C], b [A] and
// a [T] int64: the same values as gathering column a_i of the full layer z w^T + b, with a
// gradient for z, w and b. Forward and backward each make one pass over z, where gathering the
// rows of w and multiplying (index_select, mul, sum and their gradients) made nine over [T, C]
// tensors that outgrow the cache. Throws std::invalid_argument on shapes that do not fit.
torch::Tensor taken_q(const torch::Tensor& z, const torch::Tensor& w, const torch::Tensor& b,
                      const torch::Tensor& a);

// MLP baseline: l0 -> ReLU -> l1 -> ReLU -> l2, per agent. [n, in] -> [n, actions].
struct MlpQNetImpl : torch::nn::Module {
  explicit MlpQNetImpl(const policy::Spec& spec);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor trunk(const torch::Tensor& x);  // [n, hidden2], below l2

  policy::Spec spec;
  torch::nn::Linear l0{nullptr}, l1{nullptr}, l2{nullptr};
};
TORCH_MODULE(MlpQNet);

// The module's parameters named as expected_tensors(spec), as Weights of `version`.
// Throws policy::PolicyError if a parameter is missing or has another shape.
policy::Weights export_weights(torch::nn::Module& net, const policy::Spec& spec, uint32_t version);
// Copies w into the module's parameters by name (no autograd). Throws policy::PolicyError if w
// does not validate or does not fit the module.
void import_weights(torch::nn::Module& net, const policy::Weights& w);

}  // namespace firl::learner
