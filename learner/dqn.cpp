// DqnTrainer: the DQN update, epsilon schedule, weights export and checkpoints (see dqn.hpp).
#include "learner/dqn.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <torch/torch.h>
#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "learner/qnet_torch.hpp"

namespace firl::learner {

namespace {

constexpr char kMagic[] = "FIRLDQN1";

// Copies every parameter of `from` into `to` (same architecture), without autograd.
void copy_params(torch::nn::Module& from, torch::nn::Module& to) {
  torch::NoGradGuard no_grad;
  auto src = from.parameters(true);
  auto dst = to.parameters(true);
  for (size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
}

}  // namespace

struct DqnTrainer::Impl {
  config::Config cfg;
  policy::Spec spec;
  bool gnn = true;
  GnnQNet gnn_online{nullptr}, gnn_target{nullptr};
  MlpQNet mlp_online{nullptr}, mlp_target{nullptr};
  std::unique_ptr<torch::optim::RMSprop> optimizer;
  GraphReplay graphs;
  AgentReplay agents;
  TransitionAssembler assembler;
  std::mt19937_64 rng;
  uint64_t updates = 0;
  uint64_t target_generation = 1;  // bumped at every target sync; stamps the target cache
  uint32_t episode = 0;
  uint32_t version = 0;
  bool target_cache = true;

  Impl(const config::Config& c, uint32_t feature_dim)
      : cfg(c),
        spec(DqnTrainer::spec_for(c, feature_dim)),
        gnn(spec.arch == "gnn"),
        graphs(c.learner.buffer),
        agents(c.learner.mlp_buffer),
        assembler(spec.actions),
        rng(c.seed ^ 0x9E3779B97F4A7C15ull) {}

  torch::nn::Module& online() { return gnn ? static_cast<torch::nn::Module&>(*gnn_online) : *mlp_online; }
  torch::nn::Module& target() { return gnn ? static_cast<torch::nn::Module&>(*gnn_target) : *mlp_target; }
  size_t batch() const { return gnn ? cfg.learner.batch : cfg.learner.mlp_batch; }

  UpdateStats update_gnn();
  UpdateStats update_mlp();
  UpdateStats finish(const torch::Tensor& q, const torch::Tensor& y);
};

policy::Spec DqnTrainer::spec_for(const config::Config& cfg, uint32_t feature_dim) {
  policy::Spec s;
  s.in = feature_dim;
  s.actions = cfg.world.num_actions();
  if (cfg.method == config::Method::kMlp) {
    s.arch = "mlp";
    s.feature_set = "firl";
    s.hidden = cfg.network.mlp_hidden;
    s.hidden2 = cfg.network.mlp_hidden;
  } else {
    s.arch = "gnn";
    s.feature_set = cfg.method == config::Method::kGnn ? "nofield" : "firl";
    s.hidden = cfg.network.hidden;
    s.hidden2 = cfg.network.hidden2;
  }
  return s;
}

DqnTrainer::DqnTrainer(const config::Config& cfg, uint32_t feature_dim)
    : impl_(std::make_unique<Impl>(cfg, feature_dim)) {
  Impl& m = *impl_;
  // Keep freed large blocks in the heap. By default glibc serves the update's ~1 MB tensors
  // with fresh mmap()s and returns them at free(), so every GEMM output page faults again;
  // on these VMs that cost ~4x the arithmetic (measured: 23 -> 107 updates/s).
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's maximum on 64-bit
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
#endif
  // Threads: intra-op from config; one inter-op thread (it can only be set once per process).
  torch::set_num_threads(std::max(1, cfg.learner.threads));
  try {
    at::set_num_interop_threads(1);
  } catch (const std::exception&) {
  }
  // Networks from the seed; the target starts as a copy of the online network.
  torch::manual_seed(cfg.seed);
  if (m.gnn) {
    m.gnn_online = GnnQNet(m.spec);
    m.gnn_target = GnnQNet(m.spec);
  } else {
    m.mlp_online = MlpQNet(m.spec);
    m.mlp_target = MlpQNet(m.spec);
  }
  copy_params(m.online(), m.target());
  for (auto& p : m.target().parameters()) p.set_requires_grad(false);
  m.optimizer = std::make_unique<torch::optim::RMSprop>(
      m.online().parameters(), torch::optim::RMSpropOptions(cfg.learner.lr)
                                   .alpha(cfg.learner.rms_alpha)
                                   .eps(cfg.learner.rms_eps));
}

DqnTrainer::~DqnTrainer() = default;

size_t DqnTrainer::observe(const GraphStep& step) {
  auto t = impl_->assembler.push(step);
  impl_->episode = step.episode;
  if (!t) return 0;
  add(*t);
  return impl_->gnn ? 1 : t->num_nodes;
}

void DqnTrainer::add(const GraphTransition& t) {
  if (impl_->gnn) {
    impl_->graphs.add(t);
  } else {
    for (auto& a : per_agent(t)) impl_->agents.add(std::move(a));
  }
}

bool DqnTrainer::ready() const {
  return (impl_->gnn ? impl_->graphs.size() : impl_->agents.size()) >= impl_->batch();
}

UpdateStats DqnTrainer::update() {
  if (!ready()) throw std::logic_error("DqnTrainer::update: the buffer holds less than a batch");
  return impl_->gnn ? impl_->update_gnn() : impl_->update_mlp();
}

// The GNN update, top to bottom: sample, merge graphs, targets from the target network, then
// (finish) Huber loss, backward, clip, RMSprop step, target sync.
UpdateStats DqnTrainer::Impl::update_gnn() {
  const int64_t in = spec.in;
  // Sample a batch of graph transitions.
  const std::vector<size_t> picked = graphs.sample(batch(), rng);
  std::vector<GraphTransition*> batch_t;
  for (size_t i : picked) batch_t.push_back(&graphs.at(i));

  // Targets from the target network: max_a' Q_target(G'_o) per node, computed (merged into one
  // dense batch) only for transitions whose cache predates the current target network.
  {
    torch::NoGradGuard no_grad;
    std::vector<GraphTransition*> stale;
    std::vector<GraphRef> stale_next;
    for (GraphTransition* t : batch_t)
      if (!target_cache || t->target_stamp != target_generation) {
        // A transition sampled twice in one batch is computed once.
        if (std::find(stale.begin(), stale.end(), t) != stale.end()) continue;
        stale.push_back(t);
        stale_next.push_back(t->next_obs());
      }
    if (!stale.empty()) {
      const DenseBatch next = make_dense_batch(stale_next, in);
      const auto next_max = std::get<0>(gnn_target->forward_nodes(next).max(1)).contiguous();  // [T']
      const float* v = next_max.data_ptr<float>();
      for (GraphTransition* t : stale) {
        t->target_max.assign(v, v + t->num_nodes);
        t->target_stamp = target_generation;
        v += t->num_nodes;
      }
    }
  }

  // Merge the observations into one dense batch; gather actions, rewards and next maxima.
  std::vector<GraphRef> obs;
  std::vector<int64_t> actions;
  std::vector<float> rewards, next_max;
  for (const GraphTransition* t : batch_t) {
    obs.push_back(t->obs());
    actions.insert(actions.end(), t->actions.begin(), t->actions.end());
    rewards.insert(rewards.end(), t->rewards.begin(), t->rewards.end());
    next_max.insert(next_max.end(), t->target_max.begin(), t->target_max.end());
  }
  const DenseBatch cur = make_dense_batch(obs, in);
  const auto a = torch::tensor(actions, torch::kLong);                // [T]
  const auto r = torch::tensor(rewards, torch::kFloat);               // [T]
  const auto m = torch::tensor(next_max, torch::kFloat);              // [T]
  const auto y = r + static_cast<float>(cfg.learner.gamma) * m;       // [T] TD targets

  // Q(s, a) of the online network on every node of the batch: only the taken action's row of
  // l2 is needed, so taken_q computes that one instead of all actions (same values, less work).
  const auto z = gnn_online->trunk_nodes(cur);                        // [T, hidden2]
  const auto q = taken_q(z, gnn_online->l2->weight, gnn_online->l2->bias, a);  // [T]
  return finish(q, y);
}

// The MLP update: the same steps on per-agent transitions.
UpdateStats DqnTrainer::Impl::update_mlp() {
  const int64_t in = spec.in;
  const std::vector<size_t> picked = agents.sample(batch(), rng);
  const int64_t n = static_cast<int64_t>(picked.size());
  auto x = torch::empty({n, in});                                     // [n, in]
  auto x2 = torch::empty({n, in});                                    // [n, in]
  auto a = torch::empty({n}, torch::kLong);                           // [n]
  auto r = torch::empty({n});                                         // [n]
  for (int64_t k = 0; k < n; ++k) {
    const AgentTransition& t = agents.at(picked[static_cast<size_t>(k)]);
    std::copy(t.features.begin(), t.features.end(), x.data_ptr<float>() + k * in);
    std::copy(t.next_features.begin(), t.next_features.end(), x2.data_ptr<float>() + k * in);
    a.data_ptr<int64_t>()[k] = t.action;
    r.data_ptr<float>()[k] = t.reward;
  }
  torch::Tensor y;
  {
    torch::NoGradGuard no_grad;
    y = r + static_cast<float>(cfg.learner.gamma) * std::get<0>(mlp_target->forward(x2).max(1));  // [n]
  }
  const auto q = mlp_online->forward(x).gather(1, a.unsqueeze(1)).squeeze(1);  // [n]
  return finish(q, y);
}

// Huber loss over all nodes, backward, gradient value clipping, RMSprop step, target sync.
UpdateStats DqnTrainer::Impl::finish(const torch::Tensor& q, const torch::Tensor& y) {
  namespace F = torch::nn::functional;
  const auto loss = F::huber_loss(q, y, F::HuberLossFuncOptions().delta(cfg.learner.huber_delta));  // []
  optimizer->zero_grad();
  loss.backward();
  torch::nn::utils::clip_grad_value_(online().parameters(), cfg.learner.grad_clip);
  optimizer->step();

  UpdateStats s;
  s.loss = loss.item<double>();
  s.mean_q = q.detach().mean().item<double>();
  s.updates = ++updates;
  if (cfg.learner.target_sync > 0 && updates % cfg.learner.target_sync == 0) {
    copy_params(online(), target());
    ++target_generation;
    s.target_synced = true;
  }
  return s;
}

double DqnTrainer::epsilon(uint32_t episode) const {
  const auto& l = impl_->cfg.learner;
  return l.eps_min + (l.eps_max - l.eps_min) * std::exp(-l.eps_decay * episode);
}

policy::Weights DqnTrainer::weights(uint32_t version) const {
  return export_weights(impl_->online(), impl_->spec, version);
}

policy::Weights DqnTrainer::target_weights() const {
  return export_weights(impl_->target(), impl_->spec, impl_->version);
}

void DqnTrainer::set_weights(const policy::Weights& w) {
  if (w.spec != impl_->spec)
    throw policy::PolicyError("set_weights: weights " + w.spec.describe() + " do not fit " +
                              impl_->spec.describe());
  import_weights(impl_->online(), w);
  import_weights(impl_->target(), w);
  ++impl_->target_generation;
}

void DqnTrainer::save_checkpoint(const std::string& path) const {
  const Impl& m = *impl_;
  Impl& mm = *impl_;
  std::ostringstream out(std::ios::binary);
  // Header and counters.
  out.write(kMagic, 8);
  write_string(out, m.spec.describe());
  write_u64(out, m.updates);
  write_u64(out, m.target_generation);
  write_u64(out, m.episode);
  write_u64(out, m.version);
  write_string(out, rng_state(m.rng));
  // Replay contents and the pending step.
  m.graphs.save(out);
  m.agents.save(out);
  m.assembler.save(out);
  // Networks and optimizer state, as one libtorch archive.
  {
    torch::serialize::OutputArchive archive, online, target, optim;
    mm.online().save(online);
    mm.target().save(target);
    m.optimizer->save(optim);
    archive.write("online", online);
    archive.write("target", target);
    archive.write("optimizer", optim);
    std::ostringstream blob(std::ios::binary);
    archive.save_to(blob);
    write_string(out, blob.str());
  }
  const std::string bytes = out.str();
  // Temp file beside the target, flushed to disk, renamed over it.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw std::runtime_error(path + ": cannot create '" + tmp + "': " + std::strerror(errno));
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write checkpoint: " + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename '" + tmp + "': " + std::strerror(e));
  }
}

void DqnTrainer::load_checkpoint(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error(path + ": cannot open checkpoint: " + std::strerror(errno));
  std::stringstream in(std::ios::in | std::ios::out | std::ios::binary);
  in << file.rdbuf();
  try {
    char magic[8];
    in.read(magic, 8);
    if (!in || std::memcmp(magic, kMagic, 8) != 0) throw std::runtime_error("not a firl DQN checkpoint");
    const std::string spec = read_string(in, 1024);
    if (spec != impl_->spec.describe())
      throw std::runtime_error("checkpoint is for " + spec + ", trainer is " + impl_->spec.describe());
    // Read everything into a fresh state first, so a corrupt file leaves the trainer unchanged.
    const uint64_t updates = read_u64(in);
    const uint64_t generation = read_u64(in);
    const uint32_t episode = static_cast<uint32_t>(read_u64(in));
    const uint32_t version = static_cast<uint32_t>(read_u64(in));
    std::mt19937_64 rng;
    set_rng_state(rng, read_string(in, 1 << 16));
    GraphReplay graphs(impl_->cfg.learner.buffer);
    AgentReplay agents(impl_->cfg.learner.mlp_buffer);
    TransitionAssembler assembler(impl_->spec.actions);
    graphs.load(in);
    agents.load(in);
    assembler.load(in);
    const std::string blob = read_string(in);
    // Networks into scratch modules, then copied over (keeps the optimizer's parameters).
    torch::serialize::InputArchive archive, online_ar, target_ar, optim_ar;
    std::istringstream blob_in(blob, std::ios::binary);
    archive.load_from(blob_in);
    archive.read("online", online_ar);
    archive.read("target", target_ar);
    archive.read("optimizer", optim_ar);
    Impl& m = *impl_;
    std::shared_ptr<torch::nn::Module> on, tg;
    if (m.gnn) {
      on = GnnQNet(m.spec).ptr();
      tg = GnnQNet(m.spec).ptr();
    } else {
      on = MlpQNet(m.spec).ptr();
      tg = MlpQNet(m.spec).ptr();
    }
    on->load(online_ar);
    tg->load(target_ar);
    {
      // Try the optimizer state on a scratch optimizer first.
      torch::optim::RMSprop probe(on->parameters(), torch::optim::RMSpropOptions(m.cfg.learner.lr));
      probe.load(optim_ar);
    }
    // Commit.
    copy_params(*on, m.online());
    copy_params(*tg, m.target());
    m.optimizer->load(optim_ar);
    m.updates = updates;
    m.target_generation = generation;
    m.episode = episode;
    m.version = version;
    m.rng = rng;
    m.graphs = std::move(graphs);
    m.agents = std::move(agents);
    m.assembler = std::move(assembler);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": bad checkpoint at byte " +
                             std::to_string(static_cast<long long>(in.tellg())) + ": " + e.what());
  }
}

const policy::Spec& DqnTrainer::spec() const { return impl_->spec; }
config::Method DqnTrainer::method() const { return impl_->cfg.method; }
uint64_t DqnTrainer::updates() const { return impl_->updates; }
size_t DqnTrainer::buffer_size() const { return impl_->gnn ? impl_->graphs.size() : impl_->agents.size(); }
uint32_t DqnTrainer::episode() const { return impl_->episode; }
void DqnTrainer::set_episode(uint32_t episode) { impl_->episode = episode; }
uint32_t DqnTrainer::version() const { return impl_->version; }
void DqnTrainer::set_version(uint32_t version) { impl_->version = version; }
void DqnTrainer::set_target_cache(bool on) { impl_->target_cache = on; }

}  // namespace firl::learner
