#include "recorder/rederive.hpp"

#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "agent/agent_core.hpp"
#include "agent/field_following.hpp"
#include "agent/learned_policy.hpp"
#include "policy/policy_weights.hpp"
#include "policy/qnet_eigen.hpp"
#include "recorder/dds_bridge.hpp"

namespace firl::recorder {

namespace {

std::unique_ptr<agent::Policy> make_policy(const config::Config& cfg) {
  switch (cfg.agent.policy) {
    case config::PolicyKind::kFieldFollowing: return std::make_unique<agent::FieldFollowingPolicy>();
    case config::PolicyKind::kRandom: return std::make_unique<agent::RandomPolicy>();
    case config::PolicyKind::kLearned: break;
  }
  return std::make_unique<agent::LearnedPolicy>(cfg.feature_set(), cfg.world.num_actions());
}

using Key = std::pair<uint32_t, uint32_t>;  // (episode, round)

// Decodes every message of `topic` as M, in log-time order; counts the undecodable ones.
template <class M>
std::vector<M> decode_all(const McapReader& r, const std::string& topic, uint32_t& bad) {
  std::vector<M> out;
  for (const auto& m : r.messages({topic})) {
    M v;
    if (decode(m.data, m.size, v))
      out.push_back(std::move(v));
    else
      ++bad;
  }
  return out;
}

std::string vec_diff(const char* name, const std::vector<float>& a, const std::vector<float>& b, float tol) {
  if (a.size() != b.size())
    return std::string(name) + " size " + std::to_string(a.size()) + " recorded, " + std::to_string(b.size()) +
           " re-derived";
  for (size_t i = 0; i < a.size(); ++i)
    if (!(std::fabs(a[i] - b[i]) <= tol) && !(std::isnan(a[i]) && std::isnan(b[i]))) {
      std::ostringstream s;
      s << name << "[" << i << "] " << a[i] << " recorded, " << b[i] << " re-derived";
      return s.str();
    }
  return "";
}

// What differs between a recorded and a re-derived export ("" when nothing).
std::string export_diff(const Export& a, const Export& b) {
  std::ostringstream s;
  auto same = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  if (!same(a.position.x, b.position.x) || !same(a.position.y, b.position.y)) s << "export position; ";
  if (!same(a.zeta, b.zeta)) s << "export zeta; ";
  if (a.source != b.source) s << "export source " << a.source << " recorded, " << b.source << " re-derived; ";
  if (!same(a.distance, b.distance)) s << "export distance " << a.distance << " recorded, " << b.distance << " re-derived; ";
  if (!same(a.theta.x, b.theta.x) || !same(a.theta.y, b.theta.y))
    s << "export theta (" << a.theta.x << ", " << a.theta.y << ") recorded, (" << b.theta.x << ", " << b.theta.y
      << ") re-derived; ";
  const std::string f = vec_diff("export features", a.features, b.features, 0.0f);
  if (!f.empty()) s << f << "; ";
  return s.str();
}

std::string decision_diff(const Decision& a, const Decision& b) {
  std::ostringstream s;
  if (a.action != b.action) s << "action " << a.action << " recorded, " << b.action << " re-derived; ";
  if (a.explored != b.explored) s << "explored " << a.explored << " recorded, " << b.explored << " re-derived; ";
  if (a.policy_version != b.policy_version)
    s << "policy version " << a.policy_version << " recorded, " << b.policy_version << " re-derived; ";
  std::string f = vec_diff("features", a.features, b.features, 0.0f);
  if (!f.empty()) s << f << "; ";
  f = vec_diff("q_values", a.q_values, b.q_values, 1e-5f);
  if (!f.empty()) s << f << "; ";
  return s.str();
}

}  // namespace

RederiveReport rederive(const McapReader& recording, uint32_t agent_id, const config::Config& cfg) {
  RederiveReport rep;
  rep.agent = agent_id;
  uint32_t bad = 0;

  // The recorded inputs and outputs, indexed by (episode, round).
  std::map<uint32_t, Control> starts;  // first start of each episode
  for (auto& c : decode_all<Control>(recording, "firl/control", bad))
    if (c.kind == ControlKind::kEpisodeStart && starts.count(c.episode) == 0) starts[c.episode] = c;
  std::map<Key, Perception> perceptions;
  for (auto& p : decode_all<Perception>(recording, "firl/perception", bad))
    if (p.agent_id == agent_id) perceptions.emplace(Key{p.episode, p.round}, std::move(p));
  std::map<Key, std::map<uint32_t, Export>> exports;  // (episode, round) -> sender -> first export
  for (auto& e : decode_all<Export>(recording, "firl/export", bad)) exports[{e.episode, e.round}].emplace(e.agent_id, e);
  std::map<Key, Decision> decisions;
  for (auto& d : decode_all<Decision>(recording, "firl/decision", bad))
    if (d.agent_id == agent_id) decisions.emplace(Key{d.episode, d.round}, std::move(d));
  std::map<uint32_t, WeightsMsg> weights;
  for (auto& w : decode_all<WeightsMsg>(recording, "firl/weights", bad)) weights.emplace(w.version, std::move(w));
  if (bad != 0) rep.notes.push_back(std::to_string(bad) + " recorded messages could not be decoded");
  if (perceptions.empty())
    throw std::invalid_argument("the recording holds no perception of agent " + std::to_string(agent_id));

  agent::AgentCore core(agent_id, cfg.agent, cfg.world, cfg.feature_set(), make_policy(cfg));
  core.set_synchronous(true);
  uint32_t installed_version = 0;
  bool started = false;
  uint32_t episode = 0;

  for (const auto& [key, p] : perceptions) {
    // Plain variables, not a structured binding: a lambda below uses them (C++17 lets clang refuse
    // to capture a binding).
    const uint32_t ep = key.first, round = key.second;
    // A new episode: start it as the recorded control message said.
    if (!started || ep != episode) {
      auto s = starts.find(ep);
      if (s == starts.end()) {
        rep.notes.push_back("episode " + std::to_string(ep) + ": no episode start recorded, not checked");
        continue;
      }
      core.start_episode(ep, s->second.seed, s->second.epsilon);
      started = true;
      episode = ep;
      ++rep.episodes;
    }
    auto dec = decisions.find(key);
    // The policy version the recorded decision names, from the recorded weights.
    if (dec != decisions.end()) {
      if (agent::LearnedPolicy* lp = core.learned_policy()) {
        const uint32_t v = dec->second.policy_version;
        if (v != installed_version) {
          if (v == 0) {
            lp->set_network(nullptr);
            installed_version = 0;
          } else if (auto w = weights.find(v); w != weights.end()) {
            try {
              lp->set_network(std::make_shared<const policy::EigenQNet>(policy::from_message(w->second)));
              installed_version = v;
            } catch (const std::exception& e) {
              rep.divergences.push_back({ep, round, "recorded weights version " + std::to_string(v) + " refused: " + e.what()});
            }
          } else {
            rep.divergences.push_back({ep, round, "weights version " + std::to_string(v) + " not in the recording"});
          }
        }
      }
    }
    // Phase 1, and the export against the recorded one.
    Export mine;
    try {
      mine = core.begin_round(p);
    } catch (const std::exception& e) {
      rep.divergences.push_back({ep, round, std::string("perception refused: ") + e.what()});
      continue;
    }
    const auto& round_exports = exports[key];
    // Inputs the recording lacks (a neighbour's export of this or the previous round, e.g. sent
    // before the recorder discovered that agent): a difference then is not a divergence.
    std::string lacking;
    for (const auto& n : p.neighbours) {
      const bool now = round_exports.count(n.id) != 0;
      bool before = true;
      if (round > 0 && perceptions.count({ep, round - 1}) != 0) {
        auto prev = exports.find({ep, round - 1});
        before = prev != exports.end() && prev->second.count(n.id) != 0;
      }
      if (!now || !before) lacking += (lacking.empty() ? "" : ", ") + std::to_string(n.id);
    }
    auto report = [&](const std::string& what) {
      if (what.empty()) return;
      if (lacking.empty())
        rep.divergences.push_back({ep, round, what});
      else
        rep.notes.push_back("episode " + std::to_string(ep) + " round " + std::to_string(round) + ": " + what +
                            " (not counted: exports of agents " + lacking + " are missing from the recording)");
    };
    if (auto it = round_exports.find(agent_id); it != round_exports.end()) report(export_diff(it->second, mine));
    // The neighbours' exports of this round, as the agent heard them.
    for (const auto& [sender, e] : round_exports)
      if (sender != agent_id) core.accept_export(e);
    if (dec == decisions.end()) {
      ++rep.missing;
      rep.notes.push_back("episode " + std::to_string(ep) + " round " + std::to_string(round) +
                          ": no recorded decision, not compared");
      continue;
    }
    std::vector<Export> heard;
    for (const auto& n : p.neighbours)
      if (auto it = round_exports.find(n.id); it != round_exports.end()) heard.push_back(it->second);
    // Phase 2, and the decision against the recorded one.
    const Decision d = core.decide(heard);
    ++rep.rounds;
    report(decision_diff(dec->second, d));
    if (!lacking.empty()) ++rep.incomplete;
  }
  return rep;
}

}  // namespace firl::recorder
