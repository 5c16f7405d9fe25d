#include "coordinator/coordinator_app.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include <unistd.h>

#include "agent/splitmix.hpp"
#include "coordinator/coverage.hpp"
#include "coordinator/neighbourhood.hpp"
#include "coordinator/run_files.hpp"
#include "coordinator/swarm_link.hpp"
#include "coordinator/world.hpp"
#include "dds/endpoint.hpp"
#include "dds/rematch.hpp"
#include "agent/resend_schedule.hpp"
#include "policy/policy_weights.hpp"

namespace firl::coordinator {

using Clock = std::chrono::steady_clock;

namespace {
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A run id no other coordinator start draws (non-zero; see Control::run in protocol/messages.hpp).
uint64_t new_run_id() {
  std::random_device rd;
  uint64_t x = (uint64_t(rd()) << 32) ^ rd();
  x ^= static_cast<uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  x ^= uint64_t(::getpid()) << 17;
  x = agent::splitmix64(x);
  return x == 0 ? 1 : x;
}
}  // namespace

struct CoordinatorApp::Impl {
  Options opt;
  const config::Config& cfg;
  std::atomic<bool> stopping{false};
  world::Model model;
  world::CoverageRaster raster;

  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Writer<Control>> control;
  std::unique_ptr<dds::Writer<GraphStep>> graph;
  std::unique_ptr<dds::Writer<Status>> status_out;
  std::unique_ptr<dds::Writer<WeightsMsg>> weights_out;
  dds::Signal signal;
  std::unique_ptr<dds::Reader<Status>> status_in;
  std::unique_ptr<dds::Reader<WeightsMsg>> weights_in;
  std::unique_ptr<SwarmLink> link;
  InProcessSwarmLink* inproc = nullptr;

  // What we know of the others.
  std::map<uint32_t, std::pair<Status, Clock::time_point>> agents;  // by id
  std::map<std::string, uint32_t> assigned;                          // id request token -> id
  bool learner_seen = false;
  bool recorder_ready = false;    // a recorder said kRecorderReady (--wait-recorder)
  std::string recorder_text;      // the last recorder status heard, for the timeout's message
  Status learner;
  // The furthest graph step of this run that the current learner process has announced
  // (kLearnerNext) or finished ("ack"). The learner sends a step's "next" from its DDS thread and
  // the "ack" of an earlier step from its main thread, so the latest status can be behind it.
  std::optional<Status> learner_step;
  uint32_t inproc_version = 0;
  Control current_start;
  bool episode_started = false;

  CsvWriter steps_csv, episodes_csv, trace_csv;
  std::string steps_header, episodes_header, trace_header;
  // This start of the coordinator (see Control::run); a new one when episodes are played again
  // for a restarted learner, so that agents and learner tell the two plays apart.
  uint64_t run_id = new_run_id();
  std::set<uint32_t> finished;  // episodes the run folder holds (from --resume, and played since)
  // The learner process this training is fed to (Status.id). A learner with another instance
  // has been restarted from its checkpoint: while it has taken no step yet its status names the
  // episode it needs, and the episodes from there on are played again (replay_from).
  uint32_t learner_instance = 0;
  std::set<uint32_t> old_learners;  // instances replaced by a newer one: their late statuses are ignored
  std::optional<uint32_t> replay_from;

  explicit Impl(Options o) : opt(std::move(o)), cfg(opt.config), model(cfg.world) {}

  bool inprocess() const { return cfg.coordinator.inproc; }

  // The radio's reach for exports: each agent process is told who is within comm range +
  // margin, and subscribes to just their exports. The margin widens when rounds are fast
  // (config::export_reach(c, round_ms)), by the median period of the last rounds of this episode
  // or, at its start, of the last episode. In-process agents get the audience only: their exports
  // go to it alone in memory (InProcessSwarm::step), the agents an export filter would send them
  // to over DDS, instead of N² deliveries a round.
  agent::ResendSchedule round_pace;
  void scope_exports(std::vector<Perception>& perceptions) {
    if (perceptions.empty()) return;
    const bool radio = inproc == nullptr && cfg.dds.export_scope == config::ExportScope::kRadio;
    if (inproc == nullptr && !radio) return;
    std::vector<Vec2> at(perceptions.size());
    for (size_t i = 0; i < at.size(); ++i) at[i] = perceptions[i].position;
    if (radio) {
      round_pace.round_started(perceptions[0].episode, perceptions[0].round,
                               std::chrono::duration<double, std::milli>(Clock::now().time_since_epoch()).count());
      const double round_ms = round_pace.median_ms();
      auto reach = world::radius_neighbours(at, config::export_reach(cfg, round_ms));
      for (size_t i = 0; i < at.size(); ++i) perceptions[i].nearby = std::move(reach[i]);
      if (!cfg.dds.filter_exports) return;  // no agent names recipients then
    }
    // Each perception's audience: who may sense its agent next round (config::export_audience).
    auto audience = world::radius_neighbours(at, config::export_audience(cfg));
    for (size_t i = 0; i < at.size(); ++i) perceptions[i].audience = std::move(audience[i]);
  }
  bool learned() const { return cfg.agent.policy == config::PolicyKind::kLearned; }
  uint32_t n() const { return model.num_agents(); }

  void log(const std::string& s) const {
    std::fprintf(stderr, "[coordinator] %s\n", s.c_str());
    std::fflush(stderr);
  }

  std::string own_prefix;  // this coordinator's participant (GUID prefix), which linked agents name
  void setup() {
    // No shared memory: a SIGKILLed coordinator must not leave the agents, learner and tools with
    // its shared-memory ports, through which they could no longer reach the one started after it
    // (measured: 13 of 15 restarts heard no agent with it, 0 of 15 without).
    participant = std::make_unique<dds::Participant>(cfg.dds, "firl-coordinator", "coordinator",
                                                     /*shared_memory=*/false);
    own_prefix = participant->guid_prefix();
    log("joined domain " + std::to_string(participant->domain()) + " (" + participant->describe() + ") as " +
        own_prefix);
    control = std::make_unique<dds::Writer<Control>>(*participant);
    graph = std::make_unique<dds::Writer<GraphStep>>(*participant);
    status_out = std::make_unique<dds::Writer<Status>>(*participant);
    status_in = std::make_unique<dds::Reader<Status>>(*participant, &signal);
    if (inprocess()) {
      auto l = std::make_unique<InProcessSwarmLink>(cfg);
      inproc = l.get();
      link = std::move(l);
      if (learned() && opt.policy_file.empty()) weights_in = std::make_unique<dds::Reader<WeightsMsg>>(*participant, &signal);
    } else {
      auto l = std::make_unique<DdsSwarmLink>(*participant, control, n(), cfg.coordinator.decision_deadline_ms,
                                              config::per_agent_topics(cfg.dds), config::rematch_after_s(cfg.dds));
      if (opt.trace) l->listen_exports(*participant);
      link = std::move(l);
    }
    char run_line[64];
    std::snprintf(run_line, sizeof run_line, "run %016llx", static_cast<unsigned long long>(run_id));
    log(run_line);
    if (!opt.out_dir.empty()) {
      std::filesystem::create_directories(opt.out_dir);
      if (opt.resume) resume_run_folder();
      steps_header = "episode,round,coverage,inside,mean_reward,held,policy_version";
      for (size_t z = 0; z < (cfg.world.phenomena.size() >= 2 ? cfg.world.phenomena.size() : 0); ++z)
        steps_header += ",zone" + std::to_string(z) + "_coverage,zone" + std::to_string(z) + "_inside";
      open_csv(steps_csv, opt.out_dir + "/steps.csv", steps_header);
      episodes_header = "episode,steps,coverage_final,coverage_mean,inside_final,inside_mean,reward_mean,held,epsilon,wall_s";
      for (size_t z = 0; z < (cfg.world.phenomena.size() >= 2 ? cfg.world.phenomena.size() : 0); ++z)
        episodes_header += ",zone" + std::to_string(z) + "_coverage_final,zone" + std::to_string(z) + "_inside_final";
      open_csv(episodes_csv, opt.out_dir + "/episodes.csv", episodes_header);
      trace_header = "episode,round,id,x,y,zeta,source,distance,theta_x,theta_y,action,held,reward";
      if (opt.trace) open_csv(trace_csv, opt.out_dir + "/trace.csv", trace_header);
    }
  }

  void open_csv(CsvWriter& w, const std::string& path, const std::string& header) {
    const size_t cut = w.open(path, header);
    if (cut > 0) log(path + ": cut off a torn last line (" + std::to_string(cut) + " bytes)");
  }

  // --resume: the episodes episodes.csv holds are done and are not played again; the rows of an
  // unfinished one (the coordinator was killed in it) leave steps.csv and trace.csv, and it is
  // played again from round 0.
  void resume_run_folder() {
    const std::string dir = opt.out_dir;
    cut_torn_tail(dir + "/episodes.csv");
    finished = finished_episodes(dir + "/episodes.csv");
    size_t dropped = 0;
    for (const char* f : {"/steps.csv", "/trace.csv"}) dropped += keep_episodes(dir + f, finished);
    uint32_t left = 0;
    for (uint32_t k = 0; k < cfg.episode.episodes; ++k) left += finished.count(opt.first_episode + k) ? 0 : 1;
    log("resuming " + dir + ": " + std::to_string(cfg.episode.episodes - left) + " of " +
        std::to_string(cfg.episode.episodes) + " episodes done, " + std::to_string(left) + " to play; " +
        std::to_string(dropped) + " rows of unfinished episodes removed");
  }

  // Discovery-server profile: the status reader, the control writer and the link's endpoints are
  // made again when they should have matched and have not (dds/rematch.hpp).
  dds::Rematch rm_status_in{config::rematch_after_s(cfg.dds)}, rm_control{config::rematch_after_s(cfg.dds)};
  double rematch_checked_s = 0;
  void remake_unmatched() {
    if (config::rematch_after_s(cfg.dds) <= 0 || inprocess()) return;
    const double t = dds::monotonic_s();
    if (t - rematch_checked_s < 1.0) return;  // once a second: it looks at every agent's writer
    rematch_checked_s = t;
    std::string made = link->remake_unmatched(t);
    auto add = [&made](const char* what) { made += std::string(made.empty() ? "" : ", ") + what; };
    if (rm_status_in.due(status_in->matched() > 0, t)) {
      status_in = std::make_unique<dds::Reader<Status>>(*participant, &signal);
      add("the status reader");
    }
    if (rm_control.due(control->matched() > 0, t)) {
      control = std::make_unique<dds::Writer<Control>>(*participant);
      if (episode_started) control->write(current_start);
      add("the control writer");
    }
    if (!made.empty()) log("made again, as they had not matched: " + made);
  }

  // Reads statuses: agents alive, id requests, learner progress.
  void poll_status() {
    remake_unmatched();
    std::vector<Status> in;
    status_in->take(in);
    for (auto& s : in) {
      if (s.role == Role::kLearner) {
        if (old_learners.count(s.id)) continue;
        if (learner_instance != 0 && s.id != learner_instance) {
          old_learners.insert(learner_instance);
          learner_restarted(s);
        }
        learner = s;
        learner_seen = true;
        if (s.run == run_id && (s.text == "ack" || s.text == kLearnerNext) && !behind(s, learner_step)) learner_step = s;
      } else if (s.role == Role::kTool) {
        // Ready for this coordinator's run: it has heard this coordinator (not a dead predecessor).
        if (s.text.rfind("recorder ", 0) == 0) {
          recorder_ready = recorder_ready || (s.text == kRecorderReady && s.run == run_id);
          recorder_text = s.text == kRecorderReady && s.run != run_id ? "ready for another coordinator run" : s.text;
        }
      } else if (s.role == Role::kAgent) {
        if (s.text.rfind("id-request ", 0) == 0) {
          assign_id(s.text.substr(11));
        } else if (s.id < n()) {
          agents[s.id] = {s, Clock::now()};
        }
      }
    }
  }

  // Whether learner status `s` tells less than `best` of how far the learner is: an earlier step,
  // or the "next" of the step `best` has the "ack" of.
  static bool behind(const Status& s, const std::optional<Status>& best) {
    if (!best) return false;
    if (s.episode != best->episode) return s.episode < best->episode;
    if (s.round != best->round) return s.round < best->round;
    return s.text == kLearnerNext && best->text == "ack";
  }

  void learner_restarted(const Status& s) {
    learner_instance = s.id;
    learner_step.reset();  // the new process counts from its own first step
    if (s.text == "ready") {
      replay_from = s.episode;
      log("a new learner process joined (restarted from its checkpoint?): it needs episode " + std::to_string(s.episode));
    } else {
      log("a new learner process joined that has already taken graph steps of episode " + std::to_string(s.episode) +
          ": training goes on without playing episodes again");
    }
  }

  // Episodes from `from` on are no longer done: their rows leave steps.csv, episodes.csv and
  // trace.csv, and the loop plays them again.
  void forget_episodes_from(uint32_t from) {
    finished.erase(finished.lower_bound(from), finished.end());
    if (opt.out_dir.empty()) return;
    size_t dropped = 0;
    struct File {
      CsvWriter* w;
      const char* name;
      const std::string* header;
    };
    for (const File& f : {File{&steps_csv, "/steps.csv", &steps_header}, File{&episodes_csv, "/episodes.csv", &episodes_header},
                          File{&trace_csv, "/trace.csv", &trace_header}}) {
      if (!f.w->is_open()) continue;
      f.w->close();
      dropped += keep_episodes(opt.out_dir + f.name, finished);
      open_csv(*f.w, opt.out_dir + f.name, *f.header);
    }
    log(std::to_string(dropped) + " rows of episode " + std::to_string(from) + " and later removed from the run folder");
  }

  // Gives an agent that asked (--id auto) the lowest id nobody alive holds.
  void assign_id(const std::string& token) {
    uint32_t id = 0;
    auto it = assigned.find(token);
    if (it != assigned.end()) {
      id = it->second;
    } else {
      std::set<uint32_t> taken;
      for (const auto& [i, st] : agents)
        if (seconds_since(st.second) < 3.0) taken.insert(i);
      for (const auto& [t, i] : assigned) taken.insert(i);
      while (taken.count(id)) ++id;
      if (id >= n()) {
        log("id request '" + token + "' refused: all " + std::to_string(n()) + " ids are taken");
        return;
      }
      assigned[token] = id;
      log("assigned id " + std::to_string(id) + " to '" + token + "'");
    }
    Control c;
    c.kind = ControlKind::kAssignId;
    c.run = run_id;
    c.value = id;
    c.text = token;
    c.num_agents = n();
    control->write(c);
    if (episode_started) control->write(current_start);  // keep the episode start the newest for late joiners
  }

  std::string missing_agents() const {
    std::string s;
    uint32_t count = 0;
    for (uint32_t i = 0; i < n(); ++i)
      if (!agents.count(i)) {
        if (count < 20) s += (s.empty() ? "" : ", ") + std::to_string(i);
        ++count;
      }
    if (count > 20) s += ", ...";
    return std::to_string(count) + " of " + std::to_string(n()) + " missing: " + s;
  }

  // Agents whose last status does not say they are linked to this coordinator (protocol
  // links_to), as "3, 7".
  std::string unlinked_agents() const {
    std::string s;
    for (const auto& [i, st] : agents)
      if (!links_to(st.first.text, own_prefix)) s += (s.empty() ? "" : ", ") + std::to_string(i);
    return s;
  }

  // For the timeout's message: agents whose heartbeat says a bare kLinked, as agents built before
  // they named their coordinators did (protocol linked_text), are linked to some coordinator but
  // cannot say it is this one.
  std::string bare_link_hint() const {
    std::string ids;
    for (const auto& [i, st] : agents)
      if (st.first.text == kLinked) ids += (ids.empty() ? "" : ", ") + std::to_string(i);
    return ids.empty() ? std::string()
                       : " (agents " + ids + " say only \"linked\", as agents older than this coordinator do; it " +
                             "counts an agent whose heartbeat names it, " + own_prefix + ")";
  }

  // One line on how far discovery has come, for a swarm that takes a while to find itself.
  std::string discovery_progress(double elapsed_s) const {
    size_t linked = 0;
    for (const auto& [i, st] : agents) linked += links_to(st.first.text, own_prefix);
    char head[48];
    std::snprintf(head, sizeof head, "after %.0f s: ", elapsed_s);
    return head + std::to_string(agents.size()) + " of " + std::to_string(n()) + " agents report status, " +
           std::to_string(linked) + " of them linked to this coordinator (" +
           (participant ? std::to_string(participant->remote_participants()) : std::string("no")) +
           " participants known)";
  }

  void wait_for_agents() {
    if (inprocess()) {
      if (opt.wait_recorder) log("--wait-recorder: ignored with in-process agents (their traffic is not on DDS)");
      return;
    }
    const auto t0 = Clock::now();
    Clock::time_point last_wait_status{};
    // Progress every 10 s, or twice within a shorter timeout.
    const double progress_every_s = std::min(10.0, cfg.coordinator.discovery_timeout_s / 2.0);
    auto last_progress = t0;
    log("waiting for " + std::to_string(n()) + " agents" + (opt.wait_recorder ? " and a recorder" : ""));
    while (!stopping) {
      poll_status();
      if (seconds_since(last_progress) >= progress_every_s) {
        log(discovery_progress(seconds_since(t0)));
        last_progress = Clock::now();
      }
      // Present, and listening on both sides: round 0's perceptions must not go out before every
      // agent has matched this coordinator's endpoints (its view of the match can come first).
      const bool swarm_ready = agents.size() >= n() && unlinked_agents().empty() && link->ready();
      if (swarm_ready && (!opt.wait_recorder || recorder_ready)) break;
      // The recorder must hear this coordinator's Status (see recorder.cpp) before it says ready.
      if (opt.wait_recorder && seconds_since(last_wait_status) > 0.5) {
        publish_status(0, 0, "waiting");
        last_wait_status = Clock::now();
      }
      if (seconds_since(t0) > cfg.coordinator.discovery_timeout_s)
        throw std::runtime_error(
            std::string(swarm_ready ? "the recorder was not ready" : "agents did not appear") + " within " +
            std::to_string(cfg.coordinator.discovery_timeout_s) +
            " s (coordinator.discovery_timeout_s): " +
            (agents.size() < n()            ? missing_agents()
             : !unlinked_agents().empty() ? "all report status, but agents " + unlinked_agents() +
                                                " have not matched this coordinator's endpoints" + bare_link_hint()
             : !link->ready()              ? "all report status, but " + link->describe_unready()
             : recorder_text.empty()       ? "all are linked, but no recorder reports (--wait-recorder)"
                                           : "all are linked, but the recorder says '" + recorder_text + "'") +
            security_hint());
      signal.wait_for(std::chrono::milliseconds(100));
    }
    if (!stopping)
      log("all " + std::to_string(n()) + " agents present" + (opt.wait_recorder ? ", and the recorder ready," : "") +
          " after " + std::to_string(seconds_since(t0)) + " s");
  }

  // Appended to every error about a peer that did not answer over DDS.
  std::string security_hint() const {
    return cfg.dds.security.enabled ? " (with DDS-Security, Fast DDS 2.9 sometimes leaves a pair of participants "
                                      "unmatched; see docs/deploy.md, 'Known limits')"
                                    : std::string();
  }

  void wait_for_learner() {
    if (!opt.train || !opt.expect_learner || !learned()) return;
    const auto t0 = Clock::now();
    log("waiting for the learner's first weights");
    while (!stopping) {
      poll_status();
      if (learner_seen && learner.policy_version >= 1) {
        learner_instance = learner.id;
        break;
      }
      if (seconds_since(t0) > cfg.coordinator.learner_timeout_s)
        throw std::runtime_error("the learner did not publish weights within " +
                                 std::to_string(cfg.coordinator.learner_timeout_s) + " s (is firl-learner running on domain " +
                                 std::to_string(participant->domain()) + "?)" + security_hint());
      signal.wait_for(std::chrono::milliseconds(100));
    }
  }

  // Eval: the agents get the policy file's weights (over DDS, or directly in-process).
  void distribute_policy_file() {
    if (opt.policy_file.empty()) return;
    policy::Weights w = policy::load_safetensors(opt.policy_file);
    if (w.version == 0) w.version = 1;
    if (w.spec.feature_set != config::to_string(cfg.feature_set()))
      throw std::runtime_error(opt.policy_file + ": policy uses feature set '" + w.spec.feature_set +
                               "' but the config's method '" + config::to_string(cfg.method) + "' needs '" +
                               config::to_string(cfg.feature_set()) + "'");
    if (inprocess()) {
      inproc->set_network(std::make_shared<const policy::EigenQNet>(w));
      inproc_version = w.version;
      return;
    }
    // With DDS-Security only the learner may publish weights: the agents load the file themselves
    // (firl launch gives it to them) and the coordinator checks that they run its version.
    if (cfg.dds.security.enabled) {
      log("DDS-Security: the agents load " + opt.policy_file + " themselves (only the learner may publish weights)");
    } else {
      weights_out = std::make_unique<dds::Writer<WeightsMsg>>(*participant);
      weights_out->write(policy::to_message(w));
    }
    const auto t0 = Clock::now();
    while (!stopping) {
      poll_status();
      uint32_t ready = 0;
      for (const auto& [id, st] : agents)
        if (st.first.policy_version >= w.version) ++ready;
      if (ready >= n()) break;
      if (seconds_since(t0) > cfg.coordinator.discovery_timeout_s)
        throw std::runtime_error("only " + std::to_string(ready) + " of " + std::to_string(n()) +
                                 " agents loaded policy version " + std::to_string(w.version) + " in time" +
                                 (cfg.dds.security.enabled ? " (with DDS-Security, start them with --policy " +
                                                                 opt.policy_file + ")"
                                                           : std::string()));
      signal.wait_for(std::chrono::milliseconds(100));
    }
    log("all agents run policy version " + std::to_string(w.version));
  }

  // In-process training: take the newest weights from the learner; in deterministic mode wait
  // until version >= `min_version`.
  void refresh_inproc_weights(uint32_t min_version) {
    if (!inproc || !weights_in) return;
    const auto t0 = Clock::now();
    while (true) {
      std::vector<WeightsMsg> ws;
      weights_in->take(ws);
      for (const auto& m : ws) {
        if (m.version <= inproc_version) continue;
        try {
          inproc->set_network(std::make_shared<const policy::EigenQNet>(policy::from_message(m)));
          inproc_version = m.version;
        } catch (const std::exception& e) {
          log(std::string("rejected weights: ") + e.what());
        }
      }
      if (inproc_version >= min_version || stopping) return;
      if (seconds_since(t0) > cfg.coordinator.learner_timeout_s)
        throw std::runtime_error("weights version " + std::to_string(min_version) + " did not arrive in time");
      signal.wait_for(std::chrono::milliseconds(50));
    }
  }

  // Free-running training: acting and training overlap, but the learner may not fall more than
  // coordinator.max_learner_lag rounds behind (graph steps would be lost from the DDS queue).
  void bound_learner_lag(uint32_t episode, uint32_t round) {
    const uint64_t rounds = cfg.episode.rounds;
    const uint64_t sent = uint64_t(episode) * rounds + round;
    const auto t0 = Clock::now();
    while (!stopping && !replay_from) {
      poll_status();
      // Acknowledgements of graph steps of this run only (a restarted coordinator replays numbers).
      const uint64_t acked = learner_seen && learner.text == "ack" && learner.run == run_id
                                 ? uint64_t(learner.episode) * rounds + learner.round
                                 : 0;
      if (acked + cfg.coordinator.max_learner_lag >= sent) return;
      if (seconds_since(t0) > cfg.coordinator.learner_timeout_s)
        throw std::runtime_error("the learner fell behind by more than " + std::to_string(cfg.coordinator.max_learner_lag) +
                                 " rounds and did not catch up within " + std::to_string(cfg.coordinator.learner_timeout_s) + " s" +
                                 security_hint());
      signal.wait_for(std::chrono::milliseconds(20));
    }
  }

  // Deterministic training: wait until the learner has taken (episode, round) and said which
  // weights version training on it leaves (kLearnerNext, sent before the update, or the "ack"
  // after it); returns that version. The update overlaps the next round. With `done`, wait for
  // the "ack": the learner has finished with the step (at an episode end: its row and checkpoint
  // are written, so that a learner restarted after it resumes past this episode).
  uint32_t wait_learner_next(uint32_t episode, uint32_t round, bool done = false) {
    const auto t0 = Clock::now();
    while (!stopping && !replay_from) {
      poll_status();
      const std::optional<Status>& l = learner_step;
      if (l && l->run == run_id && (l->text == "ack" || !done) &&
          (l->episode > episode || (l->episode == episode && l->round >= round)))
        return l->policy_version;
      if (seconds_since(t0) > cfg.coordinator.learner_timeout_s)
        throw std::runtime_error("the learner did not acknowledge graph step (episode " + std::to_string(episode) +
                                 ", round " + std::to_string(round) + ") within " +
                                 std::to_string(cfg.coordinator.learner_timeout_s) + " s" + security_hint());
      signal.wait_for(std::chrono::milliseconds(20));
    }
    return learner.policy_version;  // stopping: not used
  }

  float epsilon_for(uint32_t episode) const {
    if (!opt.train) return static_cast<float>(cfg.agent.epsilon);
    const auto& l = cfg.learner;
    return static_cast<float>(l.eps_min + (l.eps_max - l.eps_min) * std::exp(-l.eps_decay * episode));
  }

  void publish_status(uint32_t episode, uint32_t round, const std::string& text) {
    Status s;
    s.role = Role::kCoordinator;
    s.run = run_id;
    s.episode = episode;
    s.round = round;
    s.text = text;
    status_out->write(s);
  }

  int run() {
    setup();
    wait_for_agents();
    wait_for_learner();
    distribute_policy_file();
    const bool deterministic = opt.train && opt.expect_learner && cfg.learner.deterministic && learned();
    const uint32_t episodes = cfg.episode.episodes;
    const uint32_t rounds = cfg.episode.rounds;
    const auto run_t0 = Clock::now();
    uint32_t min_version = learner_seen ? learner.policy_version : 0;
    const size_t zones = cfg.world.phenomena.size() >= 2 ? cfg.world.phenomena.size() : 0;
    uint64_t total_held = 0;

    const bool with_learner = opt.train && opt.expect_learner && learned();
    for (uint32_t k = 0; k < episodes && !stopping; ++k) {
      const uint32_t ep = opt.first_episode + k;
      if (finished.count(ep)) continue;  // --resume: already in the run folder
      // The learner has finished with the last step (its row and checkpoint are written) before
      // the shutdown. Between episodes its save overlaps the next episode's start: a learner that
      // dies before its checkpoint asks for this episode, and it is played again (with the ones
      // after it).
      const bool sync_end = with_learner && k + 1 == episodes;
      const auto ep_t0 = Clock::now();
      world::State state = world::reset(model, cfg.seed, ep);
      const float eps = epsilon_for(ep);
      Control start;
      start.kind = ControlKind::kEpisodeStart;
      start.mode = opt.train ? RunMode::kTrain : RunMode::kEval;
      start.episode = ep;
      start.run = run_id;
      start.num_agents = n();
      start.seed = cfg.seed;
      start.epsilon = eps;
      current_start = start;
      episode_started = true;
      link->start_episode(start);
      if (inproc) control->write(start);  // the learner and tools follow episodes too
      publish_status(ep, 0, "episode");

      world::Neighbours nbrs = world::neighbours(model, state);
      double cov_sum = 0, inside_sum = 0, reward_sum = 0;
      world::Metrics last{};
      uint32_t steps = 0, held_ep = 0;
      // Where the episode's wall time went: the agents' rounds (perceptions out to the last
      // decision in), those of them that asked for a newer weights version (deterministic: they
      // include the learner's updates up to the push, and the push), and the waits for the
      // learner's answer to a graph step; the rest is the world and the outputs.
      double swarm_s = 0, push_s = 0, learner_s = 0;
      uint32_t ordinary = 0, pushed = 0, version_before = min_version;
      const uint64_t resent_before = link->perceptions_resent();
      uint32_t r = 0;
      for (; r < rounds && !stopping && !replay_from; ++r) {
        // Perceive
        std::vector<Perception> perceptions(n());
        for (uint32_t i = 0; i < n(); ++i) {
          perceptions[i] = world::perceive(model, state, nbrs, i);
          perceptions[i].episode = ep;
          perceptions[i].round = r;
          perceptions[i].run = run_id;
          perceptions[i].min_policy_version = deterministic ? min_version : 0;
        }
        scope_exports(perceptions);
        refresh_inproc_weights(deterministic ? min_version : 0);
        // Decide
        const auto round_t0 = Clock::now();
        std::vector<std::optional<Decision>> decisions = link->round(perceptions);
        const bool new_weights = deterministic && min_version != version_before;
        (new_weights ? push_s : swarm_s) += seconds_since(round_t0);
        ++(new_weights ? pushed : ordinary);
        version_before = min_version;
        std::vector<uint16_t> actions(n(), 0);
        std::vector<bool> held(n(), false);
        std::vector<float> features;
        std::vector<uint32_t> versions(n(), 0);
        features.reserve(n() * 3);
        for (uint32_t i = 0; i < n(); ++i) {
          const auto& d = decisions[i];
          const bool ok = d && d->action < model.num_actions() && d->features.size() == 3;
          if (ok) {
            actions[i] = d->action;
            versions[i] = d->policy_version;
            features.insert(features.end(), d->features.begin(), d->features.end());
          } else {
            held[i] = true;
            features.insert(features.end(), 3, 0.0f);
          }
        }
        std::vector<std::optional<Export>> exports;
        if (trace_csv.is_open()) exports = link->exports(ep, r);
        // Step and measure
        world::StepResult res = world::step(model, state, actions, &held);
        if (trace_csv.is_open()) {
          auto& o = trace_csv.row();
          o.precision(10);
          for (uint32_t i = 0; i < n(); ++i) {
            const Perception& p = perceptions[i];
            o << ep << ',' << r << ',' << i << ',' << p.position.x << ',' << p.position.y << ',' << p.zeta << ',';
            if (i < exports.size() && exports[i])
              o << exports[i]->source << ',' << exports[i]->distance << ',' << exports[i]->theta.x << ','
                << exports[i]->theta.y;
            else
              o << ",,,";
            o << ',' << actions[i] << ',' << held[i] << ',' << (i < res.rewards.size() ? res.rewards[i] : 0.0) << '\n';
          }
          trace_csv.commit();
        }
        held_ep += res.held;
        if (res.non_finite) {
          log("episode " + std::to_string(ep) + " round " + std::to_string(r) +
              ": non-finite state, ending the episode early");
          break;
        }
        last = world::metrics(model, state, res, raster);
        GraphStep gs = world::make_graph_step(model, state, res, last, nbrs, std::move(features), std::move(actions));
        gs.episode = ep;
        gs.round = r;
        gs.run = run_id;
        gs.last = (r + 1 == rounds);
        gs.epsilon = eps;
        gs.policy_versions = versions;
        if (opt.train && learned()) graph->write(gs);
        ++steps;
        cov_sum += last.coverage;
        inside_sum += last.inside;
        reward_sum += last.mean_reward;
        if (steps_csv.is_open()) {
          auto& o = steps_csv.row();
          o << ep << ',' << r << ',' << last.coverage << ',' << last.inside << ',' << last.mean_reward << ','
            << res.held << ',' << versions[0];
          for (size_t z = 0; z < zones; ++z)
            o << ',' << (z < last.zones.size() ? last.zones[z].coverage : 0.0) << ','
              << (z < last.zones.size() ? last.zones[z].inside : 0u);
          o << '\n';
          steps_csv.commit();  // readable while the run goes on
        }
        const auto learner_t0 = Clock::now();
        if (deterministic || (sync_end && gs.last)) {
          min_version = wait_learner_next(ep, r, /*done=*/sync_end && gs.last);
        } else if (with_learner) {
          bound_learner_lag(ep, r);
        } else {
          poll_status();
        }
        learner_s += seconds_since(learner_t0);
        nbrs = std::move(res.neighbours);
        if (r % 50 == 0) publish_status(ep, r, "round");
      }
      if (replay_from && !stopping) {
        const uint32_t from = std::min(std::max(*replay_from, opt.first_episode), ep);
        replay_from.reset();
        if (from < ep)
          log("episodes " + std::to_string(from) + " to " + std::to_string(ep - 1) + " are played again as well");
        run_id = new_run_id();
        learner_step.reset();  // steps of the run before say nothing of the new one's
        char line[160];
        std::snprintf(line, sizeof line, "episode %u stopped at round %u: playing again from episode %u (run %016llx)", ep,
                      r, from, static_cast<unsigned long long>(run_id));
        log(line);
        forget_episodes_from(from);
        min_version = learner.policy_version;
        k = from - opt.first_episode - 1;  // unsigned: the loop's ++k makes it `from - first_episode`
        continue;
      }
      total_held += held_ep;
      finished.insert(ep);
      Control end = start;
      end.kind = ControlKind::kEpisodeEnd;
      control->write(end);
      const double wall = seconds_since(ep_t0);
      if (episodes_csv.is_open() && steps > 0) {
        auto& o = episodes_csv.row();
        o << ep << ',' << steps << ',' << last.coverage << ',' << cov_sum / steps << ',' << last.inside << ','
          << inside_sum / steps << ',' << reward_sum / steps << ',' << held_ep << ',' << eps << ',' << wall;
        for (size_t z = 0; z < zones; ++z)
          o << ',' << (z < last.zones.size() ? last.zones[z].coverage : 0.0) << ','
            << (z < last.zones.size() ? last.zones[z].inside : 0u);
        o << '\n';
        episodes_csv.commit();
      }
      if (steps > 0) {
        char line[360];
        std::snprintf(line, sizeof line,
                      "episode %u: %u rounds in %.2f s; a round: agents %.2f ms, waiting for the learner %.2f ms, "
                      "world %.2f ms; %u rounds waited for new weights, %.1f ms each; %llu perceptions re-sent",
                      ep, steps, wall, ordinary ? 1e3 * swarm_s / ordinary : 0.0, 1e3 * learner_s / steps,
                      1e3 * std::max(0.0, wall - swarm_s - push_s - learner_s) / steps, pushed,
                      pushed ? 1e3 * push_s / pushed : 0.0,
                      static_cast<unsigned long long>(link->perceptions_resent() - resent_before));
        log(line);
      }
      if (!opt.quiet) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "episode %u/%u  coverage %.3f (mean %.3f)  inside %u  reward %.3f  eps %.2f  held %u  %.1f s",
                      k + 1, episodes, last.coverage, steps ? cov_sum / steps : 0.0, last.inside,
                      steps ? reward_sum / steps : 0.0, eps, held_ep, wall);
        std::printf("%s\n", line);
        std::fflush(stdout);
      }
    }
    // Tell everyone the run is over (agents and the learner exit cleanly).
    Control bye;
    bye.kind = ControlKind::kShutdown;
    bye.run = run_id;
    bye.num_agents = n();
    control->write(bye);
    control->wait_acked(2.0);
    log("done: " + std::to_string(seconds_since(run_t0)) + " s, " + std::to_string(total_held) +
        " missing decisions (held position); " + std::to_string(dds::process_writes().failed.load()) +
        " DDS writes failed, " + std::to_string(dds::process_writes().slow.load()) + " slow");
    return stopping ? 130 : 0;
  }
};

CoordinatorApp::CoordinatorApp(Options opt) : impl_(std::make_unique<Impl>(std::move(opt))) {}
CoordinatorApp::~CoordinatorApp() = default;
int CoordinatorApp::run() { return impl_->run(); }
void CoordinatorApp::stop() {
  impl_->stopping = true;
  impl_->signal.stop();
}

}  // namespace firl::coordinator
