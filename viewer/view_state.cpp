#include "viewer/view_state.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace firl::viewer {

using nlohmann::json;

namespace {
json num_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
}  // namespace

ViewState::ViewState(const config::Config& cfg)
    : cfg_(cfg), model_(cfg.world), seed_(cfg.seed), agents_(model_.num_agents()),
      round0_match_(model_.num_agents(), -1) {}

void ViewState::touch() {
  ++version_;
  last_msg_ = std::chrono::steady_clock::now();
  any_msg_ = true;
}

void ViewState::reset_episode(uint32_t episode) {
  have_episode_ = true;
  episode_ = episode;
  round_ = 0;
  for (auto& a : agents_) a = Agent{};
  std::fill(round0_match_.begin(), round0_match_.end(), -1);
  graph_.reset();
}

bool ViewState::follow_episode(uint32_t episode, uint32_t round) {
  if (!have_episode_ || episode > episode_ || (episode != episode_ && round <= 1)) {
    reset_episode(episode);
    return true;
  }
  return episode == episode_;
}

void ViewState::on_export(const Export& m) {
  std::lock_guard<std::mutex> lk(mu_);
  ++counts_["export"];
  if (m.agent_id >= agents_.size() || !follow_episode(m.episode, m.round)) {
    ++ignored_;
    return;
  }
  Agent& a = agents_[m.agent_id];
  if (a.has_export && a.ex.round > m.round) return;  // late sample of an older round
  a.has_export = true;
  a.ex = m;
  round_ = std::max(round_, m.round);
  if (m.round == 0) {
    const world::State s = world::reset(model_, seed_, episode_);
    const Vec2 p = s.positions[m.agent_id];
    round0_match_[m.agent_id] = std::hypot(p.x - m.position.x, p.y - m.position.y) < 1e-3 ? 1 : 0;
  }
  touch();
}

void ViewState::on_decision(const Decision& m) {
  std::lock_guard<std::mutex> lk(mu_);
  ++counts_["decision"];
  if (m.agent_id >= agents_.size() || !follow_episode(m.episode, m.round)) {
    ++ignored_;
    return;
  }
  Agent& a = agents_[m.agent_id];
  if (a.has_decision && a.dec.round > m.round) return;
  a.has_decision = true;
  a.dec = m;
  touch();
}

void ViewState::on_perception(const Perception& m) {
  std::lock_guard<std::mutex> lk(mu_);
  ++counts_["perception"];
  if (m.agent_id >= agents_.size() || !follow_episode(m.episode, m.round)) {
    ++ignored_;
    return;
  }
  Agent& a = agents_[m.agent_id];
  a.per.push_back(m);
  if (a.per.size() > 4) a.per.erase(a.per.begin());
  touch();
}

void ViewState::on_graph_step(const GraphStep& m) {
  std::lock_guard<std::mutex> lk(mu_);
  ++counts_["graph_step"];
  if (!follow_episode(m.episode, m.round)) {
    ++ignored_;
    return;
  }
  if (!graph_ || graph_->round <= m.round) graph_ = m;
  touch();
}

void ViewState::on_control(const Control& m) {
  std::lock_guard<std::mutex> lk(mu_);
  ++counts_["control"];
  if (m.kind == ControlKind::kEpisodeStart) {
    seed_ = m.seed;
    seed_source_ = "control";
    mode_ = m.mode;
    have_mode_ = true;
    if (!have_episode_ || m.episode != episode_ || round_ > 1) reset_episode(m.episode);
  }
  touch();
}

void ViewState::on_status(const Status& m) {
  std::lock_guard<std::mutex> lk(mu_);
  ++counts_["status"];
  if (m.role == Role::kLearner) learner_ = m;
  touch();
}

uint64_t ViewState::version() const {
  std::lock_guard<std::mutex> lk(mu_);
  return version_;
}

json ViewState::snapshot() {
  std::lock_guard<std::mutex> lk(mu_);
  const auto& w = cfg_.world;
  const uint32_t n = model_.num_agents();
  const uint32_t R = round_;
  json j;
  j["version"] = version_;
  j["episode"] = have_episode_ ? json(episode_) : json(nullptr);
  j["round"] = R;
  j["rounds"] = cfg_.episode.rounds;
  j["expected"] = n;
  j["lattice"] = {{"rows", w.lattice_rows}, {"cols", w.lattice_cols}};
  j["mode"] = have_mode_ ? json(mode_ == RunMode::kTrain ? "train" : mode_ == RunMode::kEval ? "eval" : "deploy")
                         : json(nullptr);
  j["seed"] = seed_;
  j["seed_source"] = seed_source_;
  j["age_s"] = any_msg_ ? json(std::chrono::duration<double>(std::chrono::steady_clock::now() - last_msg_).count())
                        : json(nullptr);
  j["world"] = {{"coverage_range", w.coverage_range},
                {"comm_range", w.comm_range},
                {"threshold", w.threshold}};
  // Extent of the lattice (with a margin of one spacing), for the page's initial view.
  {
    const double x0 = w.lattice_origin_x, y0 = w.lattice_origin_y;
    const double x1 = x0 + (w.lattice_cols > 0 ? w.lattice_cols - 1 : 0) * w.lattice_spacing;
    const double y1 = y0 + (w.lattice_rows > 0 ? w.lattice_rows - 1 : 0) * w.lattice_spacing;
    const double m = w.lattice_spacing;
    j["bounds"] = {x0 - m, y0 - m, x1 + m, y1 + m};
  }

  // The phenomena rebuilt from (config, seed, episode), at round R.
  world::State st = world::reset(model_, seed_, have_episode_ ? episode_ : 0);
  st.round = R;
  for (size_t k = 0; k < st.phenomena.size(); ++k) {
    st.phenomena[k].center.x += st.phenomena[k].velocity.x * model_.dt() * R;
    st.phenomena[k].center.y += st.phenomena[k].velocity.y * model_.dt() * R;
  }
  int matched = 0, mismatched = 0;
  for (int v : round0_match_) {
    if (v == 1) ++matched;
    if (v == 0) ++mismatched;
  }
  json ph = json::array();
  for (size_t k = 0; k < st.phenomena.size(); ++k) {
    const auto& spec = model_.phenomena()[k];
    ph.push_back({{"x", st.phenomena[k].center.x},
                  {"y", st.phenomena[k].center.y},
                  {"vx", st.phenomena[k].velocity.x},
                  {"vy", st.phenomena[k].velocity.y},
                  {"sigma", spec.sigma},
                  {"amplitude", spec.amplitude},
                  {"random_center", spec.uniform_center},
                  {"moving", spec.speed > 0}});
  }
  j["phenomena"] = ph;
  j["phenomena_check"] = {{"status", mismatched > 0 ? "mismatch" : matched > 0 ? "verified" : "unverified"},
                          {"matched", matched},
                          {"mismatched", mismatched}};

  // Agents with an export in this episode; positions into the state for coverage and rewards.
  std::vector<bool> present(n, false);
  std::vector<uint32_t> missing;
  for (uint32_t i = 0; i < n; ++i) {
    const Agent& a = agents_[i];
    present[i] = a.has_export;
    if (a.has_export) {
      st.positions[i] = a.ex.position;
    } else {
      st.positions[i] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
    }
    // Missing: no export in this episode, or none for the last completed round (R - 1).
    if (!a.has_export || a.ex.round + 1 < R) missing.push_back(i);
  }

  // Neighbourhoods: the perception of the agent's current round when we have it (what the
  // radio gave), else the geometry of the exported positions (distance <= comm_range).
  std::vector<std::vector<uint32_t>> nbrs(n);
  std::vector<bool> from_perception(n, false);
  const double R2 = w.comm_range * w.comm_range;
  for (uint32_t i = 0; i < n; ++i) {
    if (!present[i]) continue;
    const Agent& a = agents_[i];
    const Perception* per = nullptr;
    for (const auto& p : a.per)
      if (p.round == a.ex.round) per = &p;
    if (per != nullptr) {
      from_perception[i] = true;
      for (const auto& nb : per->neighbours)
        if (nb.id < n) nbrs[i].push_back(nb.id);
    } else {
      for (uint32_t u = 0; u < n; ++u) {
        if (u == i || !present[u]) continue;
        const double dx = st.positions[u].x - st.positions[i].x, dy = st.positions[u].y - st.positions[i].y;
        if (dx * dx + dy * dy <= R2) nbrs[i].push_back(u);
      }
    }
  }
  json links = json::array();
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t u : nbrs[i])
      if (u > i || std::find(nbrs[u].begin(), nbrs[u].end(), i) == nbrs[u].end()) links.push_back({i, u});
  uint32_t per_count = 0;
  for (bool b : from_perception) per_count += b;
  j["links"] = links;
  j["links_from_perception"] = per_count;

  // Rewards: the coordinator's graph step of the previous round (its rewards are on the state
  // after that round's actions, i.e. this round's positions), else computed here.
  const bool graph_now = graph_ && graph_->round + 1 == R && graph_->rewards.size() == n;
  json agents = json::array();
  uint32_t inside = 0, drawn = 0, pv_min = std::numeric_limits<uint32_t>::max(), pv_max = 0;
  bool any_pv = false;
  for (uint32_t i = 0; i < n; ++i) {
    if (!present[i]) continue;
    const Agent& a = agents_[i];
    double reward;
    if (graph_now) {
      reward = graph_->rewards[i];
    } else {
      double dmin = std::numeric_limits<double>::infinity();
      for (uint32_t u : nbrs[i]) {
        if (!present[u]) continue;
        dmin = std::min(dmin, std::hypot(st.positions[u].x - st.positions[i].x, st.positions[u].y - st.positions[i].y));
      }
      reward = world::reward_terms(model_, a.ex.zeta, nbrs[i].size(), dmin).total;
    }
    if (a.ex.zeta > w.threshold) ++inside;
    ++drawn;
    json ag = {{"id", i},
               {"x", a.ex.position.x},
               {"y", a.ex.position.y},
               {"zeta", num_or_null(a.ex.zeta)},
               {"source", a.ex.source},
               {"d", num_or_null(a.ex.distance)},
               {"tx", num_or_null(a.ex.theta.x)},
               {"ty", num_or_null(a.ex.theta.y)},
               {"round", a.ex.round},
               {"reward", num_or_null(reward)},
               {"stale", a.ex.round + 1 < R}};
    if (a.has_decision) {
      ag["action"] = a.dec.action;
      ag["explored"] = a.dec.explored;
      ag["pv"] = a.dec.policy_version;
      if (a.dec.action < model_.num_actions()) {
        const Vec2 v = model_.action_velocity(a.dec.action);
        ag["vx"] = v.x;
        ag["vy"] = v.y;
      }
      pv_min = std::min(pv_min, a.dec.policy_version);
      pv_max = std::max(pv_max, a.dec.policy_version);
      any_pv = true;
    }
    agents.push_back(std::move(ag));
  }
  j["agents"] = agents;
  j["agents_present"] = drawn;
  j["missing"] = missing;
  j["inside"] = inside;
  j["rewards_source"] = graph_now ? "coordinator" : "viewer";
  j["policy_version"] = any_pv ? json({{"min", pv_min}, {"max", pv_max}}) : json(nullptr);
  if (learner_)
    j["learner"] = {{"policy_version", learner_->policy_version},
                    {"updates", learner_->updates},
                    {"loss", learner_->loss},
                    {"episode", learner_->episode},
                    {"round", learner_->round}};

  // Coverage: the viewer's measure on the rebuilt phenomena (agents without an export are at
  // NaN and cover nothing), and the coordinator's when a graph step was published.
  double cov_viewer = std::numeric_limits<double>::quiet_NaN();
  if (drawn > 0) {
    world::State cs = st;
    // Absent agents sit on a present one (the union of discs is unchanged; NaN would make the
    // whole measure NaN).
    uint32_t first = 0;
    while (!present[first]) ++first;
    for (uint32_t i = 0; i < n; ++i)
      if (!present[i]) cs.positions[i] = cs.positions[first];
    try {
      cov_viewer = raster_.measure(model_, cs).coverage;
    } catch (const std::exception&) {
    }
  }
  j["coverage_viewer"] = num_or_null(cov_viewer);
  if (graph_) {
    j["coordinator"] = {{"round", graph_->round},
                        {"coverage", graph_->coverage},
                        {"inside", graph_->inside},
                        {"mean_reward", graph_->mean_reward},
                        {"epsilon", graph_->epsilon}};
    j["coverage"] = graph_->coverage;
    j["coverage_source"] = "coordinator";
  } else {
    j["coverage"] = num_or_null(cov_viewer);
    j["coverage_source"] = "viewer";
  }
  j["counts"] = counts_;
  j["ignored"] = ignored_;
  return j;
}

}  // namespace firl::viewer
