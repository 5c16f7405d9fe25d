// Transition pairing, ring buffers, sampling and their binary checkpoint form.
#include "learner/replay_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace firl::learner {

namespace {

template <typename V>
void write_vec(std::ostream& out, const std::vector<V>& v) {
  write_u64(out, v.size());
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(V)));
}

template <typename V>
std::vector<V> read_vec(std::istream& in) {
  const uint64_t n = read_u64(in);
  if (n > (uint64_t{1} << 32)) throw std::runtime_error("checkpoint: vector of " + std::to_string(n) + " entries");
  std::vector<V> v(n);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(V)));
  if (!in) throw std::runtime_error("checkpoint: truncated vector");
  return v;
}

void write_item(std::ostream& out, const GraphTransition& t) {
  write_u64(out, t.episode);
  write_u64(out, t.round);
  write_u64(out, t.num_nodes);
  write_u64(out, t.feature_dim);
  write_vec(out, t.features);
  write_vec(out, t.src);
  write_vec(out, t.dst);
  write_vec(out, t.actions);
  write_vec(out, t.rewards);
  write_vec(out, t.next_features);
  write_vec(out, t.next_src);
  write_vec(out, t.next_dst);
  write_vec(out, t.target_max);
  write_u64(out, t.target_stamp);
}

void read_item(std::istream& in, GraphTransition& t) {
  t.episode = static_cast<uint32_t>(read_u64(in));
  t.round = static_cast<uint32_t>(read_u64(in));
  t.num_nodes = static_cast<uint32_t>(read_u64(in));
  t.feature_dim = static_cast<uint32_t>(read_u64(in));
  t.features = read_vec<float>(in);
  t.src = read_vec<uint16_t>(in);
  t.dst = read_vec<uint16_t>(in);
  t.actions = read_vec<uint16_t>(in);
  t.rewards = read_vec<float>(in);
  t.next_features = read_vec<float>(in);
  t.next_src = read_vec<uint16_t>(in);
  t.next_dst = read_vec<uint16_t>(in);
  t.target_max = read_vec<float>(in);
  t.target_stamp = read_u64(in);
  const size_t n = t.num_nodes, nd = n * t.feature_dim;
  if (t.features.size() != nd || t.next_features.size() != nd || t.actions.size() != n ||
      t.rewards.size() != n || t.src.size() != t.dst.size() || t.next_src.size() != t.next_dst.size())
    throw std::runtime_error("checkpoint: inconsistent graph transition");
}

void write_item(std::ostream& out, const AgentTransition& t) {
  write_vec(out, t.features);
  write_u64(out, t.action);
  out.write(reinterpret_cast<const char*>(&t.reward), sizeof(float));
  write_vec(out, t.next_features);
}

void read_item(std::istream& in, AgentTransition& t) {
  t.features = read_vec<float>(in);
  t.action = static_cast<uint16_t>(read_u64(in));
  in.read(reinterpret_cast<char*>(&t.reward), sizeof(float));
  t.next_features = read_vec<float>(in);
  if (!in || t.features.size() != t.next_features.size())
    throw std::runtime_error("checkpoint: inconsistent agent transition");
}

void write_step(std::ostream& out, const GraphStep& s) {
  write_u64(out, s.episode);
  write_u64(out, s.round);
  write_u64(out, s.last ? 1 : 0);
  write_u64(out, s.num_nodes);
  write_u64(out, s.feature_dim);
  write_vec(out, s.features);
  write_vec(out, s.actions);
  write_vec(out, s.rewards);
  write_vec(out, s.edge_src);
  write_vec(out, s.edge_dst);
}

GraphStep read_step(std::istream& in) {
  GraphStep s;
  s.episode = static_cast<uint32_t>(read_u64(in));
  s.round = static_cast<uint32_t>(read_u64(in));
  s.last = read_u64(in) != 0;
  s.num_nodes = static_cast<uint16_t>(read_u64(in));
  s.feature_dim = static_cast<uint16_t>(read_u64(in));
  s.features = read_vec<float>(in);
  s.actions = read_vec<uint16_t>(in);
  s.rewards = read_vec<float>(in);
  s.edge_src = read_vec<uint16_t>(in);
  s.edge_dst = read_vec<uint16_t>(in);
  return s;
}

}  // namespace

void write_u64(std::ostream& out, uint64_t v) {
  char b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xFFu);
  out.write(b, 8);
}

uint64_t read_u64(std::istream& in) {
  unsigned char b[8];
  in.read(reinterpret_cast<char*>(b), 8);
  if (!in) throw std::runtime_error("checkpoint: truncated");
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(b[i]) << (8 * i);
  return v;
}

void write_string(std::ostream& out, const std::string& s) {
  write_u64(out, s.size());
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
}

std::string read_string(std::istream& in, uint64_t max_size) {
  const uint64_t n = read_u64(in);
  if (n > max_size) throw std::runtime_error("checkpoint: string of " + std::to_string(n) + " bytes");
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  if (!in) throw std::runtime_error("checkpoint: truncated string");
  return s;
}

std::string rng_state(const std::mt19937_64& rng) {
  std::ostringstream os;
  os << rng;
  return os.str();
}

void set_rng_state(std::mt19937_64& rng, const std::string& state) {
  std::istringstream is(state);
  std::mt19937_64 r;
  is >> r;
  if (is.fail()) throw std::runtime_error("checkpoint: malformed random generator state");
  rng = r;
}

void check_graph_step(const GraphStep& s, uint32_t num_actions) {
  const std::string where = "graph step episode " + std::to_string(s.episode) + " round " +
                            std::to_string(s.round) + ": ";
  const size_t n = s.num_nodes;
  if (s.feature_dim == 0) throw std::invalid_argument(where + "feature_dim is 0");
  if (s.features.size() != n * s.feature_dim)
    throw std::invalid_argument(where + std::to_string(s.features.size()) + " features, expected " +
                                std::to_string(n * s.feature_dim));
  if (s.actions.size() != n || s.rewards.size() != n)
    throw std::invalid_argument(where + "actions/rewards sizes differ from num_nodes " + std::to_string(n));
  if (s.edge_src.size() != s.edge_dst.size())
    throw std::invalid_argument(where + "edge_src and edge_dst sizes differ");
  for (size_t e = 0; e < s.edge_src.size(); ++e)
    if (s.edge_src[e] >= n || s.edge_dst[e] >= n || s.edge_src[e] == s.edge_dst[e])
      throw std::invalid_argument(where + "edge " + std::to_string(e) + " is a self loop or outside the graph");
  for (size_t i = 0; i < n; ++i)
    if (s.actions[i] >= num_actions)
      throw std::invalid_argument(where + "action " + std::to_string(s.actions[i]) + " of node " +
                                  std::to_string(i) + " >= " + std::to_string(num_actions));
  for (float v : s.features)
    if (!std::isfinite(v)) throw std::invalid_argument(where + "non-finite feature");
  for (float v : s.rewards)
    if (!std::isfinite(v)) throw std::invalid_argument(where + "non-finite reward");
}

std::optional<GraphTransition> TransitionAssembler::push(const GraphStep& step) {
  check_graph_step(step, num_actions_);
  std::optional<GraphTransition> out;
  // Pair with the pending step when this one is its direct successor in the same episode.
  if (pending_ && pending_->episode == step.episode && step.round == pending_->round + 1 &&
      pending_->num_nodes == step.num_nodes && pending_->feature_dim == step.feature_dim) {
    const GraphStep& p = *pending_;
    GraphTransition t;
    t.episode = p.episode;
    t.round = p.round;
    t.num_nodes = p.num_nodes;
    t.feature_dim = p.feature_dim;
    t.features = p.features;
    t.src = p.edge_src;
    t.dst = p.edge_dst;
    t.actions = p.actions;
    t.rewards = p.rewards;
    t.next_features = step.features;
    t.next_src = step.edge_src;
    t.next_dst = step.edge_dst;
    out = std::move(t);
  }
  // The last step of an episode has no successor: nothing stays pending.
  if (step.last) {
    pending_.reset();
  } else {
    pending_ = step;
  }
  return out;
}

void TransitionAssembler::save(std::ostream& out) const {
  write_u64(out, pending_ ? 1 : 0);
  if (pending_) write_step(out, *pending_);
}

void TransitionAssembler::load(std::istream& in) {
  if (read_u64(in) != 0) {
    GraphStep s = read_step(in);
    check_graph_step(s, num_actions_);
    pending_ = std::move(s);
  } else {
    pending_.reset();
  }
}

std::vector<AgentTransition> per_agent(const GraphTransition& t) {
  std::vector<AgentTransition> out(t.num_nodes);
  const size_t d = t.feature_dim;
  for (size_t i = 0; i < t.num_nodes; ++i) {
    out[i].features.assign(t.features.begin() + i * d, t.features.begin() + (i + 1) * d);
    out[i].action = t.actions[i];
    out[i].reward = t.rewards[i];
    out[i].next_features.assign(t.next_features.begin() + i * d, t.next_features.begin() + (i + 1) * d);
  }
  return out;
}

template <typename T>
RingBuffer<T>::RingBuffer(size_t capacity) : capacity_(capacity) {
  if (capacity == 0) throw std::invalid_argument("replay buffer capacity must be > 0");
  items_.reserve(std::min<size_t>(capacity, 1u << 16));
}

template <typename T>
void RingBuffer<T>::add(T item) {
  if (items_.size() < capacity_) {
    items_.push_back(std::move(item));
  } else {
    items_[next_] = std::move(item);
    next_ = (next_ + 1) % capacity_;
  }
}

template <typename T>
std::vector<size_t> RingBuffer<T>::sample(size_t count, std::mt19937_64& rng) const {
  const size_t n = items_.size();
  if (count > n)
    throw std::logic_error("replay sample of " + std::to_string(count) + " from " + std::to_string(n));
  // Floyd's algorithm: `count` distinct indices, each subset equally likely.
  std::vector<size_t> out;
  out.reserve(count);
  for (size_t j = n - count; j < n; ++j) {
    const size_t t = std::uniform_int_distribution<size_t>(0, j)(rng);
    out.push_back(std::find(out.begin(), out.end(), t) == out.end() ? t : j);
  }
  return out;
}

template <typename T>
void RingBuffer<T>::save(std::ostream& out) const {
  write_u64(out, capacity_);
  write_u64(out, next_);
  write_u64(out, items_.size());
  for (const auto& t : items_) write_item(out, t);
}

template <typename T>
void RingBuffer<T>::load(std::istream& in) {
  const uint64_t cap = read_u64(in), next = read_u64(in), n = read_u64(in);
  if (cap != capacity_ || n > cap || next >= std::max<uint64_t>(cap, 1))
    throw std::runtime_error("checkpoint: replay buffer of capacity " + std::to_string(cap) +
                             " does not fit capacity " + std::to_string(capacity_));
  std::vector<T> items(n);
  for (auto& t : items) read_item(in, t);
  items_ = std::move(items);
  next_ = next;
}

template class RingBuffer<GraphTransition>;
template class RingBuffer<AgentTransition>;

}  // namespace firl::learner
