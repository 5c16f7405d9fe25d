#include "agent/agent_node.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include "agent/agent_core.hpp"
#include "agent/resend_schedule.hpp"
#include "agent/silence_watch.hpp"
#include "agent/export_scope.hpp"
#include "agent/field_following.hpp"
#include "agent/firl_program.hpp"
#include "agent/learned_policy.hpp"
#include "coordinator/neighbourhood.hpp"
#include "coordinator/world.hpp"
#include "dds/endpoint.hpp"
#include "dds/rematch.hpp"
#include "policy/policy_weights.hpp"
#include "policy/qnet_eigen.hpp"

namespace firl::agent {

using Clock = std::chrono::steady_clock;

// A wait for exports or weights longer than this is logged while it lasts (once per round), so a
// stalled swarm names the neighbour it waits for long before the wait ends. Seconds.
constexpr int kStallNoticeS = 5;
// An agent not linked to a coordinator (agent_node.cpp, linked_to()) says so this often, with what
// its discovery knows. Seconds.
constexpr int kLinkNoticeS = 15;
// With the discovery-server profile (dds.rematch_after_s): a matched reader of a neighbour in
// radio range that has heard nothing for this many rounds and seconds is made again, and an
// agent with two neighbours whose readers stayed silent after being made again makes its
// participant again (agent/silence_watch.hpp); so does one whose unmatched readers of two
// neighbours, made again, stayed unmatched kSilentS. An agent with no perception for kStarvedS,
// and then for the rematch wait, while its reader is matched, makes its participant again too
// (rejoin()).
constexpr uint32_t kSilentRounds = 10;
constexpr double kSilentS = 12.0;  // and seconds: past the DDS lease (10 s), which unmatches a dead neighbour
constexpr uint32_t kSilentRemakes = 2;
constexpr double kStarvedS = 5.0;
// Export readers of two neighbours remade and still unmatched (dds/rematch.hpp) make the
// participant again at once, then again at the earliest 60 s later, then after doubling waits up
// to 8 minutes (the wait starts over once every export reader has matched).
constexpr double kExportsRejoinFirstS = 60.0;
constexpr double kExportsRejoinMaxS = 480.0;

// Exports are best-effort; when an agent re-sends its export: agent/resend_schedule.hpp.

namespace {
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::unique_ptr<Policy> make_policy(const config::Config& cfg) {
  switch (cfg.agent.policy) {
    case config::PolicyKind::kFieldFollowing: return std::make_unique<FieldFollowingPolicy>();
    case config::PolicyKind::kRandom: return std::make_unique<RandomPolicy>();
    case config::PolicyKind::kLearned: break;
  }
  return std::make_unique<LearnedPolicy>(cfg.feature_set(), cfg.world.num_actions());
}
}  // namespace

struct AgentNode::Impl {
  NodeOptions opt;
  const config::Config& cfg;
  std::atomic<bool> stopping{false};
  bool shutdown = false;
  uint32_t id = 0;
  std::string tag;  // for log lines

  std::unique_ptr<dds::Participant> participant;
  // The main thread's wake-up. Its deadline (the round's timers and the export re-send) moves
  // every round, often from a DDS thread: a timerfd moves without waking it (dds::Signal).
  dds::Signal signal{dds::Signal::kMovableDeadline};
  std::unique_ptr<dds::Reader<Control>> control_in;
  std::unique_ptr<dds::Reader<WeightsMsg>> weights_in;
  std::unique_ptr<dds::Reader<Export>> exports_in;  // dds.scope_by partition: one reader, moved between partitions
  // dds.scope_by topic: one reader per agent in scope, on that agent's export topic.
  std::map<uint32_t, std::unique_ptr<dds::Reader<Export>>> export_readers;
  uint64_t exports_of_dropped = 0;  // messages heard by readers of export_readers since deleted
  std::unique_ptr<dds::Reader<Perception>> perception_in;
  std::unique_ptr<dds::Writer<Export>> export_out;
  std::unique_ptr<dds::Writer<Decision>> decision_out;
  std::unique_ptr<dds::Writer<Status>> status_out;
  std::unique_ptr<AgentCore> core;

  // This round's export, re-sent until the next round (agent/resend_schedule.hpp).
  std::optional<Export> own_export;
  Clock::time_point resend_at = Clock::time_point::max();
  int resend_interval_ms = ResendSchedule::kMinMs;
  ResendSchedule resend;
  uint64_t exports_resent = 0;

  bool episode_started = false;
  std::optional<Control> pending_start;   // newest episode start not yet applied
  std::optional<Perception> pending;      // newest perception not yet handled
  std::map<uint32_t, Export> latest;      // newest export of each sender, of the current run

  // Coordinator runs (protocol/messages.hpp, Control). When the coordinator dies the agent just
  // goes on blocking on its DDS waits (a wake-up and a heartbeat a second); when one
  // starts again, its first episode start carries a run id this agent has not been in, and that
  // alone decides: the agent starts that episode afresh whatever its number (the core reset, the
  // old run's neighbour exports and held-back exports forgotten) and retires the old run, whose
  // late traffic is then dropped. Perceptions and exports of a run whose start has not arrived
  // yet wait for it (topics are not ordered with one another). A re-sent start of the current
  // run (late joiners get one) restarts nothing.
  uint64_t current_run = 0;         // the run this agent takes part in (0: none yet)
  std::set<uint64_t> retired;       // runs this agent has left
  std::vector<Export> early;        // exports of a run not started here yet, in arrival order
  Clock::time_point last_perception = Clock::now();
  bool told_waiting = false;        // "waiting for the coordinator" logged since the last perception

  // Exports arrive on the DDS listener thread. They queue here, and the round goes on only when
  // the last awaited neighbour export of the current round has come (try_advance on that thread,
  // or a wake-up of the main thread): once per round instead of once per export. Between rounds
  // they wait: the next perception drains them.
  std::mutex inbox_mu;
  std::vector<Export> inbox;
  bool awaiting = false;
  uint32_t await_episode = 0, await_round = 0;
  uint64_t await_run = 0;
  std::set<uint32_t> await_ids;  // neighbours whose export of (await_run, await_episode, await_round) is missing

  // Cheap checks on the listener thread, so that a malformed export never stands in for the real
  // one it claims to be (the core validates fully on the main thread).
  bool plausible(const Export& e) const {
    return e.agent_id != id && e.agent_id < cfg.world.num_agents() && e.features.size() == kFeatureDim &&
           std::all_of(e.features.begin(), e.features.end(), [](float x) { return std::isfinite(x); });
  }

  void on_export(Export&& e) {
    bool wake = false;
    {
      std::lock_guard<std::mutex> lk(inbox_mu);
      if (awaiting && plausible(e) && e.run == await_run && e.episode == await_episode && e.round == await_round &&
          await_ids.erase(e.agent_id) && await_ids.empty())
        wake = true;
      inbox.push_back(std::move(e));
    }
    if (!wake) return;
    if (rounds_on_dds)
      try_advance();
    else
      signal.notify();
  }
  // Export scope (dds.export_scope radio): the agents whose export partitions this agent
  // subscribes to, sorted; when it changes: agent/export_scope.hpp.
  std::vector<uint32_t> scope;
  uint64_t scope_changes = 0, rounds_run = 0;

  // The export scope `p` asks for, when it differs from the current one (agent/export_scope.hpp).
  std::optional<std::vector<uint32_t>> scope_for(const Perception& p) const {
    if (cfg.dds.export_scope != config::ExportScope::kRadio) return std::nullopt;
    std::vector<uint32_t> want;
    want.reserve(p.nearby.size() + p.neighbours.size());
    for (uint32_t u : p.nearby)
      if (u != id && u < cfg.world.num_agents()) want.push_back(u);
    for (const auto& n : p.neighbours)
      if (n.id != id && n.id < cfg.world.num_agents()) want.push_back(n.id);
    std::sort(want.begin(), want.end());
    want.erase(std::unique(want.begin(), want.end()), want.end());
    return rescope(scope, std::move(want), cfg.dds.export_slack);
  }
  // Subscribes to the scope `p` asks for, before the round's export goes out. On the main thread
  // only: a round that changes it is left to the main thread (start_round_if_due).
  void scope_exports(const Perception& p) {
    std::optional<std::vector<uint32_t>> next = scope_for(p);
    if (!next) return;
    if (advancing_on_dds) {  // never: start_round_if_due leaves such a round to the main thread
      log("export scope change on a DDS thread: left to the main thread's next round");
      main_needed = true;
      return;
    }
    subscribe_exports(*next);
    scope = std::move(*next);
    ++scope_changes;
  }

  // Decisions go over the transports, not data-sharing: after a coordinator was killed (SIGKILL)
  // mid-round, an agent's data-sharing decision writer failed nearly every later write, to the
  // next coordinator too (CoordinatorRestart.AgentsWaitIdleAndRejoinTheNextCoordinator under
  // load, 1 run in 4 to 12; bench/HISTORY.md, session 24).
  std::unique_ptr<dds::Writer<Decision>> make_decision_writer() {
    return std::make_unique<dds::Writer<Decision>>(*participant, std::string(), std::string(),
                                                   dds::Delivery::kTransport);
  }

  bool by_topic() const { return config::per_agent_topics(cfg.dds); }
  // Listens to the exports of `ids` (sorted) and no others.
  void subscribe_exports(const std::vector<uint32_t>& ids) {
    if (!by_topic()) {
      std::vector<std::string> parts;
      for (uint32_t u : ids) parts.push_back(dds::export_partition(u));
      exports_in->set_partitions(parts, dds::kNoExports);
      return;
    }
    for (auto it = export_readers.begin(); it != export_readers.end();) {
      if (std::binary_search(ids.begin(), ids.end(), it->first)) {
        ++it;
        continue;
      }
      exports_of_dropped += it->second->counters().messages.load();
      rm_exports.erase(it->first);
      silence.forget(it->first);
      it = export_readers.erase(it);
    }
    for (uint32_t u : ids)
      if (export_readers.count(u) == 0) export_readers.emplace(u, make_neighbour_reader(u));
  }
  uint64_t exports_heard() const {
    if (!by_topic()) return exports_in->counters().messages.load();
    uint64_t n = exports_of_dropped;
    for (const auto& [u, r] : export_readers) n += r->counters().messages.load();
    return n;
  }

  // The round this agent took last and, once it has decided it, the decision. Perceptions and
  // decisions are best-effort: the coordinator sends a round's perception again to an agent whose
  // decision has not come (coordinator/swarm_link.cpp). A copy of a decided round is answered with
  // the same decision again; one of the round in progress is dropped (its decision is coming).
  struct RoundKey {
    uint64_t run = 0;
    uint32_t episode = 0, round = 0;
    bool of(const Perception& p) const { return p.run == run && p.episode == episode && p.round == round; }
  };
  std::optional<RoundKey> taken;
  std::optional<Decision> decided;  // of `taken`
  uint64_t decisions_resent = 0;
  // True when `p` is a copy of the round taken last (answered, if decided, with its decision).
  bool answer_copy(const Perception& p) {
    if (!taken || !taken->of(p)) return false;
    if (decided) {
      decision_out->write(*decided);
      ++decisions_resent;
    }
    return true;
  }

  uint32_t weights_rejected = 0;
  uint32_t last_round = 0;
  Clock::time_point last_heartbeat{};
  std::vector<std::string> was_linked;  // linked_to() at the last heartbeat
  Clock::time_point t0 = Clock::now();

  // Every match wakes the main thread (a writer's too: linked_to() may change).
  explicit Impl(NodeOptions o) : opt(std::move(o)), cfg(opt.config) { dds::MatchWatchers::process().add(&signal); }
  // DDS endpoints go first: their listener threads use the inbox and the core declared below them.
  ~Impl() {
    std::lock_guard<std::mutex> lk(state_mu);  // no round on a DDS thread uses them meanwhile
    drop_dds();
    dds::MatchWatchers::process().remove(&signal);
  }
  void drop_dds() {
    perception_in.reset();
    if (exports_in) exports_of_dropped += exports_in->counters().messages.load();
    exports_in.reset();
    for (const auto& [u, r] : export_readers) exports_of_dropped += r->counters().messages.load();
    export_readers.clear();
    weights_in.reset();
    control_in.reset();
    export_out.reset();
    decision_out.reset();
    status_out.reset();
    participant.reset();
  }

  void log(const std::string& s) const {
    std::fprintf(stderr, "[agent %s] %s\n", tag.c_str(), s.c_str());
    std::fflush(stderr);
  }
  double now_s() const { return opt.asynchronous ? seconds_since(t0) : 0.0; }

  // --id auto: ask the coordinator with a token until it answers.
  uint32_t request_id() {
    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    const std::string token = std::string(host) + ":" + std::to_string(::getpid()) + ":" +
                              std::to_string(Clock::now().time_since_epoch().count() % 1000000);
    log("asking the coordinator for an id (token " + token + ")");
    const auto start = Clock::now();
    auto last_ask = Clock::now() - std::chrono::seconds(10);
    while (!stopping) {
      if (seconds_since(last_ask) > 0.5) {
        Status s;
        s.role = Role::kAgent;
        s.id = 0xFFFFFFFFu;
        s.text = "id-request " + token;
        status_out->write(s);
        last_ask = Clock::now();
      }
      std::vector<Control> cs;
      control_in->take(cs);
      for (const auto& c : cs) {
        if (c.kind == ControlKind::kAssignId && c.text == token) return c.value;
        if (c.kind == ControlKind::kEpisodeStart) pending_start = c;
      }
      if (seconds_since(start) > opt.id_timeout_s)
        throw std::runtime_error("no id from the coordinator within " + std::to_string(opt.id_timeout_s) + " s");
      signal.wait_for(std::chrono::milliseconds(100));
    }
    throw std::runtime_error("stopped before an id was assigned");
  }

  // The participant and the endpoints an id request needs.
  void make_participant() {
    // Its DDS-Security identity: agent-<id>, or the shared `agent` identity while the id is unknown.
    participant = std::make_unique<dds::Participant>(cfg.dds, "firl-agent",
                                                     opt.id >= 0 ? "agent-" + std::to_string(opt.id) : "agent");
    control_in = std::make_unique<dds::Reader<Control>>(*participant, &signal);
    status_out = std::make_unique<dds::Writer<Status>>(*participant);
  }

  void setup() {
    make_participant();
    tag = opt.id >= 0 ? std::to_string(opt.id) : "auto";
    id = opt.id >= 0 ? static_cast<uint32_t>(opt.id) : request_id();
    tag = std::to_string(id);
    if (id >= cfg.world.num_agents())
      throw std::runtime_error("id " + std::to_string(id) + " is outside the swarm of " +
                               std::to_string(cfg.world.num_agents()) + " agents");
    core = std::make_unique<AgentCore>(id, cfg.agent, cfg.world, cfg.feature_set(), make_policy(cfg));
    core->set_synchronous(!opt.asynchronous);
    rounds_on_dds = !opt.asynchronous && cfg.agent.round_thread == config::RoundThread::kDds;
    if (!opt.policy_file.empty()) {
      policy::Weights w = policy::load_safetensors(opt.policy_file);
      if (w.version == 0) w.version = 1;  // as the coordinator hands such a file out
      install(w, opt.policy_file);
    }
    make_round_endpoints();
    rm_rejoin = dds::Rematch(rematch_first_s());
    joined_at = Clock::now();
    link_notice_at = joined_at + std::chrono::seconds(kLinkNoticeS);
    log(std::string("joined domain ") + std::to_string(participant->domain()) + " (" + participant->describe() + ", " +
        (opt.asynchronous ? "asynchronous" : "synchronous") + ")");
  }

  // Every endpoint but those of make_participant().
  void make_round_endpoints() {
    weights_in = std::make_unique<dds::Reader<WeightsMsg>>(*participant, &signal);
    // Exports: each agent writes in a partition (or on a topic) of its own; this one listens to
    // those its radio reaches (scope_exports), or to all.
    if (by_topic()) {
      if (cfg.dds.export_scope == config::ExportScope::kAll) {
        std::vector<uint32_t> all;
        for (uint32_t u = 0; u < cfg.world.num_agents(); ++u)
          if (u != id) all.push_back(u);
        subscribe_exports(all);
      }
    } else {
      exports_in = make_export_reader();
    }
    // Only this agent's perceptions: the coordinator writes each agent's in a partition (or on a
    // topic) of its own.
    perception_in = make_perception_reader();
    export_out = make_export_writer();
    decision_out = make_decision_writer();
    for (dds::Rematch* r : {&rm_perception, &rm_decision, &rm_status, &rm_control, &rm_weights, &rm_export_out})
      *r = dds::Rematch(rematch_first_s());
    rm_exports.clear();
    silence.clear();
  }

  // Makes the participant and every endpoint again, under a new GUID prefix; the agent's state
  // (episode, round, neighbours' exports, policy) stays. For when the discovery server has lost
  // this participant's endpoints for good (agent/silence_watch.hpp): remade one by one, each was
  // skipped again. Only between rounds, from the main thread.
  uint64_t participants_remade = 0;
  void rejoin(const std::string& why) {
    log("making its DDS participant again: " + why + " (" + link_state() + ")");
    drop_dds();
    make_participant();
    make_round_endpoints();
    scope.clear();  // the next perception subscribes to its neighbourhood's exports again
    first_scope_tried = false;
    was_linked.clear();
    ++participants_remade;
    rm_rejoin = dds::Rematch(2 * rematch_first_s());
    heartbeat(true);
  }

  std::unique_ptr<dds::Reader<Perception>> make_perception_reader() {
    const std::string own_partition = by_topic() ? "" : dds::perception_partition(id);
    const std::string own_topic = by_topic() ? dds::agent_topic<Perception>(id) : "";
    // Over UDP (the profiles' comment on round traffic says why).
    return std::make_unique<dds::Reader<Perception>>(
        *participant, &signal, nullptr, 1000, own_partition, own_topic, dds::Delivery::kTransport, std::nullopt,
        rounds_on_dds ? std::function<void()>([this] { try_advance(); }) : nullptr);
  }
  // Exports go over the transports, as perceptions do (dds::Delivery): then, with `local` (UDP
  // on loopback, one host) and barring loss, one receive thread takes an agent's perceptions and
  // exports in the order they were sent, so that a neighbour's export of the last round is in
  // before this round's perception, which its decision came before (by data-sharing, on a
  // listener thread of its own, it could come after, and Γ then ran without it: a full
  // training's policy differed from in-process's, session 22). With local-shm (exports by
  // shared memory, perceptions by UDP) or across hosts, the two take different paths.
  std::unique_ptr<dds::Writer<Export>> make_export_writer() {
    return by_topic() ? std::make_unique<dds::Writer<Export>>(*participant, "", dds::agent_topic<Export>(id),
                                                              dds::Delivery::kTransport)
                      : std::make_unique<dds::Writer<Export>>(*participant, dds::export_partition(id),
                                                              std::string(), dds::Delivery::kTransport);
  }
  std::unique_ptr<dds::Reader<Export>> make_neighbour_reader(uint32_t u) {
    return std::make_unique<dds::Reader<Export>>(*participant, nullptr, [this](Export&& e) { on_export(std::move(e)); },
                                                 1000, "", dds::agent_topic<Export>(u), dds::Delivery::kTransport,
                                                 export_recipient());
  }
  // Exports only to the agents in range (dds/recipient_filter.hpp): with the radio's scope, in
  // synchronous rounds (a free-running agent's export outlives the perception that named them).
  bool filters_exports() const {
    return cfg.dds.filter_exports && cfg.dds.export_scope == config::ExportScope::kRadio && !opt.asynchronous;
  }
  std::optional<uint32_t> export_recipient() const {
    return filters_exports() ? std::optional<uint32_t>(id) : std::nullopt;
  }

  // Discovery-server profile: an endpoint that should have matched and has not is made again
  // (dds/rematch.hpp): the coordinator's four, the learner's weights, and with a topic per agent
  // each neighbour's export reader and, while some neighbour's is matched, the export writer.
  // The first wait is dds.rematch_after_s, up to 40 % longer by id, so that a swarm that started
  // together does not make them all again at once.
  double rematch_first_s() const { return config::rematch_after_s(cfg.dds) * (1.0 + 0.05 * (id % 9)); }
  dds::Rematch rm_perception, rm_decision, rm_status, rm_control, rm_weights, rm_export_out;
  std::map<uint32_t, dds::Rematch> rm_exports;
  // Neighbour readers matched but silent (agent/silence_watch.hpp); rejoin_why: set when the
  // participant is to be made again (rejoin(), between rounds).
  SilenceWatch silence{kSilentRounds, kSilentS};
  std::string rejoin_why;
  // An agent whose episode has started and whose perception reader is matched, but that has had no
  // perception for kStarvedS and then for the rematch wait (its reader never reached the
  // coordinator's writer through the server), makes its participant again; then at doubling waits.
  dds::Rematch rm_rejoin{0};
  // When the participant may next be made again for export readers remade in vain, and the wait
  // after that (rematch_endpoints()).
  double exports_rejoin_at = 0, exports_rejoin_wait = kExportsRejoinFirstS;
  uint64_t endpoints_remade = 0;
  bool learner_expected = false;  // an episode start with exploration, or a round asking for a policy version
  void remade(const std::string& what) {
    ++endpoints_remade;
    log("made the " + what + " again: it had not matched (" + std::to_string(endpoints_remade) + " so far)");
  }
  double rematch_checked_s = -1;
  void rematch_endpoints() {
    if (config::rematch_after_s(cfg.dds) <= 0) return;
    const double t = seconds_since(t0);
    if (t - rematch_checked_s < 1.0) return;  // once a second is enough, and not a cost per round
    rematch_checked_s = t;
    const bool starved = episode_started && perception_in->matched() > 0 && seconds_since(last_perception) > kStarvedS;
    if (rm_rejoin.due(!starved, t) && rejoin_why.empty())
      rejoin_why = "no perception for " + std::to_string(static_cast<int>(seconds_since(last_perception))) +
                   " s though its reader is matched";
    if (!rejoin_why.empty()) return;
    auto remake = [&](dds::Rematch& rm, auto& endpoint, auto make, const char* what) {
      if (!rm.due(endpoint->matched() > 0, t)) return;
      try {
        endpoint = make();
        remade(what);
      } catch (const std::exception& e) {  // the old one stays; the next wait tries again
        log(std::string("could not make the ") + what + " again: " + e.what());
      }
    };
    remake(rm_perception, perception_in, [&] { return make_perception_reader(); }, "perception reader");
    remake(rm_decision, decision_out, [&] { return make_decision_writer(); }, "decision writer");
    remake(rm_status, status_out, [&] { return std::make_unique<dds::Writer<Status>>(*participant); },
           "status writer");
    remake(rm_control, control_in, [&] { return std::make_unique<dds::Reader<Control>>(*participant, &signal); },
           "control reader");
    if (learner_expected)
      remake(rm_weights, weights_in, [&] { return std::make_unique<dds::Reader<WeightsMsg>>(*participant, &signal); },
             "weights reader");
    if (!by_topic()) return;
    bool any_heard = false;
    for (auto& [u, r] : export_readers) {
      any_heard = any_heard || r->matched() > 0;
      auto rm = rm_exports.try_emplace(u, rematch_first_s()).first;
      if (!rm->second.due(r->matched() > 0, t)) continue;
      exports_of_dropped += r->counters().messages.load();
      r = make_neighbour_reader(u);
      remade("export reader of agent " + std::to_string(u));
    }
    // Never matched, remade and unmatched still, for two neighbours, once the rounds run: the
    // server's entry of this participant is what is broken (dds/rematch.hpp), and this agent
    // waits out the export deadline in every round with those neighbours; a new participant is
    // announced afresh. Not before round 0 (a slow start batch leaves neighbours unmatched),
    // and at doubling intervals: neighbours that never came (devices switched off before this
    // agent started) leave their readers unmatched too. The interval starts over once every
    // export reader has matched.
    uint32_t in_vain = 0, unmatched = 0;
    for (const auto& [u, r] : export_readers) {
      if (r->matched() == 0) ++unmatched;
      auto rm = rm_exports.find(u);
      if (rm != rm_exports.end() && rm->second.remade_in_vain(t, kSilentS)) ++in_vain;
    }
    if (unmatched == 0) exports_rejoin_wait = kExportsRejoinFirstS;
    if (in_vain >= 2 && rounds_run > 0 && t >= exports_rejoin_at) {
      rejoin_why =
          "the export readers of " + std::to_string(in_vain) + " neighbours did not match after being made again";
      exports_rejoin_at = t + exports_rejoin_wait;
      exports_rejoin_wait = std::min(2 * exports_rejoin_wait, kExportsRejoinMaxS);
      return;
    }
    if (rm_export_out.due(!any_heard || export_out->matched() > 0, t)) {
      export_out = make_export_writer();
      remade("export writer");
    }
  }

  // Radio scope: once linked to the coordinator, and before round 0, subscribes to the exports of
  // the agents round 0 of the first episode will name (the coordinator's scope_exports on the
  // world's reset positions, which this config fixes), so that their readers match while the rest
  // of the swarm is still linking. Else each agent made them when round 0 came, and at N = 200
  // through a discovery server they matched over the first ~9 rounds, each waiting out the export
  // deadline. Not at start: 200 agents announcing all their endpoints at once overran the
  // server, which then skipped endpoints whose participant it had not heard of yet. A wrong guess
  // (another seed or episode) is corrected at round 0.
  bool first_scope_tried = false;
  void subscribe_first_scope() {
    if (first_scope_tried || rounds_run > 0 || cfg.dds.export_scope != config::ExportScope::kRadio) return;
    first_scope_tried = true;
    try {
      const world::Model model(cfg.world);
      const world::State s = world::reset(model, cfg.seed, 0);
      std::vector<uint32_t> first = world::radius_neighbours(s.positions, config::export_reach(cfg)).at(id);
      subscribe_exports(first);
      scope = std::move(first);
    } catch (const std::exception& e) {
      log(std::string("no export scope before round 0: ") + e.what());
    }
  }

  std::unique_ptr<dds::Reader<Export>> make_export_reader() {
    const bool all = cfg.dds.export_scope == config::ExportScope::kAll;
    return std::make_unique<dds::Reader<Export>>(*participant, nullptr, [this](Export&& e) { on_export(std::move(e)); },
                                                 100000, all ? dds::kAllExports : dds::kNoExports, "",
                                                 dds::Delivery::kTransport, export_recipient());
  }

  // Swaps in new weights between rounds; a bad message is logged and the current policy kept.
  void install(const policy::Weights& w, const std::string& from) {
    LearnedPolicy* lp = core->learned_policy();
    if (lp == nullptr) return;
    if (w.spec.feature_set != config::to_string(cfg.feature_set()))
      throw std::invalid_argument("feature set '" + w.spec.feature_set + "' but this agent computes '" +
                                  config::to_string(cfg.feature_set()) + "'");
    lp->set_network(std::make_shared<const policy::EigenQNet>(w));
    log("policy version " + std::to_string(w.version) + " from " + from + " (" + w.spec.describe() + ")");
  }

  // The participants whose perception writer and decision reader this agent has both matched:
  // the coordinators it is linked to, sorted (a killed one stays until its DDS lease ends). The
  // coordinator starts round 0 only when every agent names it (protocol linked_text), as its own
  // view of the match can come first, and a perception sent then would be lost.
  // Asked every pass of the main loop: worked out again only after a match changed somewhere.
  const std::vector<std::string>& linked_to() {
    const uint64_t generation = dds::match_generation().load();
    if (generation == linked_generation) return linked_names;
    linked_generation = generation;  // read first: a match after it moves it again
    const std::vector<std::string> a = perception_in->matched_participants();
    const std::vector<std::string> b = decision_out->matched_participants();
    linked_names.clear();
    std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(linked_names));
    return linked_names;
  }
  uint64_t linked_generation = ~uint64_t{0};
  std::vector<std::string> linked_names;
  // "12 participants known, perception writer matched, decision reader not matched", for logs.
  std::string link_state() const {
    return std::to_string(participant->remote_participants()) + " participants known, perception writer " +
           (perception_in->matched() > 0 ? "matched" : "not matched") + ", decision reader " +
           (decision_out->matched() > 0 ? "matched" : "not matched");
  }
  Clock::time_point joined_at = Clock::now();
  std::set<std::string> told_linked;  // coordinators kLinkedLine was logged for (the launcher paces batches by it)
  Clock::time_point link_notice_at = Clock::now() + std::chrono::seconds(kLinkNoticeS);

  void heartbeat(bool force) {
    const std::vector<std::string>& now_linked = linked_to();
    if (now_linked != was_linked) force = true;
    if (!force && Clock::now() - last_heartbeat < kHeartbeatPeriod) return;
    was_linked = now_linked;
    Status s;
    s.role = Role::kAgent;
    s.id = id;
    s.episode = core->episode();
    s.round = last_round;
    s.run = current_run;
    s.policy_version = core->policy().version();
    s.rejected = core->rejected().total() + weights_rejected;
    if (!now_linked.empty()) s.text = linked_text(now_linked);
    status_out->write(s);
    last_heartbeat = Clock::now();
  }

  // True when `a` (of run a_run) supersedes `b` (of run b_run): within one run the later
  // (episode, round); between runs, one of a run other than the current one (a new coordinator).
  bool supersedes(uint64_t a_run, uint32_t a_ep, uint32_t a_round, uint64_t b_run, uint32_t b_ep,
                  uint32_t b_round) const {
    if (a_run != b_run) return a_run != current_run;
    return a_ep > b_ep || (a_ep == b_ep && a_round >= b_round);
  }
  // A coordinator run other than the current one has announced an episode: stop waiting.
  bool new_run_announced() const { return pending_start && pending_start->run != current_run; }

  // Moves neighbour exports into the core and `latest`; those of another run wait in `early`
  // (a retired run's are dropped).
  void take_exports(std::vector<Export>& es) {
    for (auto& e : es) {
      if (e.agent_id == id) continue;
      if (e.run != current_run) {
        if (retired.count(e.run) == 0) {
          if (early.size() >= 4 * size_t(cfg.world.num_agents())) early.erase(early.begin());
          early.push_back(std::move(e));
        }
        continue;
      }
      if (!core->accept_export(e, now_s())) continue;  // rejected and counted: never reaches a decision
      auto it = latest.find(e.agent_id);
      if (it == latest.end() || e.episode > it->second.episode ||
          (e.episode == it->second.episode && e.round >= it->second.round))
        latest[e.agent_id] = std::move(e);
    }
  }

  // Drains every input except perceptions; applies controls and weights.
  void pump() {
    std::vector<Control> cs;
    control_in->take(cs);
    for (auto& c : cs) {
      if (retired.count(c.run)) continue;  // a coordinator this agent has left
      // A shutdown counts only once this agent has taken part in a run (see the learner).
      if (c.kind == ControlKind::kShutdown && episode_started) shutdown = true;
      if (c.kind == ControlKind::kEpisodeStart &&
          (!pending_start || supersedes(c.run, c.episode, 0, pending_start->run, pending_start->episode, 0)))
        pending_start = c;
    }
    std::vector<WeightsMsg> ws;
    weights_in->take(ws);
    // Newest first; a bad message is rejected (and counted) and the next older one tried.
    for (auto it = ws.rbegin(); it != ws.rend(); ++it) {
      const WeightsMsg& m = *it;
      if (m.version == core->policy().version()) break;
      try {
        install(policy::from_message(m), "the weights topic");
        heartbeat(true);
        break;
      } catch (const std::exception& e) {
        ++weights_rejected;
        log(std::string("rejected weights version ") + std::to_string(m.version) + ": " + e.what());
      }
    }
    std::vector<Export> es;
    {
      std::lock_guard<std::mutex> lk(inbox_mu);
      es.swap(inbox);
    }
    take_exports(es);
    std::vector<Perception> ps;
    perception_in->take(ps);
    for (auto& p : ps) {
      if (p.agent_id != id || retired.count(p.run)) continue;
      last_perception = Clock::now();
      told_waiting = false;
      if (answer_copy(p)) continue;
      if (!pending || supersedes(p.run, p.episode, p.round, pending->run, pending->episode, pending->round))
        pending = std::move(p);
    }
  }

  // Starts the episode a control message announced, if newer than the current one or of a new run.
  void apply_episode_start() {
    if (!pending_start) return;
    const Control s = *pending_start;
    pending_start.reset();
    if (s.epsilon > 0) learner_expected = true;
    if (s.run != current_run) {
      // A coordinator run this agent has not been in: start afresh, whatever the episode number.
      char line[160];
      std::snprintf(line, sizeof line, "coordinator run %016llx: episode %u%s", static_cast<unsigned long long>(s.run),
                    s.episode, current_run != 0 ? " (the earlier run is over: starting afresh)" : "");
      log(line);
      if (current_run != 0) retired.insert(current_run);
      current_run = s.run;
      latest.clear();
      stop_resending();
      core->drop_held();
      core->start_episode(s.episode, s.seed, s.epsilon);
      episode_started = true;
      if (pending && retired.count(pending->run)) pending.reset();
      // What this run's neighbours sent before its start reached this agent.
      std::vector<Export> mine;
      for (auto& e : early)
        if (e.run == current_run) mine.push_back(std::move(e));
      early.erase(std::remove_if(early.begin(), early.end(),
                                 [this](const Export& e) { return e.run == current_run || retired.count(e.run) > 0; }),
                  early.end());
      take_exports(mine);
    } else if (!episode_started || s.episode != core->episode()) {
      stop_resending();
      core->start_episode(s.episode, s.seed, s.epsilon);
      episode_started = true;  // `latest` stays: exports carry their episode and round
    }
  }

  // This round's exports of the perceived neighbours that have arrived.
  std::vector<Export> round_exports(const Perception& p, uint32_t& missing) const {
    std::vector<Export> out;
    missing = 0;
    for (const auto& n : p.neighbours) {
      auto it = latest.find(n.id);
      if (it != latest.end() && it->second.run == p.run && it->second.episode == p.episode &&
          (opt.asynchronous || it->second.round == p.round))
        out.push_back(it->second);
      else
        ++missing;
    }
    return out;
  }

  // The neighbours whose export of p's round is not at hand, with what is: "4 (latest 2/17, in scope)".
  std::string describe_missing(const Perception& p) const {
    std::string out;
    for (const auto& n : p.neighbours) {
      auto it = latest.find(n.id);
      if (it != latest.end() && it->second.run == p.run && it->second.episode == p.episode &&
          it->second.round == p.round)
        continue;
      out += (out.empty() ? "" : ", ") + std::to_string(n.id) + " (latest " +
             (it == latest.end() ? std::string("none")
                                 : std::to_string(it->second.episode) + "/" + std::to_string(it->second.round)) +
             (std::binary_search(scope.begin(), scope.end(), n.id) ? ", in scope)" : ", not in scope)");
    }
    return out;
  }

  // Writes this agent's export. A write that fails (dds::Writer::write says when) costs this
  // export (best-effort, re-sent), not the agent.
  uint64_t export_write_failures = 0;
  void write_export(const Export& e) {
    if (export_out->write(e)) return;
    if (export_write_failures++ % 100 == 0)
      log("export of round " + std::to_string(e.episode) + "/" + std::to_string(e.round) + " not written (" +
          std::to_string(export_write_failures) + " so far)");
  }

  void publish_export(Export&& e) {
    write_export(e);
    if (opt.asynchronous) return;  // a free-running agent writes a fresh one every tick anyway
    own_export = std::move(e);
    resend_interval_ms = resend.first_ms();
    resend_at = Clock::now() + std::chrono::milliseconds(resend_interval_ms);
  }
  void stop_resending() {
    own_export.reset();
    resend_at = Clock::time_point::max();
  }
  // Re-sends this round's export when its interval has passed (then waits twice as long).
  void resend_export_if_due() {
    if (!own_export || Clock::now() < resend_at) return;
    write_export(*own_export);
    ++exports_resent;
    resend.resent();
    resend_interval_ms = resend.next_ms(resend_interval_ms);
    resend_at = Clock::now() + std::chrono::milliseconds(resend_interval_ms);
  }

  // Says when a wait of dds::FilterGate gave up (Fast DDS changed a writer's filters in an order
  // other than the one the gate expects: the write went on without it). Once a round at most.
  uint64_t gate_waits_given_up = 0;
  void note_filter_gate() {
    const uint64_t n = dds::FilterGate::expired();
    if (n == gate_waits_given_up) return;
    log(std::to_string(n - gate_waits_given_up) + " wait(s) of the export filter gate gave up after " +
        std::to_string(dds::FilterGate::kWaitMs) + " ms (" + std::to_string(n) + " so far)");
    gate_waits_given_up = n;
  }

  // A synchronous round in progress: from its perception until its decision is written.
  struct ActiveRound {
    Perception p;
    bool policy_phase = false;  // its exports are in (or their deadline passed): waiting for the weights asked for
    Clock::time_point deadline, notice_at, wait_start;
  };
  std::optional<ActiveRound> active;

  void begin_round(Perception p) {
    note_filter_gate();
    Export e;
    try {
      e = core->begin_round(p, now_s());
    } catch (const std::exception& ex) {
      log(std::string("perception rejected: ") + ex.what());
      return;
    }
    taken = RoundKey{p.run, p.episode, p.round};
    // For the agents that may use it: this round's neighbours and the next one's (Perception::
    // audience); more than the type holds, or none given: for everyone.
    if (filters_exports() && p.audience.size() <= dds::kMaxRecipients) e.recipients = p.audience;
    if (p.min_policy_version > 0) learner_expected = true;
    decided.reset();
    scope_exports(p);
    ++rounds_run;
    resend.round_started(p.episode, p.round, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    publish_export(std::move(e));
    last_round = p.round;
    if (opt.asynchronous) {
      uint32_t missing = 0;
      decide(p, round_exports(p, missing));
      return;
    }
    // Wait for the neighbours' exports of this round, and for the weights asked for.
    const double wait_ms = p.min_policy_version > 0 ? 1000 * kDeterministicWaitS : cfg.agent.export_deadline_ms;
    ActiveRound a;
    a.deadline = Clock::now() + std::chrono::microseconds(static_cast<int64_t>(wait_ms * 1000));
    pump();
    {
      std::lock_guard<std::mutex> lk(inbox_mu);
      await_ids.clear();
      for (const auto& n : p.neighbours) {
        auto it = latest.find(n.id);
        if (it == latest.end() || it->second.run != p.run || it->second.episode != p.episode ||
            it->second.round != p.round)
          await_ids.insert(n.id);
      }
      // The exports already in the inbox leave await_ids here and will wake no one: the first
      // look at the round (progress_round, right after) takes them in (else a round whose last
      // missing exports were already in the inbox would sleep to the deadline).
      for (const auto& x : inbox)
        await_ids.erase(x.run == p.run && x.episode == p.episode && x.round == p.round ? x.agent_id : ~0u);
      await_run = p.run;
      await_episode = p.episode;
      await_round = p.round;
      awaiting = !await_ids.empty();
    }
    a.wait_start = Clock::now();
    // A long wait is told while it lasts (once), naming whom it waits for.
    a.notice_at = a.wait_start + std::chrono::milliseconds(static_cast<int64_t>(1000 * kStallNoticeS));
    a.p = std::move(p);
    active = std::move(a);
    pump();
    progress_round();
  }

  // Takes the round in progress as far as its inputs allow: to its decision once this round's
  // exports of its neighbours are in (or their deadline has passed) and the policy version it asks
  // for is installed (or kDeterministicWaitS has passed). Every caller has just pump()ed.
  void progress_round() {
    if (!active) return;
    ActiveRound& a = *active;
    const Perception& p = a.p;
    uint32_t missing = 0;
    if (!a.policy_phase) {
      round_exports(p, missing);
      if (missing > 0 && Clock::now() < a.deadline && !new_run_announced()) {
        if (Clock::now() >= a.notice_at) {
          log("round " + std::to_string(p.episode) + "/" + std::to_string(p.round) + ": still waiting for exports after " +
              std::to_string(kStallNoticeS) + " s: " + describe_missing(p));
          a.notice_at = a.deadline;
        }
        return;
      }
      {
        std::lock_guard<std::mutex> lk(inbox_mu);
        awaiting = false;
      }
      if (seconds_since(a.wait_start) > 1.0 || (missing > 0 && p.min_policy_version > 0))
        log("round " + std::to_string(p.episode) + "/" + std::to_string(p.round) + ": waited " +
            std::to_string(seconds_since(a.wait_start)) + " s for exports, " + std::to_string(missing) + " missing (" +
            describe_missing(p) + ")");
      a.policy_phase = true;
      a.wait_start = Clock::now();
      a.deadline = a.wait_start + std::chrono::milliseconds(static_cast<int64_t>(1000 * kDeterministicWaitS));
      a.notice_at = a.wait_start + std::chrono::milliseconds(static_cast<int64_t>(1000 * kStallNoticeS));
    }
    if (core->policy().version() < p.min_policy_version && Clock::now() < a.deadline && !new_run_announced()) {
      if (Clock::now() >= a.notice_at) {
        a.notice_at = a.deadline;
        log("round " + std::to_string(p.episode) + "/" + std::to_string(p.round) + ": still waiting for policy version " +
            std::to_string(p.min_policy_version) + " after " + std::to_string(kStallNoticeS) + " s (have " +
            std::to_string(core->policy().version()) + ")");
      }
      return;
    }
    const ActiveRound done = std::move(a);
    active.reset();
    if (new_run_announced()) return;  // the coordinator that asked is gone: no decision
    if (core->policy().version() < done.p.min_policy_version)
      log("deciding with policy version " + std::to_string(core->policy().version()) + " < " +
          std::to_string(done.p.min_policy_version) + " asked for");
    decide(done.p, round_exports(done.p, missing));
  }

  void decide(const Perception& p, const std::vector<Export>& exports) {
    if (advancing_on_dds) ++decided_on_dds;
    decided = core->decide(exports);
    decision_out->write(*decided);
    if (!opt.asynchronous) watch_silent_readers(p);
  }

  // After a round: the readers of neighbours in range that are matched and silent
  // (agent/silence_watch.hpp) are made again (by the main thread: endpoint_work()), and the
  // participant too when two neighbours' stay so.
  std::vector<uint32_t> silent_readers;  // to make again
  void watch_silent_readers(const Perception& p) {
    if (!by_topic() || config::rematch_after_s(cfg.dds) <= 0) return;
    uint32_t lost = 0;
    for (const auto& n : p.neighbours) {
      auto it = export_readers.find(n.id);
      if (it == export_readers.end()) continue;
      auto& r = it->second;
      // One to be made again is left alone until it is: the old reader's count would otherwise
      // become the new one's baseline, and its first difference look like hearing.
      if (std::find(silent_readers.begin(), silent_readers.end(), n.id) != silent_readers.end()) continue;
      if (silence.silent(n.id, r->matched() > 0, r->counters().messages.load(), seconds_since(t0))) {
        silent_readers.push_back(n.id);
        main_needed = true;
      }
      if (silence.silenced(n.id) >= kSilentRemakes) ++lost;
    }
    if (lost >= 2 && rejoin_why.empty()) {
      rejoin_why = "the readers of " + std::to_string(lost) + " neighbours stayed silent after being made again";
      main_needed = true;
    }
  }

  // What a round run on a DDS thread leaves to the main thread, which alone makes and deletes
  // endpoints (Fast DDS forbids it in listeners): readers to make again.
  void endpoint_work() {
    main_needed = false;
    for (uint32_t u : silent_readers) {
      auto it = export_readers.find(u);
      if (it == export_readers.end()) continue;
      exports_of_dropped += it->second->counters().messages.load();
      it->second = make_neighbour_reader(u);
      ++endpoints_remade;
      log("made the export reader of agent " + std::to_string(u) + " again: matched, it had heard nothing for " +
          std::to_string(kSilentRounds) + " rounds and " + std::to_string(static_cast<int>(kSilentS)) + " s (" +
          std::to_string(endpoints_remade) + " so far)");
    }
    silent_readers.clear();
  }

  // True when the newest perception's round may start: none is in progress and its episode is
  // the current one.
  bool round_ready() {
    if (active || !pending || !episode_started) return false;
    if (pending->run != current_run) return false;  // a new coordinator's: wait for its episode start
    if (pending->episode != core->episode()) {
      if (pending->episode < core->episode()) pending.reset();  // a past episode
      return false;                                             // a future one: wait for its start
    }
    return true;
  }
  void start_round_if_due() {
    if (!round_ready()) return;
    // A round whose scope changes runs on the main thread, which subscribes before the export goes
    // out, as with agent.round_thread main: deferred, a new neighbour's reader could match too
    // late for the export Γ needs a round later (a full training's policy then differed from
    // in-process's, session 22).
    if (advancing_on_dds && scope_for(*pending)) {
      main_needed = true;
      return;
    }
    Perception p = std::move(*pending);
    pending.reset();
    stop_resending();
    begin_round(std::move(p));
  }

  // Synchronous rounds run on the DDS thread whose message lets them go on (agent.round_thread
  // dds): the perception's, then the last awaited export's. The main thread keeps the timers
  // (deadlines, re-sends, heartbeats) and the endpoints. `state_mu` guards the agent's state: the
  // main thread holds it except while it waits (so also while it asks for an id, and through the
  // last acknowledgements at its end); a DDS thread only tries it (it never waits for the main
  // thread, which may be deleting that thread's reader) and, when it is taken, wakes the main
  // thread instead. Saves the main thread two wake-ups per round (bench/HISTORY.md, session 22).
  // A round waiting for a rejoin is left to the main thread, which rejoins first, and so is one
  // whose perception changes the export scope (start_round_if_due).
  // t_holds_state: this thread holds state_mu (a write it makes can reach one of the agent's own
  // readers on the same thread, by intra-process delivery: it must not try the lock again).
  static thread_local bool t_holds_state;
  std::mutex state_mu;
  bool rounds_on_dds = false;                               // set in setup()
  bool rounds_closed = false;                               // run() has ended
  bool main_needed = false;  // endpoint_work(), a rejoin or a round that changes the scope waits
  Clock::time_point main_wakes_at = Clock::time_point::min();  // when the main thread's wait ends (armed)
  Clock::time_point main_cap_at = Clock::time_point::max();    // the latest it may end
  // The heartbeat's period, and so the main thread's longest sleep: its other timers (endpoint
  // checks, notices) are 1 s or longer; messages, matches and a round's timers wake it sooner.
  static constexpr std::chrono::milliseconds kHeartbeatPeriod{1000};
  bool advancing_on_dds = false;                               // in try_advance()
  uint64_t decided_on_dds = 0, main_wakes = 0;                 // for the exit line

  // The soonest timer of the round in progress and the export re-send.
  Clock::time_point next_timer() const {
    Clock::time_point t = resend_at;
    if (active) t = std::min({t, active->deadline, active->notice_at});
    return t;
  }
  // From a DDS thread, after a message that may let a round start or go on.
  void try_advance() {
    std::unique_lock<std::mutex> lk;
    if (!t_holds_state) lk = std::unique_lock<std::mutex>(state_mu, std::try_to_lock);
    if (!lk.owns_lock()) {  // the main thread (or another DDS thread) is at it: it looks again
      signal.notify();
      return;
    }
    if (stopping || rounds_closed) return;
    t_holds_state = advancing_on_dds = true;
    pump();
    progress_round();
    if (!active) apply_episode_start();
    if (rejoin_why.empty()) start_round_if_due();
    t_holds_state = advancing_on_dds = false;
    // The round's timers moved: so does the main thread's deadline, which does not wake it.
    const Clock::time_point wake_at = std::min(main_cap_at, next_timer());
    bool wake = main_needed || shutdown || !rejoin_why.empty();
    if (!opt.asynchronous && wake_at != main_wakes_at) {
      main_wakes_at = wake_at;
      wake = !signal.arm(wake_at) || wake;  // it cannot fail; if it did, the main thread looks now
    }
    lk.unlock();
    if (wake) signal.notify();
  }

  int run() {
    std::unique_lock<std::mutex> state(state_mu);
    t_holds_state = true;
    // However run() ends (setup or a rejoin can throw), no DDS thread runs a round after it.
    struct Close {
      Impl& self;
      std::unique_lock<std::mutex>& state;
      ~Close() {
        if (!state.owns_lock()) state.lock();
        self.rounds_closed = true;
        t_holds_state = false;
      }
    } close{*this, state};
    setup();
    heartbeat(true);
    auto next_tick = Clock::now();
    while (!stopping && !shutdown) {
      if (opt.asynchronous) {
        main_wakes_at = next_tick;
      } else {
        // No later than the next heartbeat (it is at most a period away: last_heartbeat is past).
        main_cap_at = std::max(Clock::now() + std::chrono::milliseconds(1), last_heartbeat + kHeartbeatPeriod);
        main_wakes_at = std::min(main_cap_at, next_timer());
      }
      if (!signal.arm(main_wakes_at)) throw std::runtime_error("cannot set the main thread's wake-up timer");
      t_holds_state = false;
      state.unlock();
      signal.wait();
      state.lock();
      t_holds_state = true;
      ++main_wakes;
      resend_export_if_due();
      pump();
      progress_round();
      if (main_needed) endpoint_work();
      if (active) {
        heartbeat(false);
        continue;
      }
      apply_episode_start();
      heartbeat(false);
      rematch_endpoints();
      if (!rejoin_why.empty()) {
        rejoin(rejoin_why);
        rejoin_why.clear();
      }
      const std::vector<std::string>& coordinators = linked_to();
      for (const std::string& c : coordinators) {
        if (!told_linked.insert(c).second) continue;
        char line[96];
        std::snprintf(line, sizeof line, " after %.1f s (", seconds_since(joined_at));
        log(std::string(kLinkedLine) + " " + c + line + link_state() + ")");
      }
      if (!coordinators.empty()) subscribe_first_scope();
      if (episode_started && !told_waiting && seconds_since(last_perception) > kStarvedS) {
        log("no perception for 5 s: waiting for the coordinator (" + link_state() + ")");
        told_waiting = true;
      }
      if (coordinators.empty() && seconds_since(link_notice_at) > 0) {
        log("not linked to a coordinator after " + std::to_string(static_cast<int>(seconds_since(joined_at))) + " s (" +
            link_state() + ")");
        link_notice_at = Clock::now() + std::chrono::seconds(kLinkNoticeS);
      }
      if (opt.asynchronous) {
        if (!round_ready() || Clock::now() < next_tick) continue;
        next_tick = Clock::now() + std::chrono::microseconds(static_cast<int64_t>(cfg.agent.async_period_s * 1e6));
      }
      start_round_if_due();
      if (main_needed) endpoint_work();
    }
    heartbeat(true);
    // Let recorders and the coordinator get the last round's messages before the writers go.
    export_out->wait_acked(1.0);
    decision_out->wait_acked(1.0);
    status_out->wait_acked(1.0);
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    char heard[400];
    std::snprintf(heard, sizeof heard,
                  "; exports heard %.2f per round over %llu rounds (scope %s by %s, %llu changes, %llu re-sent); "
                  "%llu decisions re-sent; %llu endpoints made again, the participant %llu times; "
                  "%llu writes failed, %llu slow; %llu rounds decided on a DDS thread, the main thread woke %llu "
                  "times; %d participants known",
                  rounds_run ? double(exports_heard()) / double(rounds_run) : 0.0,
                  static_cast<unsigned long long>(rounds_run), config::to_string(cfg.dds.export_scope).c_str(),
                  by_topic() ? "topic" : "partition", static_cast<unsigned long long>(scope_changes),
                  static_cast<unsigned long long>(exports_resent), static_cast<unsigned long long>(decisions_resent),
                  static_cast<unsigned long long>(endpoints_remade),
                  static_cast<unsigned long long>(participants_remade), static_cast<unsigned long long>(dds::process_writes().failed.load()),
                  static_cast<unsigned long long>(dds::process_writes().slow.load()),
                  static_cast<unsigned long long>(decided_on_dds), static_cast<unsigned long long>(main_wakes),
                  participant->remote_participants());
    log(std::string(shutdown ? "shutdown by the coordinator" : "stopped") + "; peak RSS " +
        std::to_string(ru.ru_maxrss / 1024) + " MB" + heard);
    return 0;
  }
};

thread_local bool AgentNode::Impl::t_holds_state = false;

AgentNode::AgentNode(NodeOptions opt) : impl_(std::make_unique<Impl>(std::move(opt))) {}
AgentNode::~AgentNode() = default;
int AgentNode::run() { return impl_->run(); }
bool AgentNode::may_skip_teardown() const {
  return impl_->shutdown && impl_->participant && !impl_->participant->uses_shared_memory();
}

void AgentNode::remove_data_sharing_files() const {
  if (impl_->participant) impl_->participant->remove_data_sharing_files();
}
void AgentNode::stop() {
  impl_->stopping = true;
  impl_->signal.stop();
}

}  // namespace firl::agent
