// libtorch Q-networks, graph batch builders and Weights conversion (see qnet_torch.hpp).
#include "learner/qnet_torch.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace firl::learner {

namespace {

void check_graph(const GraphRef& g, size_t which, int64_t in) {
  if (static_cast<int64_t>(g.feature_dim) != in)
    throw std::invalid_argument("graph " + std::to_string(which) + ": feature size " +
                                std::to_string(g.feature_dim) + ", expected " +
                                std::to_string(in));
  for (size_t e = 0; e < g.num_edges; ++e)
    if (g.src[e] >= g.num_nodes || g.dst[e] >= g.num_nodes)
      throw std::invalid_argument("graph " + std::to_string(which) + ": edge " +
                                  std::to_string(e) + " names a node outside its " +
                                  std::to_string(g.num_nodes) + " nodes");
}

torch::nn::Linear linear(int64_t in, int64_t out, bool bias = true) {
  return torch::nn::Linear(torch::nn::LinearOptions(in, out).bias(bias));
}

}  // namespace

DenseBatch make_dense_batch(const std::vector<GraphRef>& graphs, int64_t in) {
  DenseBatch b;
  b.graphs = static_cast<int64_t>(graphs.size());
  for (size_t k = 0; k < graphs.size(); ++k) {
    check_graph(graphs[k], k, in);
    b.max_nodes = std::max<int64_t>(b.max_nodes, graphs[k].num_nodes);
    b.total_nodes += graphs[k].num_nodes;
  }
  const int64_t B = b.graphs, N = b.max_nodes;
  b.x = torch::zeros({B, N, in});                          // [B, N, in]
  b.blocked = torch::ones({B, N, N}, torch::kBool);        // [B, N(dst), N(src)]
  float* x = b.x.data_ptr<float>();
  bool* blocked = b.blocked.data_ptr<bool>();
  bool padded = false;
  for (int64_t k = 0; k < B; ++k) {
    const GraphRef& g = graphs[static_cast<size_t>(k)];
    std::copy(g.features, g.features + g.num_nodes * in, x + k * N * in);
    bool* block = blocked + k * N * N;
    // Every row gets its self loop (padding rows too, so their softmax stays finite).
    for (int64_t i = 0; i < N; ++i) block[i * N + i] = false;
    for (size_t e = 0; e < g.num_edges; ++e) block[g.dst[e] * N + g.src[e]] = false;
    padded = padded || g.num_nodes != N;
  }
  // Index of the real nodes, only needed when some graph is smaller than Nmax.
  if (padded) {
    std::vector<int64_t> index;
    index.reserve(static_cast<size_t>(b.total_nodes));
    for (int64_t k = 0; k < B; ++k)
      for (uint32_t i = 0; i < graphs[static_cast<size_t>(k)].num_nodes; ++i)
        index.push_back(k * N + i);
    b.index = torch::tensor(index, torch::kLong);          // [T]
  }
  return b;
}

BlockBatch make_block_batch(const std::vector<GraphRef>& graphs, int64_t in) {
  BlockBatch b;
  int64_t total = 0;
  size_t edges = 0;
  b.offsets.push_back(0);
  for (size_t k = 0; k < graphs.size(); ++k) {
    check_graph(graphs[k], k, in);
    total += graphs[k].num_nodes;
    edges += graphs[k].num_edges;
    b.offsets.push_back(total);
  }
  b.x = torch::empty({total, in});                         // [T, in]
  std::vector<int64_t> src, dst;
  src.reserve(edges + static_cast<size_t>(total));
  dst.reserve(edges + static_cast<size_t>(total));
  float* x = b.x.data_ptr<float>();
  for (size_t k = 0; k < graphs.size(); ++k) {
    const GraphRef& g = graphs[k];
    const int64_t off = b.offsets[k];
    std::copy(g.features, g.features + g.num_nodes * in, x + off * in);
    // Edges offset by the graph's first node; existing self loops dropped (added below).
    for (size_t e = 0; e < g.num_edges; ++e) {
      if (g.src[e] == g.dst[e]) continue;
      src.push_back(off + g.src[e]);
      dst.push_back(off + g.dst[e]);
    }
  }
  for (int64_t i = 0; i < total; ++i) {
    src.push_back(i);
    dst.push_back(i);
  }
  b.src = torch::tensor(src, torch::kLong);                // [E + T]
  b.dst = torch::tensor(dst, torch::kLong);                // [E + T]
  return b;
}

SuperGatMxImpl::SuperGatMxImpl(int64_t in, int64_t out) {
  lin = register_module("lin", linear(in, out, false));
  att_l = register_parameter("att_l", torch::empty({out}));
  att_r = register_parameter("att_r", torch::empty({out}));
  bias = register_parameter("bias", torch::empty({out}));
  reset_parameters();
}

void SuperGatMxImpl::reset_parameters() {
  // As PyG: glorot for lin and the attention vectors (shape [1, 1, out]), zero bias.
  torch::NoGradGuard no_grad;
  torch::nn::init::xavier_uniform_(lin->weight);
  const double bound = std::sqrt(6.0 / (1.0 + static_cast<double>(att_l.size(0))));
  att_l.uniform_(-bound, bound);
  att_r.uniform_(-bound, bound);
  bias.zero_();
}

// Both forms below work in the input space. With h = x W^T (W = lin.weight, [C, in]):
//   logits h_i . h_j = x_i^T (W^T W) x_j,   att . h = (W^T att) . x,   sum_j a_ij h_j = (sum_j a_ij x_j) W^T.
// The same values, up to rounding, as building h first; but with in = 3 and C = 256 each node
// pair costs in^2 multiplications instead of C, and only the layer's output is [.., C] wide.
torch::Tensor SuperGatMxImpl::forward(const torch::Tensor& x, const torch::Tensor& blocked) {
  const auto& w = lin->weight;                                        // [C, in]
  const auto gram = torch::matmul(w.t(), w);                          // [in, in]
  const auto att = torch::matmul(w.t(), torch::stack({att_l, att_r}, 1));  // [in, 2]
  const auto logits = torch::matmul(torch::matmul(x, gram), x.transpose(1, 2));  // [B, N(dst), N(src)]
  const auto terms = torch::matmul(x, att);                           // [B, N, 2]
  const auto src_term = terms.select(2, 0).unsqueeze(1);             // [B, 1, N(src)]
  const auto dst_term = terms.select(2, 1).unsqueeze(2);             // [B, N(dst), 1]
  auto a = torch::leaky_relu((src_term + dst_term) * torch::sigmoid(logits), 0.2);  // [B, N, N]
  a = a.masked_fill(blocked, -std::numeric_limits<float>::infinity());
  const auto alpha = torch::softmax(a, -1);                           // [B, N(dst), N(src)]
  return torch::nn::functional::linear(torch::bmm(alpha, x), w, bias);  // [B, N, C]
}

torch::Tensor SuperGatMxImpl::forward_edges(const torch::Tensor& x, const torch::Tensor& src,
                                            const torch::Tensor& dst) {
  const int64_t n = x.size(0);
  const auto& w = lin->weight;                                        // [C, in]
  const auto gram = torch::matmul(w.t(), w);                          // [in, in]
  const auto terms = torch::matmul(x, torch::matmul(w.t(), torch::stack({att_l, att_r}, 1)));  // [n, 2]
  const auto xi = x.index_select(0, dst);                             // [E, in] targets
  const auto xj = x.index_select(0, src);                             // [E, in] sources
  const auto logits = (torch::matmul(xi, gram) * xj).sum(-1);         // [E]
  auto a = (terms.select(1, 0).index_select(0, src) + terms.select(1, 1).index_select(0, dst)) *
           torch::sigmoid(logits);                                    // [E]
  a = torch::leaky_relu(a, 0.2);
  // Softmax over the incoming edges of each target node.
  const auto amax = torch::full({n}, -std::numeric_limits<float>::infinity())
                        .scatter_reduce(0, dst, a.detach(), "amax", true);  // [n]
  const auto e = torch::exp(a - amax.index_select(0, dst));           // [E]
  const auto den = torch::zeros({n}).index_add(0, dst, e);            // [n]
  const auto alpha = e / den.index_select(0, dst);                    // [E]
  const auto agg = torch::zeros_like(x).index_add(0, dst, xj * alpha.unsqueeze(-1));  // [n, in]
  return torch::nn::functional::linear(agg, w, bias);                 // [n, C]
}

namespace {

// z_i . w_k with eight partial sums, so that the compiler can keep them in vector lanes.
inline float dot(const float* z, const float* w, int64_t c) {
  float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int64_t j = 0;
  for (; j + 8 <= c; j += 8)
    for (int l = 0; l < 8; ++l) acc[l] += z[j + l] * w[j + l];
  float s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
  for (; j < c; ++j) s += z[j] * w[j];
  return s;
}

struct TakenQ : torch::autograd::Function<TakenQ> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& z,
                               const torch::Tensor& w, const torch::Tensor& b, const torch::Tensor& a) {
    const auto zc = z.contiguous(), wc = w.contiguous(), bc = b.contiguous(), ac = a.contiguous();
    ctx->save_for_backward({zc, wc, ac});
    const int64_t n = zc.size(0), c = zc.size(1);
    auto q = torch::empty({n}, zc.options());                         // [T]
    const float* zp = zc.data_ptr<float>();
    const float* wp = wc.data_ptr<float>();
    const float* bp = bc.data_ptr<float>();
    const int64_t* ap = ac.data_ptr<int64_t>();
    float* qp = q.data_ptr<float>();
    for (int64_t i = 0; i < n; ++i) qp[i] = dot(zp + i * c, wp + ap[i] * c, c) + bp[ap[i]];
    return q;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& z = saved[0];
    const auto& w = saved[1];
    const auto& a = saved[2];
    const auto g = grads[0].contiguous();                             // [T]
    const int64_t n = z.size(0), c = z.size(1);
    auto gz = torch::empty_like(z);                                   // [T, C]
    auto gw = torch::zeros_like(w);                                   // [A, C]
    auto gb = torch::zeros({w.size(0)}, w.options());                 // [A]
    const float* zp = z.data_ptr<float>();
    const float* wp = w.data_ptr<float>();
    const float* gp = g.data_ptr<float>();
    const int64_t* ap = a.data_ptr<int64_t>();
    float* gzp = gz.data_ptr<float>();
    float* gwp = gw.data_ptr<float>();
    float* gbp = gb.data_ptr<float>();
    for (int64_t i = 0; i < n; ++i) {
      const float gi = gp[i];
      const float* wr = wp + ap[i] * c;
      const float* zr = zp + i * c;
      float* gzr = gzp + i * c;
      float* gwr = gwp + ap[i] * c;
      for (int64_t j = 0; j < c; ++j) {
        gzr[j] = gi * wr[j];
        gwr[j] += gi * zr[j];
      }
      gbp[ap[i]] += gi;
    }
    return {gz, gw, gb, torch::Tensor()};
  }
};

}  // namespace

torch::Tensor taken_q(const torch::Tensor& z, const torch::Tensor& w, const torch::Tensor& b,
                      const torch::Tensor& a) {
  const bool fits = z.dim() == 2 && w.dim() == 2 && b.dim() == 1 && a.dim() == 1 &&
                    z.size(1) == w.size(1) && b.size(0) == w.size(0) && a.size(0) == z.size(0) &&
                    z.scalar_type() == torch::kFloat && w.scalar_type() == torch::kFloat &&
                    b.scalar_type() == torch::kFloat && a.scalar_type() == torch::kLong;
  if (!fits)
    throw std::invalid_argument("taken_q: expected z [T, C] float, w [A, C] float, b [A] float, a [T] int64; got z " +
                                c10::str(z.sizes()) + ", w " +
                                c10::str(w.sizes()) + ", b " + c10::str(b.sizes()) + ", a " + c10::str(a.sizes()));
  // A plain loop over the actions: no reductions dispatched and synchronised on every update.
  const auto ac = a.contiguous();
  const int64_t* ap = ac.data_ptr<int64_t>();
  for (int64_t i = 0; i < ac.numel(); ++i)
    if (ap[i] < 0 || ap[i] >= w.size(0))
      throw std::invalid_argument("taken_q: action " + std::to_string(ap[i]) + " outside the " +
                                  std::to_string(w.size(0)) + " rows of w");
  return TakenQ::apply(z, w, b, ac);
}

GnnQNetImpl::GnnQNetImpl(const policy::Spec& s) : spec(s) {
  conv = register_module("conv", SuperGatMx(s.in, s.hidden));
  l1 = register_module("l1", linear(s.hidden, s.hidden2));
  l2 = register_module("l2", linear(s.hidden2, s.actions));
}

torch::Tensor GnnQNetImpl::forward(const torch::Tensor& x, const torch::Tensor& blocked) {
  auto z = torch::relu(conv(x, blocked));                             // [B, N, hidden]
  z = torch::relu(l1(z));                                             // [B, N, hidden2]
  return l2(z);                                                       // [B, N, actions]
}

torch::Tensor GnnQNetImpl::trunk_nodes(const DenseBatch& batch) {
  // ReLUs in place: the layers below need their inputs, not their outputs, for the gradient.
  auto z = conv(batch.x, batch.blocked).relu_();                      // [B, N, hidden]
  z = z.reshape({-1, z.size(2)});                                     // [B*N, hidden]
  if (batch.index.defined()) z = z.index_select(0, batch.index);      // [T, hidden]
  return l1(z).relu_();                                               // [T, hidden2]
}

torch::Tensor GnnQNetImpl::forward_nodes(const DenseBatch& batch) {
  return l2(trunk_nodes(batch));                                      // [T, actions]
}

torch::Tensor GnnQNetImpl::forward_edges(const torch::Tensor& x, const torch::Tensor& src,
                                         const torch::Tensor& dst) {
  auto z = torch::relu(conv->forward_edges(x, src, dst));             // [T, hidden]
  z = torch::relu(l1(z));                                             // [T, hidden2]
  return l2(z);                                                       // [T, actions]
}

MlpQNetImpl::MlpQNetImpl(const policy::Spec& s) : spec(s) {
  l0 = register_module("l0", linear(s.in, s.hidden));
  l1 = register_module("l1", linear(s.hidden, s.hidden2));
  l2 = register_module("l2", linear(s.hidden2, s.actions));
}

torch::Tensor MlpQNetImpl::trunk(const torch::Tensor& x) {
  return torch::relu(l1(torch::relu(l0(x))));                         // [n, hidden2]
}

torch::Tensor MlpQNetImpl::forward(const torch::Tensor& x) {
  return l2(trunk(x));                                                // [n, actions]
}

policy::Weights export_weights(torch::nn::Module& net, const policy::Spec& spec,
                               uint32_t version) {
  policy::Weights w;
  w.version = version;
  w.spec = spec;
  const auto params = net.named_parameters(true);
  for (const auto& [name, shape] : policy::expected_tensors(spec)) {
    const torch::Tensor* p = params.find(name);
    if (p == nullptr) throw policy::PolicyError("export_weights: module has no parameter '" + name + "'");
    const auto t = p->detach().to(torch::kFloat).contiguous();
    std::vector<int64_t> want(shape.begin(), shape.end());
    if (t.sizes().vec() != want)
      throw policy::PolicyError("export_weights: parameter '" + name + "' has another shape than " +
                                spec.describe() + " requires");
    Tensor out;
    out.name = name;
    out.shape = shape;
    out.data.assign(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    w.tensors.push_back(std::move(out));
  }
  return w;
}

void import_weights(torch::nn::Module& net, const policy::Weights& w) {
  policy::validate(w);
  auto params = net.named_parameters(true);
  if (params.size() != w.tensors.size())
    throw policy::PolicyError("import_weights: module has " + std::to_string(params.size()) +
                              " parameters, weights " + w.spec.describe() + " have " +
                              std::to_string(w.tensors.size()));
  torch::NoGradGuard no_grad;
  for (const auto& t : w.tensors) {
    torch::Tensor* p = params.find(t.name);
    if (p == nullptr) throw policy::PolicyError("import_weights: module has no parameter '" + t.name + "'");
    std::vector<int64_t> shape(t.shape.begin(), t.shape.end());
    if (p->sizes().vec() != shape)
      throw policy::PolicyError("import_weights: parameter '" + t.name + "' has another shape");
    p->copy_(torch::from_blob(const_cast<float*>(t.data.data()), shape, torch::kFloat));
  }
}

}  // namespace firl::learner
