// EigenQNet: the Q-network forward for one node and its 1-hop neighbourhood, in float32 Eigen.
// GNN: SuperGAT-MX (PyG SuperGATConv, attention_type='MX', 1 head, self-loops, slope 0.2):
//   h = W x;  for the node i and each source j in {neighbours, i}:
//   a_ij = leaky_relu((h_j . att_l + h_i . att_r) * sigmoid(h_i . h_j), 0.2), alpha = softmax_j,
//   out_i = sum_j alpha_ij h_j + bias;  then ReLU, l1, ReLU, l2.
// MLP: l0, ReLU, l1, ReLU, l2 on the node's own features.
#include "policy/qnet_eigen.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Core>

namespace firl::policy {

namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vector = Eigen::VectorXf;
using RowVector = Eigen::Matrix<float, 1, Eigen::Dynamic>;

RowMatrix matrix_of(const Tensor& t) {
  RowMatrix m(t.shape[0], t.shape[1]);
  std::copy(t.data.begin(), t.data.end(), m.data());
  return m;
}

Vector vector_of(const Tensor& t) {
  Vector v(static_cast<Eigen::Index>(t.data.size()));
  std::copy(t.data.begin(), t.data.end(), v.data());
  return v;
}

// Per-thread scratch, grown on demand and reused across calls.
struct Scratch {
  std::vector<float> h;       // [k, hidden] projected features of self + neighbours
  std::vector<float> score;   // [k]
  std::vector<float> x;       // [k, in] gathered features (vector-of-pointers entry point)
  Vector z, y1, y2;
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

}  // namespace

struct EigenQNet::Impl {
  Spec spec;
  uint32_t version = 0;
  bool gnn = true;
  RowMatrix w0t;    // [in, hidden]: first layer transposed, so h = sum_c x_c * w0t.row(c)
  Vector b0;        // gnn: conv.bias; mlp: l0.bias
  RowVector att_l;  // [hidden]
  RowVector att_r;  // [hidden]
  RowMatrix w1;     // [hidden2, hidden]
  Vector b1;
  RowMatrix w2;     // [actions, hidden2]
  Vector b2;
};

EigenQNet::EigenQNet(const Weights& w) : impl_(std::make_unique<Impl>()) {
  validate(w);
  Impl& m = *impl_;
  m.spec = w.spec;
  m.version = w.version;
  m.gnn = w.spec.arch == "gnn";
  if (m.gnn) {
    m.w0t = matrix_of(w.at("conv.lin.weight")).transpose();
    m.b0 = vector_of(w.at("conv.bias"));
    m.att_l = vector_of(w.at("conv.att_l")).transpose();
    m.att_r = vector_of(w.at("conv.att_r")).transpose();
  } else {
    m.w0t = matrix_of(w.at("l0.weight")).transpose();
    m.b0 = vector_of(w.at("l0.bias"));
  }
  m.w1 = matrix_of(w.at("l1.weight"));
  m.b1 = vector_of(w.at("l1.bias"));
  m.w2 = matrix_of(w.at("l2.weight"));
  m.b2 = vector_of(w.at("l2.bias"));
}

EigenQNet::~EigenQNet() = default;
EigenQNet::EigenQNet(EigenQNet&&) noexcept = default;
EigenQNet& EigenQNet::operator=(EigenQNet&&) noexcept = default;

const Spec& EigenQNet::spec() const { return impl_->spec; }
uint32_t EigenQNet::version() const { return impl_->version; }

std::vector<float> EigenQNet::q_values(
    const std::vector<float>& self, const std::vector<const std::vector<float>*>& neighbours) const {
  const size_t in = impl_->spec.in;
  if (self.size() != in)
    throw std::invalid_argument("EigenQNet: self features have " + std::to_string(self.size()) +
                                " values, expected " + std::to_string(in));
  Scratch& s = scratch();
  s.x.resize(neighbours.size() * in);
  for (size_t j = 0; j < neighbours.size(); ++j) {
    if (neighbours[j] == nullptr || neighbours[j]->size() != in)
      throw std::invalid_argument("EigenQNet: neighbour " + std::to_string(j) +
                                  " features have the wrong size (expected " +
                                  std::to_string(in) + ")");
    std::copy(neighbours[j]->begin(), neighbours[j]->end(), s.x.begin() + j * in);
  }
  std::vector<float> out(impl_->spec.actions);
  // The non-GNN path ignores neighbours; the pointer stays valid during the call.
  q_values(self.data(), s.x.data(), neighbours.size(), out.data());
  return out;
}

void EigenQNet::q_values(const float* self, const float* neighbours, size_t n_neighbours,
                         float* out) const {
  const Impl& m = *impl_;
  const Eigen::Index in = m.spec.in;
  const Eigen::Index hidden = m.spec.hidden;
  Scratch& s = scratch();
  s.z.resize(hidden);

  if (m.gnn) {
    // Project self (row 0) and neighbours (rows 1..n): h_j = W x_j.
    const Eigen::Index k = static_cast<Eigen::Index>(n_neighbours) + 1;
    if (s.h.size() < static_cast<size_t>(k * hidden)) s.h.resize(k * hidden);
    if (s.score.size() < static_cast<size_t>(k)) s.score.resize(k);
    Eigen::Map<RowMatrix> h(s.h.data(), k, hidden);
    for (Eigen::Index j = 0; j < k; ++j) {
      const float* xj = j == 0 ? self : neighbours + (j - 1) * in;
      h.row(j) = xj[0] * m.w0t.row(0);
      for (Eigen::Index c = 1; c < in; ++c) h.row(j) += xj[c] * m.w0t.row(c);
    }
    // Attention scores of each source j towards the target i = self.
    const float dst_term = h.row(0).dot(m.att_r);
    float best = -std::numeric_limits<float>::infinity();
    for (Eigen::Index j = 0; j < k; ++j) {
      const float logit = h.row(0).dot(h.row(j));
      const float gate = 1.0f / (1.0f + std::exp(-logit));
      float a = (h.row(j).dot(m.att_l) + dst_term) * gate;
      a = a > 0.0f ? a : 0.2f * a;
      s.score[j] = a;
      best = std::max(best, a);
    }
    // Softmax over the sources, then the weighted sum of their projections.
    float total = 0.0f;
    for (Eigen::Index j = 0; j < k; ++j) {
      s.score[j] = std::exp(s.score[j] - best);
      total += s.score[j];
    }
    const float inv = 1.0f / total;
    Eigen::Map<const RowVector> alpha(s.score.data(), k);
    s.z.noalias() = (alpha * h).transpose();
    s.z = (s.z * inv + m.b0).cwiseMax(0.0f);
  } else {
    // MLP first layer on the node's own features.
    s.z = m.b0;
    for (Eigen::Index c = 0; c < in; ++c) s.z.noalias() += self[c] * m.w0t.row(c).transpose();
    s.z = s.z.cwiseMax(0.0f);
  }

  // Two dense layers.
  s.y1.noalias() = m.w1 * s.z;
  s.y1 = (s.y1 + m.b1).cwiseMax(0.0f);
  Eigen::Map<Vector> q(out, m.spec.actions);
  q.noalias() = m.w2 * s.y1;
  q += m.b2;
}

}  // namespace firl::policy
