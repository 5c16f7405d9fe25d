// The field-calculus runtime on static graphs: gradient against Dijkstra, G's vector, C's counts,
// rep, folds and the neighbour table's timeouts.
#include <gtest/gtest.h>

#include <functional>
#include <queue>

#include "agent/field.hpp"
#include "agent/splitmix.hpp"

namespace firl::agent {
namespace {

// A static graph: positions and undirected edges.
struct Graph {
  std::vector<Vec2> pos;
  std::vector<std::vector<uint32_t>> adj;
  void edge(uint32_t a, uint32_t b) {
    adj[a].push_back(b);
    adj[b].push_back(a);
  }
  size_t size() const { return pos.size(); }
};

Graph line(const std::vector<double>& xs) {
  Graph g;
  for (double x : xs) g.pos.push_back({x, 0.0});
  g.adj.resize(xs.size());
  for (uint32_t i = 0; i + 1 < xs.size(); ++i) g.edge(i, i + 1);
  return g;
}

// rows x cols lattice of `spacing`, jittered by up to `jitter`, 4- or 8-connected.
Graph grid(uint32_t rows, uint32_t cols, double spacing, double jitter, bool diagonals) {
  Graph g;
  SplitMix64 rng(42);
  for (uint32_t r = 0; r < rows; ++r)
    for (uint32_t c = 0; c < cols; ++c)
      g.pos.push_back({c * spacing + jitter * (2 * rng.uniform() - 1),
                       r * spacing + jitter * (2 * rng.uniform() - 1)});
  g.adj.resize(g.pos.size());
  auto at = [cols](uint32_t r, uint32_t c) { return r * cols + c; };
  for (uint32_t r = 0; r < rows; ++r)
    for (uint32_t c = 0; c < cols; ++c) {
      if (c + 1 < cols) g.edge(at(r, c), at(r, c + 1));
      if (r + 1 < rows) g.edge(at(r, c), at(r + 1, c));
      if (diagonals && r + 1 < rows && c + 1 < cols) g.edge(at(r, c), at(r + 1, c + 1));
      if (diagonals && r + 1 < rows && c > 0) g.edge(at(r, c), at(r + 1, c - 1));
    }
  return g;
}

// Shortest-path distances from the sources, and the hop count of those paths (fewest on ties).
struct Shortest {
  std::vector<double> dist;
  std::vector<uint32_t> hops;
};
Shortest dijkstra(const Graph& g, const std::vector<uint32_t>& sources) {
  Shortest s{std::vector<double>(g.size(), kInfinity), std::vector<uint32_t>(g.size(), 0)};
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (uint32_t v : sources) {
    s.dist[v] = 0;
    q.push({0, v});
  }
  while (!q.empty()) {
    auto [d, v] = q.top();
    q.pop();
    if (d > s.dist[v]) continue;
    for (uint32_t u : g.adj[v]) {
      const double nd = d + vec::norm(vec::sub(g.pos[u], g.pos[v]));
      if (nd < s.dist[u] - 1e-12 || (std::abs(nd - s.dist[u]) <= 1e-12 && s.hops[v] + 1 < s.hops[u])) {
        s.dist[u] = nd;
        s.hops[u] = s.hops[v] + 1;
        q.push({nd, u});
      }
    }
  }
  return s;
}

// Runs a program on every node of a static graph in synchronous rounds: each round reads the
// neighbours' exports of the previous round.
template <class E>
struct Sim {
  using Program = std::function<E(Round<E>&)>;
  Graph g;
  std::vector<NeighbourTable<E>> tables;
  std::vector<RepStore> reps;
  std::vector<E> out;
  uint32_t round = 0;

  explicit Sim(Graph graph) : g(std::move(graph)), tables(g.size(), NeighbourTable<E>(3, 5.0)), reps(g.size()) {}

  Perception perception(uint32_t v) const {
    Perception p;
    p.agent_id = v;
    p.round = round;
    p.position = g.pos[v];
    for (uint32_t u : g.adj[v]) p.neighbours.push_back({u, vec::sub(g.pos[u], g.pos[v])});
    return p;
  }
  void step(const Program& program) {
    ++round;
    out.assign(g.size(), E{});
    for (uint32_t v = 0; v < g.size(); ++v) {
      const Perception p = perception(v);
      Round<E> r(p, tables[v], reps[v]);
      out[v] = program(r);
    }
    for (uint32_t v = 0; v < g.size(); ++v)
      for (uint32_t u : g.adj[v]) tables[v].put(u, out[u], round, 0.0);
  }
};

struct GradExport {
  double d = kInfinity;
};

void expect_gradient_converges(const Graph& g, const std::vector<uint32_t>& sources) {
  const Shortest s = dijkstra(g, sources);
  const uint32_t diameter = *std::max_element(s.hops.begin(), s.hops.end());
  Sim<GradExport> sim(g);
  auto program = [&](Round<GradExport>& r) {
    const bool src = std::find(sources.begin(), sources.end(), r.self_id()) != sources.end();
    return GradExport{gradient(r, src, [](const GradExport& e) { return e.d; })};
  };
  // Round 1 sets the sources; each further round carries distances one more hop.
  for (uint32_t k = 0; k <= diameter; ++k) sim.step(program);
  for (uint32_t v = 0; v < g.size(); ++v) EXPECT_NEAR(sim.out[v].d, s.dist[v], 1e-9) << "node " << v;
}

TEST(Gradient, LineEqualsShortestPathAfterDiameterRounds) {
  expect_gradient_converges(line({0, 3, 10, 11, 30, 31.5, 50, 80}), {0});
  expect_gradient_converges(line({0, 3, 10, 11, 30, 31.5, 50, 80}), {3});
}

TEST(Gradient, GridEqualsShortestPath) {
  expect_gradient_converges(grid(5, 6, 10.0, 2.0, false), {0});
  expect_gradient_converges(grid(6, 6, 10.0, 3.0, true), {7, 30});
}

TEST(Gradient, NotConvergedBeforeTheDistanceArrives) {
  Sim<GradExport> sim(line({0, 1, 2, 3}));
  auto program = [](Round<GradExport>& r) {
    return GradExport{gradient(r, r.self_id() == 0, [](const GradExport& e) { return e.d; })};
  };
  sim.step(program);
  EXPECT_EQ(sim.out[0].d, 0.0);
  EXPECT_EQ(sim.out[1].d, kInfinity);  // no neighbour export yet
  sim.step(program);
  EXPECT_EQ(sim.out[1].d, 1.0);
  EXPECT_EQ(sim.out[3].d, kInfinity);
}

TEST(Gradient, NoSourceIsInfinity) {
  Sim<GradExport> sim(line({0, 1, 2}));
  for (int k = 0; k < 5; ++k)
    sim.step([](Round<GradExport>& r) { return GradExport{gradient(r, false, [](const GradExport& e) { return e.d; })}; });
  for (const auto& e : sim.out) EXPECT_EQ(e.d, kInfinity);
}

struct CastExport {
  double d = kInfinity;
  Vec2 v;
};

TEST(GradientCast, VectorEqualsVectorToTheSource) {
  const Graph g = grid(5, 5, 200.0, 12.5, true);
  const uint32_t src = 12;
  const Shortest s = dijkstra(g, {src});
  Sim<CastExport> sim(g);
  auto program = [&](Round<CastExport>& r) {
    const Cast<Vec2> c = G<Vec2>(
        r, r.self_id() == src, Vec2{}, [](const CastExport& e) { return e.d; },
        [](const CastExport& e) { return e.v; },
        [](const Vec2& v, const Round<CastExport>::Neighbour& u) { return vec::add(v, u.rel); });
    return CastExport{c.distance, c.value};
  };
  for (int k = 0; k < 10; ++k) sim.step(program);
  for (uint32_t v = 0; v < g.size(); ++v) {
    const Vec2 want = vec::sub(g.pos[src], g.pos[v]);
    EXPECT_NEAR(sim.out[v].v.x, want.x, 1e-9) << "node " << v;
    EXPECT_NEAR(sim.out[v].v.y, want.y, 1e-9) << "node " << v;
    EXPECT_NEAR(sim.out[v].d, s.dist[v], 1e-9) << "node " << v;
  }
}

TEST(GradientCast, UnreachableKeepsInit) {
  Sim<CastExport> sim(line({0, 1}));
  for (int k = 0; k < 3; ++k)
    sim.step([](Round<CastExport>& r) {
      const Cast<Vec2> c = G<Vec2>(
          r, false, Vec2{7, 7}, [](const CastExport& e) { return e.d; },
          [](const CastExport& e) { return e.v; },
          [](const Vec2& v, const Round<CastExport>::Neighbour& u) { return vec::add(v, u.rel); });
      EXPECT_EQ(c.from, kNoId);
      return CastExport{c.distance, c.value};
    });
  EXPECT_EQ(sim.out[1].d, kInfinity);
  EXPECT_EQ(sim.out[1].v.x, 7.0);
}

struct CountExport {
  double d = kInfinity;
  uint32_t parent = kNoId;
  double count = 0;
};

// Counts the nodes towards the root with C along the gradient from the root.
std::vector<double> count_towards(const Graph& g, uint32_t root, int rounds) {
  Sim<CountExport> sim(g);
  auto program = [&](Round<CountExport>& r) {
    const double d = gradient(r, r.self_id() == root, [](const CountExport& e) { return e.d; });
    const Field<double> potential = r.nbr(d, [](const CountExport& e) { return e.d; });
    const Collect<double> c = C<double>(
        r, potential, 1.0, [](const CountExport& e) { return e.parent; },
        [](const CountExport& e) { return e.count; }, [](double a, double b) { return a + b; });
    return CountExport{d, c.parent, c.value};
  };
  for (int k = 0; k < rounds; ++k) sim.step(program);
  std::vector<double> counts;
  for (const auto& e : sim.out) counts.push_back(e.count);
  EXPECT_EQ(sim.out[root].parent, kNoId);
  return counts;
}

TEST(ConvergeCast, CountsTheNodesOfALine) {
  const Graph g = line({0, 1, 2, 3, 4, 5});
  const std::vector<double> counts = count_towards(g, 0, 12);
  for (uint32_t v = 0; v < g.size(); ++v) EXPECT_EQ(counts[v], 6.0 - v) << "node " << v;
}

TEST(ConvergeCast, CountsTheNodesOfATree) {
  // Binary tree of depth 2 below node 0, plus a chain of 2 below node 6: 9 nodes.
  Graph g;
  g.pos = {{0, 0}, {-20, -10}, {20, -10}, {-30, -20}, {-10, -20}, {10, -20}, {30, -20}, {30, -30}, {30, -40}};
  g.adj.resize(g.pos.size());
  g.edge(0, 1);
  g.edge(0, 2);
  g.edge(1, 3);
  g.edge(1, 4);
  g.edge(2, 5);
  g.edge(2, 6);
  g.edge(6, 7);
  g.edge(7, 8);
  const std::vector<double> counts = count_towards(g, 0, 12);
  EXPECT_EQ(counts[0], 9.0);
  EXPECT_EQ(counts[1], 3.0);
  EXPECT_EQ(counts[2], 5.0);
  EXPECT_EQ(counts[6], 3.0);
  EXPECT_EQ(counts[8], 1.0);
}

TEST(FindParent, LeastLowerPotentialSmallerIdOnTies) {
  Field<double> p;
  p.self = 5;
  p.nbrs = {{1, 6}, {3, 2}, {4, 2}};
  EXPECT_EQ(find_parent(p), 3u);
  p.self = 1;
  EXPECT_EQ(find_parent(p), kNoId);
}

TEST(Folds, WithAndWithoutSelf) {
  Field<double> f;
  f.self = 4;
  f.nbrs = {{2, 7}, {5, 1}, {9, 3}};
  EXPECT_EQ(min_hood(f), 1);
  EXPECT_EQ(max_hood(f), 7);
  EXPECT_EQ(sum_hood(f), 11);
  EXPECT_EQ(sum_hood_with_self(f), 15);
  f.self = 0;
  EXPECT_EQ(min_hood_with_self(f), 0);
  f.self = 8;
  EXPECT_EQ(max_hood_with_self(f), 8);
  EXPECT_EQ(arg_min_hood(f)->first, 5u);
  Field<double> empty;
  empty.self = 3;
  EXPECT_EQ(min_hood(empty), kInfinity);
  EXPECT_EQ(max_hood_with_self(empty), 3);
  EXPECT_FALSE(arg_min_hood(empty).has_value());
  EXPECT_EQ(fold_hood(f, std::string{}, [](std::string s, double v) { return s + std::to_string(int(v)); }), "713");
}

TEST(Rep, KeepsStateAcrossRoundsByKey) {
  Sim<GradExport> sim(line({0, 1}));
  std::vector<int> seen;
  for (int k = 0; k < 4; ++k)
    sim.step([&](Round<GradExport>& r) {
      const int n = r.rep<int>("count", 0, [](int c) { return c + 1; });
      const int m = r.rep<int>("tens", 0, [](int c) { return c + 10; });
      if (r.self_id() == 0) seen.push_back(n * 100 + m);
      return GradExport{};
    });
  EXPECT_EQ(seen, (std::vector<int>{110, 220, 330, 440}));
}

TEST(Round, AlignsOnlySensedNeighboursWithExportsAscending) {
  NeighbourTable<GradExport> table(3, 5.0);
  table.put(9, GradExport{1}, 1, 0);
  table.put(2, GradExport{2}, 1, 0);
  table.put(4, GradExport{3}, 1, 0);  // has an export but is not sensed
  RepStore reps;
  Perception p;
  p.agent_id = 0;
  p.neighbours = {{9, {3, 4}}, {2, {1, 0}}, {7, {0, 1}}, {0, {1, 1}}};  // 7: no export; 0: self
  Round<GradExport> r(p, table, reps);
  ASSERT_EQ(r.neighbours().size(), 2u);
  EXPECT_EQ(r.neighbours()[0].id, 2u);
  EXPECT_EQ(r.neighbours()[1].id, 9u);
  EXPECT_EQ(r.nbr_range().nbrs[1].second, 5.0);  // x_u - x_v as sensed now
  EXPECT_EQ(r.nbr_vector().nbrs[0].second.x, 1.0);
}

TEST(NeighbourTable, SilentNeighbourDropsOutAfterRounds) {
  NeighbourTable<GradExport> table(3, 1e9);
  ASSERT_TRUE(table.put(1, GradExport{}, 10, 0.0));
  EXPECT_FALSE(table.put(1, GradExport{}, 10, 0.0));  // duplicate round
  EXPECT_FALSE(table.put(1, GradExport{}, 9, 0.0));   // older round
  table.expire(13, 0.0);
  EXPECT_NE(table.find(1), nullptr);
  table.expire(14, 0.0);
  EXPECT_EQ(table.find(1), nullptr);
}

TEST(NeighbourTable, SilentNeighbourDropsOutAfterSeconds) {
  NeighbourTable<GradExport> table(1000, 5.0);
  table.put(1, GradExport{}, 1, 100.0);
  table.put(2, GradExport{}, 1, 103.0);
  table.expire(1, 105.0);
  EXPECT_NE(table.find(1), nullptr);
  table.expire(1, 105.5);
  EXPECT_EQ(table.find(1), nullptr);
  EXPECT_NE(table.find(2), nullptr);
  table.expire(1, 108.5);
  EXPECT_EQ(table.size(), 0u);
}

}  // namespace
}  // namespace firl::agent
