// The decentralised-execution equality: on random radio graphs and random weights, EigenQNet on
// each node's 1-hop neighbourhood equals the libtorch whole-graph forward (dense and edge-list
// forms) to 1e-5; a merged batch of graphs equals the per-graph forwards; Weights round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "learner/qnet_torch.hpp"
#include "policy/qnet_eigen.hpp"

namespace fl = firl::learner;
namespace fp = firl::policy;

namespace {

struct OwnedGraph {
  uint32_t n = 0;
  std::vector<float> x;
  std::vector<uint16_t> src, dst;
  fl::GraphRef ref(uint32_t in) const {
    return fl::GraphRef{n, in, x.data(), src.data(), dst.data(), src.size()};
  }
};

// Random positions in a square, directed edges both ways within `radius`, self excluded.
OwnedGraph random_graph(std::mt19937_64& rng, uint32_t n, uint32_t in, double side, double radius) {
  std::uniform_real_distribution<double> pos(0, side);
  std::uniform_real_distribution<float> feat(-1, 1);
  OwnedGraph g;
  g.n = n;
  std::vector<std::pair<double, double>> p(n);
  for (auto& q : p) q = {pos(rng), pos(rng)};
  g.x.resize(n * in);
  for (auto& v : g.x) v = feat(rng);
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = 0; j < n; ++j)
      if (i != j && std::hypot(p[i].first - p[j].first, p[i].second - p[j].second) <= radius) {
        g.src.push_back(static_cast<uint16_t>(j));
        g.dst.push_back(static_cast<uint16_t>(i));
      }
  return g;
}

fp::Spec spec_of(const std::string& arch, uint32_t hidden, uint32_t hidden2) {
  fp::Spec s;
  s.arch = arch;
  s.hidden = hidden;
  s.hidden2 = hidden2;
  return s;
}

// Scales the SuperGAT projection so that attention is far from uniform.
void scale_conv(fl::GnnQNet& net, double s) {
  torch::NoGradGuard g;
  net->conv->lin->weight.mul_(s);
}

std::vector<float> row(const torch::Tensor& q, int64_t i) {
  auto r = q[i].contiguous();
  return std::vector<float>(r.data_ptr<float>(), r.data_ptr<float>() + r.numel());
}

}  // namespace

TEST(QNetTorch, ParameterNamesMatchExpectedTensors) {
  fl::GnnQNet gnn(spec_of("gnn", 256, 256));
  fl::MlpQNet mlp(spec_of("mlp", 64, 64));
  for (auto [net, spec] : {std::pair<torch::nn::Module*, fp::Spec>{gnn.get(), gnn->spec},
                           {mlp.get(), mlp->spec}}) {
    const auto params = net->named_parameters(true);
    const auto expected = fp::expected_tensors(spec);
    ASSERT_EQ(params.size(), expected.size());
    // Same names and shapes (libtorch lists a module's own parameters before its children's).
    for (const auto& [name, shape] : expected) {
      const torch::Tensor* p = params.find(name);
      ASSERT_NE(p, nullptr) << name;
      EXPECT_EQ(p->sizes().vec(), std::vector<int64_t>(shape.begin(), shape.end())) << name;
    }
  }
}

TEST(QNetTorch, SeededInitIsReproducible) {
  torch::manual_seed(5);
  fl::GnnQNet a(spec_of("gnn", 32, 16));
  torch::manual_seed(5);
  fl::GnnQNet b(spec_of("gnn", 32, 16));
  const auto wa = fl::export_weights(*a, a->spec, 1), wb = fl::export_weights(*b, b->spec, 1);
  for (size_t i = 0; i < wa.tensors.size(); ++i) EXPECT_EQ(wa.tensors[i].data, wb.tensors[i].data);
}

TEST(QNetTorch, WeightsExportImportRoundTrip) {
  torch::manual_seed(1);
  fl::GnnQNet a(spec_of("gnn", 32, 16));
  torch::manual_seed(2);
  fl::GnnQNet b(spec_of("gnn", 32, 16));
  const auto w = fl::export_weights(*a, a->spec, 9);
  EXPECT_NO_THROW(fp::validate(w));
  fl::import_weights(*b, w);
  const auto w2 = fl::export_weights(*b, b->spec, 9);
  for (size_t i = 0; i < w.tensors.size(); ++i) EXPECT_EQ(w.tensors[i].data, w2.tensors[i].data);
  fl::MlpQNet m(spec_of("mlp", 32, 16));
  EXPECT_THROW(fl::import_weights(*m, w), fp::PolicyError);
  auto wrong = w;
  wrong.spec.hidden2 = 17;
  EXPECT_THROW(fl::import_weights(*b, wrong), fp::PolicyError);
}

// THE key test: local Eigen evaluation == whole-graph libtorch forward, GNN.
TEST(QNetTorch, EigenLocalEqualsTorchWholeGraphGnn) {
  std::mt19937_64 rng(42);
  int checked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    torch::manual_seed(100 + trial);
    fl::GnnQNet net(spec_of("gnn", 256, 256));
    scale_conv(net, trial % 3 == 0 ? 1.0 : (trial % 3 == 1 ? 3.0 : 6.0));
    fp::EigenQNet eigen(fl::export_weights(*net, net->spec, 1));
    const uint32_t n = 1 + static_cast<uint32_t>(rng() % 40);
    const OwnedGraph g = random_graph(rng, n, 3, 1000.0, 300.0);
    torch::NoGradGuard no_grad;
    const auto dense = fl::make_dense_batch({g.ref(3)}, 3);
    const auto q_dense = net->forward_nodes(dense);                  // [n, 54]
    const auto block = fl::make_block_batch({g.ref(3)}, 3);
    const auto q_edges = net->forward_edges(block.x, block.src, block.dst);  // [n, 54]
    ASSERT_EQ(q_dense.size(0), n);
    for (uint32_t i = 0; i < n; ++i) {
      // Node i's neighbourhood: the sources of its incoming edges.
      std::vector<std::vector<float>> nb;
      const std::vector<float> self(g.x.begin() + i * 3, g.x.begin() + i * 3 + 3);
      for (size_t e = 0; e < g.src.size(); ++e)
        if (g.dst[e] == i) nb.emplace_back(g.x.begin() + g.src[e] * 3, g.x.begin() + g.src[e] * 3 + 3);
      std::vector<const std::vector<float>*> ptrs;
      for (const auto& v : nb) ptrs.push_back(&v);
      const auto q = eigen.q_values(self, ptrs);
      const auto qd = row(q_dense, i), qe = row(q_edges, i);
      ASSERT_EQ(q.size(), 54u);
      for (size_t a = 0; a < q.size(); ++a) {
        ASSERT_NEAR(q[a], qd[a], 1e-5) << "trial " << trial << " node " << i << " action " << a;
        ASSERT_NEAR(q[a], qe[a], 1e-5) << "trial " << trial << " node " << i << " action " << a;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(QNetTorch, EigenLocalEqualsTorchMlp) {
  std::mt19937_64 rng(7);
  torch::manual_seed(3);
  fl::MlpQNet net(spec_of("mlp", 64, 64));
  fp::EigenQNet eigen(fl::export_weights(*net, net->spec, 1));
  const OwnedGraph g = random_graph(rng, 30, 3, 1000.0, 300.0);
  torch::NoGradGuard no_grad;
  const auto q_torch = net->forward(torch::from_blob(const_cast<float*>(g.x.data()), {30, 3}));
  for (uint32_t i = 0; i < 30; ++i) {
    const std::vector<float> self(g.x.begin() + i * 3, g.x.begin() + i * 3 + 3);
    std::vector<float> other = {0.5f, 0.5f, 0.5f};
    const auto q = eigen.q_values(self, {&other});  // neighbours ignored by the MLP
    const auto qt = row(q_torch, i);
    for (size_t a = 0; a < q.size(); ++a) ASSERT_NEAR(q[a], qt[a], 1e-5) << i << " " << a;
  }
}

TEST(QNetTorch, MergedBatchEqualsPerGraph) {
  std::mt19937_64 rng(99);
  torch::manual_seed(8);
  fl::GnnQNet net(spec_of("gnn", 64, 32));
  scale_conv(net, 3.0);
  std::vector<OwnedGraph> graphs;
  for (uint32_t n : {5u, 25u, 1u, 17u, 25u, 9u}) graphs.push_back(random_graph(rng, n, 3, 800.0, 300.0));
  std::vector<fl::GraphRef> refs;
  for (const auto& g : graphs) refs.push_back(g.ref(3));
  torch::NoGradGuard no_grad;
  const auto dense = fl::make_dense_batch(refs, 3);
  EXPECT_EQ(dense.max_nodes, 25);
  EXPECT_EQ(dense.total_nodes, 82);
  ASSERT_TRUE(dense.index.defined());
  const auto q_dense = net->forward_nodes(dense);                    // [82, 54]
  const auto block = fl::make_block_batch(refs, 3);
  EXPECT_EQ(block.offsets.back(), 82);
  const auto q_block = net->forward_edges(block.x, block.src, block.dst);  // [82, 54]
  for (size_t k = 0; k < graphs.size(); ++k) {
    const auto one = net->forward_nodes(fl::make_dense_batch({refs[k]}, 3));
    const auto off = block.offsets[k];
    const auto n = static_cast<int64_t>(graphs[k].n);
    EXPECT_TRUE(torch::allclose(q_dense.narrow(0, off, n), one, 1e-5, 1e-5)) << k;
    EXPECT_TRUE(torch::allclose(q_block.narrow(0, off, n), one, 1e-5, 1e-5)) << k;
  }
  // Unpadded batches take the no-index path and agree too.
  const auto same = fl::make_dense_batch({refs[1], refs[4]}, 3);
  EXPECT_FALSE(same.index.defined());
  const auto q_same = net->forward_nodes(same);
  EXPECT_TRUE(torch::allclose(q_same.narrow(0, 0, 25), q_dense.narrow(0, block.offsets[1], 25), 1e-5, 1e-5));
  // Bad input is rejected.
  OwnedGraph bad = graphs[0];
  bad.src.push_back(200);
  bad.dst.push_back(0);
  EXPECT_THROW(fl::make_dense_batch({bad.ref(3)}, 3), std::invalid_argument);
  EXPECT_THROW(fl::make_block_batch({graphs[0].ref(3)}, 4), std::invalid_argument);
}

// taken_q against its definition, column a_i of z w^T + b: the values, and the gradients of z, w
// and b (by autograd through the full layer) for a loss that weights every node differently.
// Actions repeat across nodes and one action is never taken, so its rows must get no gradient.
TEST(QNetTorch, TakenQEqualsGatherOfTheFullLayer) {
  torch::manual_seed(7);
  const int64_t t = 83, c = 61, actions = 9;  // c not a multiple of 8: the dot's tail too
  const auto z0 = torch::randn({t, c});
  const auto w0 = torch::randn({actions, c});
  const auto b0 = torch::randn({actions});
  auto a = torch::randint(0, actions - 1, {t}, torch::kLong);  // action 8 never taken
  a[0] = 3;
  a[1] = 3;
  const auto weight = torch::rand({t});

  auto z = z0.clone().requires_grad_(true), w = w0.clone().requires_grad_(true), b = b0.clone().requires_grad_(true);
  const auto q = fl::taken_q(z, w, b, a);
  (q * weight).sum().backward();

  auto zr = z0.clone().requires_grad_(true), wr = w0.clone().requires_grad_(true), br = b0.clone().requires_grad_(true);
  const auto qr = torch::nn::functional::linear(zr, wr, br).gather(1, a.unsqueeze(1)).squeeze(1);
  (qr * weight).sum().backward();

  ASSERT_EQ(q.sizes(), qr.sizes());
  EXPECT_LT((q - qr).abs().max().item<float>(), 1e-4f);
  EXPECT_LT((z.grad() - zr.grad()).abs().max().item<float>(), 1e-5f);
  EXPECT_LT((w.grad() - wr.grad()).abs().max().item<float>(), 1e-4f);
  EXPECT_LT((b.grad() - br.grad()).abs().max().item<float>(), 1e-5f);
  EXPECT_EQ(w.grad()[actions - 1].abs().sum().item<float>(), 0.0f);
  EXPECT_GT(w.grad()[3].abs().sum().item<float>(), 0.0f);
}

TEST(QNetTorch, TakenQNamesShapesThatDoNotFit) {
  const auto z = torch::zeros({4, 8}), w = torch::zeros({3, 8}), b = torch::zeros({3});
  const auto a = torch::zeros({4}, torch::kLong);
  EXPECT_NO_THROW(fl::taken_q(z, w, b, a));
  EXPECT_THROW(fl::taken_q(z, torch::zeros({3, 7}), b, a), std::invalid_argument);
  EXPECT_THROW(fl::taken_q(z, w, b, torch::zeros({5}, torch::kLong)), std::invalid_argument);
  EXPECT_THROW(fl::taken_q(z, w, b, torch::zeros({4})), std::invalid_argument);  // float actions
  try {
    fl::taken_q(z, w, b, torch::full({4}, 3, torch::kLong));
    FAIL() << "an action outside w was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("action 3 outside the 3 rows"), std::string::npos) << e.what();
  }
}
