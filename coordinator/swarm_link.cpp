#include "coordinator/swarm_link.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include "agent/field_following.hpp"
#include "agent/learned_policy.hpp"
#include "agent/resend_schedule.hpp"

namespace firl::coordinator {

std::unique_ptr<agent::Policy> make_policy(const config::Config& cfg, uint32_t id) {
  switch (cfg.agent.policy) {
    case config::PolicyKind::kFieldFollowing:
      return std::make_unique<agent::FieldFollowingPolicy>();
    case config::PolicyKind::kRandom:
      (void)id;  // the core reseeds it per agent and episode
      return std::make_unique<agent::RandomPolicy>();
    case config::PolicyKind::kLearned:
      break;
  }
  return std::make_unique<agent::LearnedPolicy>(cfg.feature_set(), cfg.world.num_actions());
}

DdsSwarmLink::DdsSwarmLink(dds::Participant& p, std::unique_ptr<dds::Writer<Control>>& control, uint32_t num_agents,
                           double deadline_ms, bool per_agent_topics, double rematch_after_s)
    : participant_(p),
      control_(control),
      num_agents_(num_agents),
      deadline_ms_(deadline_ms),
      per_agent_topics_(per_agent_topics),
      rm_decision_(rematch_after_s) {
  heard_.assign(num_agents, false);
  if (num_agents > dds::kMaxNeighbours + 1)  // a perception may name every other agent
    throw std::invalid_argument("world: " + std::to_string(num_agents) + " agents; agent processes take at most " +
                                std::to_string(dds::kMaxNeighbours + 1) +
                                " (a perception over DDS names at most " + std::to_string(dds::kMaxNeighbours) +
                                " neighbours, idl/firl.idl)");
  decision_ = make_decision_reader();
  for (uint32_t i = 0; i < num_agents; ++i) perception_.push_back(make_perception_writer(i));
  rm_perception_.assign(num_agents, dds::Rematch(rematch_after_s));
}

std::unique_ptr<dds::Writer<Perception>> DdsSwarmLink::make_perception_writer(uint32_t agent) {
  // Over UDP, not data-sharing (idl/profiles/firl_profiles.xml, round traffic).
  return per_agent_topics_ ? std::make_unique<dds::Writer<Perception>>(participant_, "", dds::agent_topic<Perception>(agent),
                                                                       dds::Delivery::kTransport)
                           : std::make_unique<dds::Writer<Perception>>(participant_, dds::perception_partition(agent), "",
                                                                       dds::Delivery::kTransport);
}

std::unique_ptr<dds::Reader<Decision>> DdsSwarmLink::make_decision_reader() {
  return std::make_unique<dds::Reader<Decision>>(participant_, nullptr,
                                                 [this](Decision&& d) { on_decision(std::move(d)); });
}

std::string DdsSwarmLink::remake_unmatched(double now_s) {
  std::string agents;
  for (uint32_t i = 0; i < num_agents_; ++i)
    if (rm_perception_[i].due(perception_[i]->matched() > 0, now_s)) {
      perception_[i] = make_perception_writer(i);
      agents += (agents.empty() ? "" : ", ") + std::to_string(i);
    }
  std::string out = agents.empty() ? "" : "perception writers of agents " + agents;
  if (rm_decision_.due(decision_->matched() > 0, now_s)) {
    decision_ = make_decision_reader();
    out += std::string(out.empty() ? "" : ", ") + "the decision reader";
  }
  return out;
}

void DdsSwarmLink::listen_exports(dds::Participant& p) {
  exports_in_ = std::make_unique<dds::AllAgentsReader<Export>>(p, per_agent_topics_, num_agents_, dds::kAllExports);
}

void DdsSwarmLink::start_episode(const Control& c) { control_->write(c); }

bool DdsSwarmLink::ready() const {
  for (const auto& w : perception_)
    if (w->matched() < 1) return false;
  return decision_->matched() >= static_cast<int>(num_agents_);
}

std::string DdsSwarmLink::describe_unready() const {
  std::string deaf;
  uint32_t count = 0;
  for (uint32_t i = 0; i < num_agents_; ++i)
    if (perception_[i]->matched() < 1 && ++count <= 20) deaf += (deaf.empty() ? "" : ", ") + std::to_string(i);
  return std::to_string(count) + " agents' perception readers not matched (" + deaf + "), " +
         std::to_string(decision_->matched()) + " decision writers of " + std::to_string(num_agents_) + " matched";
}

void DdsSwarmLink::on_decision(Decision&& d) {
  bool wake = false;
  {
    std::lock_guard<std::mutex> lk(inbox_mu_);
    if (awaiting_ && d.agent_id < num_agents_ && d.run == await_run_ && d.episode == await_episode_ &&
        d.round == await_round_ && !heard_[d.agent_id]) {
      heard_[d.agent_id] = true;
      wake = ++heard_count_ == num_agents_;
      if (!repairing_) last_heard_ = std::chrono::steady_clock::now();
    }
    inbox_.push_back(std::move(d));
  }
  if (wake) signal_.notify();
}

std::vector<std::optional<Decision>> DdsSwarmLink::round(const std::vector<Perception>& perceptions) {
  const uint32_t round = perceptions.empty() ? 0 : perceptions[0].round;
  const uint32_t episode = perceptions.empty() ? 0 : perceptions[0].episode;
  const uint64_t run = perceptions.empty() ? 0 : perceptions[0].run;
  {
    // Earlier rounds' stragglers are stale now; the listener counts this round's decisions.
    std::lock_guard<std::mutex> lk(inbox_mu_);
    stale_ += inbox_.size();
    inbox_.clear();
    heard_.assign(num_agents_, false);
    heard_count_ = 0;
    last_heard_ = {};
    repairing_ = false;
    await_run_ = run;
    await_episode_ = episode;
    await_round_ = round;
    awaiting_ = true;
  }
  const auto started = std::chrono::steady_clock::now();  // writing 100 perceptions takes ms
  for (const auto& p : perceptions) perception_.at(p.agent_id)->write(p);
  // The first repair comes by a quarter of the decision deadline at the latest, so that a lost
  // decision is asked for again at least twice before its agent's position is held.
  int repair_ms = std::min(repair_.first_ms(), std::max(10, static_cast<int>(deadline_ms_ / 4)));
  auto repair_at = started + std::chrono::milliseconds(repair_ms);
  std::vector<std::optional<Decision>> out(num_agents_);
  uint32_t have = 0;
  // Deterministic training: an agent may wait kDeterministicWaitS for its neighbours' exports and
  // as long again for the weights; a decision is held only past both.
  const bool deterministic = !perceptions.empty() && perceptions[0].min_policy_version > 0;
  const double wait_ms = deadline_ms_ + (deterministic ? 2000 * kDeterministicWaitS : 0.0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::microseconds(static_cast<int64_t>(wait_ms * 1000));
  std::vector<Decision> batch;
  auto take = [&] {
    batch.clear();
    std::lock_guard<std::mutex> lk(inbox_mu_);
    batch.swap(inbox_);
  };
  while (have < num_agents_) {
    take();
    for (auto& d : batch) {
      if (d.agent_id >= num_agents_ || d.round != round || d.episode != episode || d.run != run) {
        ++stale_;
        continue;
      }
      if (!out[d.agent_id]) ++have;
      out[d.agent_id] = std::move(d);
    }
    if (have >= num_agents_) break;
    if (signal_.wait_until(std::min(deadline, repair_at))) continue;
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) break;
    if (now < repair_at) continue;
    // Perceptions and decisions are best-effort: send this round's perception again to each
    // agent not heard from. One that has decided answers with its decision again; one that is
    // waiting for its neighbours drops it.
    {
      std::lock_guard<std::mutex> lk(inbox_mu_);
      repairing_ = true;
    }
    for (const auto& p : perceptions)
      if (p.agent_id < num_agents_ && !out[p.agent_id]) {
        perception_[p.agent_id]->write(p);
        ++resent_;
      }
    repair_ms = repair_.next_ms(repair_ms);
    repair_at = now + std::chrono::milliseconds(repair_ms);
  }
  if (have < num_agents_) {  // last look at what arrived while timing out
    take();
    for (auto& d : batch)
      if (d.agent_id < num_agents_ && d.round == round && d.episode == episode && d.run == run && !out[d.agent_id])
        out[d.agent_id] = std::move(d);
  }
  {
    std::lock_guard<std::mutex> lk(inbox_mu_);
    awaiting_ = false;
    if (last_heard_ > started) repair_.add(std::chrono::duration<double, std::milli>(last_heard_ - started).count());
  }
  return out;
}

std::vector<std::optional<Export>> DdsSwarmLink::exports(uint32_t episode, uint32_t round) {
  std::vector<std::optional<Export>> out(num_agents_);
  if (!exports_in_) return out;
  // Exports precede decisions, so they are here by now; allow stragglers a moment.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  while (true) {
    std::vector<Export> in;
    exports_in_->take(in);
    for (auto& e : in)
      if (e.agent_id < num_agents_) latest_exports_[e.agent_id] = std::move(e);
    uint32_t have = 0;
    for (const auto& [id, e] : latest_exports_)
      if (e.episode == episode && e.round == round) ++have;
    if (have >= num_agents_ || std::chrono::steady_clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  for (const auto& [id, e] : latest_exports_)
    if (e.episode == episode && e.round == round) out[id] = e;
  return out;
}

std::vector<std::optional<Export>> InProcessSwarmLink::exports(uint32_t, uint32_t) {
  std::vector<std::optional<Export>> out;
  for (const auto& e : swarm_.exports()) out.emplace_back(e);
  return out;
}

InProcessSwarmLink::InProcessSwarmLink(const config::Config& cfg)
    : swarm_(cfg.world.num_agents(), cfg.agent, cfg.world, cfg.feature_set(),
             [&cfg](uint32_t id) { return make_policy(cfg, id); }) {
  swarm_.set_audiences_named(true);  // the coordinator names each perception's (scope_exports)
}

void InProcessSwarmLink::start_episode(const Control& c) { swarm_.start_episode(c.episode, c.seed, c.epsilon); }

std::vector<std::optional<Decision>> InProcessSwarmLink::round(const std::vector<Perception>& perceptions) {
  std::vector<Decision> d = swarm_.step(perceptions);
  std::vector<std::optional<Decision>> out;
  out.reserve(d.size());
  for (auto& x : d) out.emplace_back(std::move(x));
  return out;
}

}  // namespace firl::coordinator
