#include "learner/learner_node.hpp"

#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>

#include "dds/endpoint.hpp"
#include "learner/blas.hpp"
#include "learner/dqn.hpp"
#include "learner/replay_buffer.hpp"
#include "policy/policy_weights.hpp"

namespace firl::learner {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

struct LearnerNode::Impl {
  LearnerOptions opt;
  const config::Config& cfg;
  std::atomic<bool> stopping{false};
  bool shutdown = false;
  std::unique_ptr<DqnTrainer> trainer;
  std::unique_ptr<dds::Participant> participant;
  dds::Signal signal;
  std::unique_ptr<dds::Reader<GraphStep>> steps_in;
  std::unique_ptr<dds::Reader<Control>> control_in;
  std::unique_ptr<dds::Writer<WeightsMsg>> weights_out;
  std::unique_ptr<dds::Writer<Status>> status_out;

  // This episode's running sums for train_episodes.csv.
  struct EpisodeSums {
    uint64_t run = 0;  // the coordinator run playing it
    uint32_t episode = 0;
    uint32_t steps = 0;
    double coverage = 0, reward = 0, inside = 0, loss = 0;
    uint32_t losses = 0;
    double update_s = 0;  // wall time in the updates, summed
    uint32_t early = 0;   // steps whose "next" went on their arrival (see Pending)
    uint32_t turns = 0;   // how many times the main thread took up announced steps after a pause
    float epsilon = 0;
    bool closed = false;  // its last round came (and its row was written)
  } ep;
  std::atomic<uint32_t> rejected{0};
  uint32_t skipped = 0;  // steps from the middle of an episode, before this learner's first one
  std::atomic<double> last_loss{0.0};
  uint32_t last_episode = 0, last_round = 0;
  uint64_t last_run = 0;
  bool any_step = false;
  bool run_started = false;  // an episode start of the current run was seen
  Clock::time_point t0 = Clock::now();
  double wall_offset = 0.0;  // wall time of earlier runs (resume)
  Clock::time_point last_heartbeat{};
  // This process among the learners of a run (Status.id): the coordinator sees a restarted
  // learner by a new instance, and replays from the episode the new one asks for.
  const uint32_t instance = new_instance_id();

  // Graph steps in arrival order, taken one by one by the main thread. Deterministic training
  // sends a step's "next" (kLearnerNext) as soon as it arrives, on the DDS thread, while the main
  // thread may still be training on the steps before it: the coordinator's next round then
  // overlaps every update still to do, not only the one of the step before. (Sent by the main
  // thread on taking the step, the "next" waited for the update before it, so an update longer
  // than a round held the swarm; see kMaxAhead for why the slack helps.) The version it names is
  // projected from the last step the main thread took: once the buffer holds a batch, every step
  // brings updates_per_round updates, so the pushes due among them, and an episode end's, are
  // known ahead. Until the buffer holds a batch, and after anything unexpected, the main thread
  // sends the "next" on taking the step, as before.
  struct Pending {
    GraphStep step;
    bool well_formed = true;            // passed check_graph_step on arrival: may be announced
    std::optional<uint32_t> announced;  // the version its "next" named, if sent on arrival
    bool starts_turn = false;           // the first announced step the main thread took in a row
  };
  struct Ahead {  // the last step announced or taken, and the counters after it
    bool valid = false;  // the steps that follow it may be announced on arrival
    uint64_t run = 0;
    uint32_t episode = 0, round = 0;
    bool last = false;
    uint32_t version = 0;
    uint64_t updates = 0;
  };
  static constexpr size_t kMaxPending = 100000;  // as dds::Reader's queue: the oldest goes first
  // At most this many steps are announced and not yet taken, so the coordinator runs at most this
  // many rounds ahead of the training (a push due holds it sooner: weights_every is 50 by
  // default). A learner that stops trains on the steps it announced before it exits. Within that
  // bound the agents run ahead and the learner catches up while they wait for a push: in turns,
  // the two compete less for the 2 cores than side by side (a bound of 4 lost the gain).
  static constexpr size_t kMaxAhead = 64;
  std::mutex inbox_mu;
  std::deque<Pending> inbox;  // guarded by inbox_mu
  Ahead ahead;                // guarded by inbox_mu
  uint64_t inbox_lost = 0;    // guarded by inbox_mu
  bool closing = false;       // guarded by inbox_mu: the last steps are being taken; announce no more
  bool in_turn = false;       // main thread: the last step taken was announced, and taken in a row
  uint32_t step_actions = 0;  // the trainer's action count, for check_graph_step on the DDS thread
  // Whether the rounds and the training take turns (rounds_wait): not with the agents in-process,
  // where a round costs the coordinator's own core and the update overlaps it.
  const bool take_turns = cfg.learner.deterministic && cfg.learner.take_turns && !cfg.coordinator.inproc;

  // The reader first: its DDS thread calls on_step, which uses the members declared after it.
  ~Impl() { steps_in.reset(); }

  explicit Impl(LearnerOptions o) : opt(std::move(o)), cfg(opt.config) {}

  void log(const std::string& s) const {
    std::fprintf(stderr, "[learner] %s\n", s.c_str());
    std::fflush(stderr);
  }
  std::string ckpt_path() const { return opt.out_dir + "/checkpoints/latest.ckpt"; }
  std::string csv_path() const { return opt.out_dir + "/train_episodes.csv"; }

  void publish_weights() {
    trainer->set_version(trainer->version() + 1);
    weights_out->write(policy::to_message(trainer->weights(trainer->version())));
  }

  // A Status of this learner at step (run, episode, round); safe on either thread.
  Status make_status(const std::string& text, uint64_t run, uint32_t episode, uint32_t round, uint32_t version,
                     uint64_t updates) const {
    Status s;
    s.role = Role::kLearner;
    s.id = instance;
    s.episode = episode;
    s.round = round;
    s.run = run;
    s.policy_version = version;
    s.updates = updates;
    s.loss = static_cast<float>(last_loss.load());
    s.rejected = rejected.load();
    s.text = text;
    return s;
  }

  // Main thread: a Status at the last step taken.
  void status(const std::string& text, std::optional<uint32_t> version = std::nullopt) {
    status_out->write(make_status(text, last_run, last_episode, last_round, version.value_or(trainer->version()),
                                  trainer->updates()));
    last_heartbeat = Clock::now();
  }

  // The weights version after a step, from the version and the updates before it: one more for
  // every push due among the step's updates (every weights_every, when the buffer holds a batch)
  // and one for an episode end.
  uint32_t version_after(uint32_t version, uint64_t updates, bool ready, bool last) const {
    if (ready)
      for (uint32_t k = 1; k <= cfg.learner.updates_per_round; ++k)
        if ((updates + k) % cfg.learner.weights_every == 0) ++version;
    return last ? version + 1 : version;
  }

  // DDS thread: queue the step, and announce it (and any queued after it) when the projection allows.
  void on_step(GraphStep&& s) {
    // A step the trainer will reject is not announced: the main thread takes it (and rejects it).
    bool well_formed = true;
    try {
      check_graph_step(s, step_actions);
    } catch (const std::exception&) {
      well_formed = false;
    }
    std::lock_guard<std::mutex> lk(inbox_mu);
    if (inbox.size() >= kMaxPending) {
      inbox.pop_front();
      ++inbox_lost;
      ahead.valid = false;  // the trainer will not see that step: the projection is off
    }
    inbox.push_back(Pending{std::move(s), well_formed, std::nullopt});
    announce_ahead();
  }

  // With inbox_mu held: sends the "next" of each queued step not yet announced that follows the
  // projection, in order, and moves the projection on. Stops at the first that does not follow.
  void announce_ahead() {
    if (!cfg.learner.deterministic || closing) return;
    const auto& l = cfg.learner;
    size_t ahead_of_training = 0;
    for (Pending& p : inbox) {
      if (p.announced) {
        ++ahead_of_training;
        continue;
      }
      const GraphStep& s = p.step;
      if (!ahead.valid || ahead_of_training >= kMaxAhead) return;
      if (!p.well_formed) {  // to be rejected: the main thread takes it from here
        ahead.valid = false;
        return;
      }
      const bool follows = s.run == ahead.run && (ahead.last ? s.episode == ahead.episode + 1 && s.round == 0
                                                             : s.episode == ahead.episode && s.round == ahead.round + 1);
      if (!follows) {  // a gap, a new coordinator run, a replay: the main thread takes it from here
        ahead.valid = false;
        return;
      }
      const uint32_t v = version_after(ahead.version, ahead.updates, /*ready=*/true, s.last);
      ahead = Ahead{true, s.run, s.episode, s.round, s.last, v, ahead.updates + l.updates_per_round};
      p.announced = v;
      ++ahead_of_training;
      status_out->write(make_status(kLearnerNext, s.run, s.episode, s.round, v, ahead.updates));
    }
  }

  // With inbox_mu held, on the main thread: whether the coordinator's rounds wait for this
  // learner. They do for a step not announced on arrival (its "next" goes when it is taken), for
  // the weights version the last announced step leaves when that is not yet published (a push,
  // or an episode end, among the steps queued), and at the bound of kMaxAhead (where, with
  // weights_every above it, the learner takes one step for each one the rounds go on). Otherwise the
  // swarm is still running ahead on the versions it has, and the learner leaves it the cores:
  // it trains on the queued steps in the hold that follows, with both BLAS threads to itself.
  bool rounds_wait() const {
    const Pending& front = inbox.front();
    if (!take_turns || !front.announced || closing || !ahead.valid) return true;
    if (ahead.version != trainer->version()) return true;
    size_t announced = 0;
    for (const Pending& p : inbox) announced += p.announced ? 1 : 0;
    return announced >= kMaxAhead;
  }

  // Main thread: the oldest queued step, if it is time to take it (rounds_wait).
  std::optional<Pending> next_pending() {
    std::lock_guard<std::mutex> lk(inbox_mu);
    if (inbox_lost > 0) {
      log("graph steps lost: " + std::to_string(inbox_lost) + " (the queue holds " + std::to_string(kMaxPending) + ")");
      inbox_lost = 0;
    }
    if (inbox.empty() || !rounds_wait()) {
      in_turn = false;
      return std::nullopt;
    }
    Pending p = std::move(inbox.front());
    inbox.pop_front();
    p.starts_turn = p.announced && !in_turn;
    in_turn = p.announced.has_value();
    announce_ahead();  // one more may go now (kMaxAhead)
    return p;
  }

  void setup() {
    fs::create_directories(opt.out_dir + "/checkpoints");
    trainer = std::make_unique<DqnTrainer>(cfg);
    if (!opt.init_policy.empty()) trainer->set_weights(policy::load_safetensors(opt.init_policy));
    if (opt.resume && fs::exists(ckpt_path())) {
      trainer->load_checkpoint(ckpt_path());
      log("resumed from " + ckpt_path() + ": " + std::to_string(trainer->updates()) + " updates, episode " +
          std::to_string(trainer->episode()) + ", weights version " + std::to_string(trainer->version()));
      // Until its first step the status names the episode this learner needs next (the one after
      // its checkpoint), which a running coordinator then plays again from round 0.
      last_episode = trainer->episode() + 1;
      // The learner before may have pushed versions past the checkpoint's in the episodes it did
      // not save; agents take any version other than theirs, and deterministic rounds wait for a
      // version number, so the numbers go on above all of those.
      trainer->set_version(trainer->version() + versions_per_checkpoint());
    }
    participant = std::make_unique<dds::Participant>(cfg.dds, "firl-learner", "learner");
    log("joined domain " + std::to_string(participant->domain()) + " (" + participant->describe() + ")");
    step_actions = trainer->spec().actions;
    steps_in = std::make_unique<dds::Reader<GraphStep>>(*participant, &signal,
                                                        [this](GraphStep&& s) { on_step(std::move(s)); });
    control_in = std::make_unique<dds::Reader<Control>>(*participant, &signal);
    weights_out = std::make_unique<dds::Writer<WeightsMsg>>(*participant);
    status_out = std::make_unique<dds::Writer<Status>>(*participant);
    if (!fs::exists(csv_path()))
      std::ofstream(csv_path()) << "episode,steps,coverage,reward,inside,epsilon,loss,updates,wall_s\n";
    publish_weights();  // the initial policy: agents start with it
    log("method " + config::to_string(cfg.method) + ", " + trainer->spec().describe() + ", buffer " +
        std::to_string(cfg.learner.buffer) + ", batch " + std::to_string(cfg.learner.batch) + ", gamma " +
        std::to_string(cfg.learner.gamma) + ", lr " + std::to_string(cfg.learner.lr) + ", target sync " +
        std::to_string(cfg.learner.target_sync) + ", weights every " + std::to_string(cfg.learner.weights_every) +
        ", threads " + std::to_string(cfg.learner.threads) + " (" + blas_description() + "), seed " +
        std::to_string(cfg.seed) +
        (cfg.learner.deterministic ? (take_turns ? ", deterministic, taking turns with the rounds" : ", deterministic")
                                   : ", free-running"));
    status("ready");
  }

  // Appends one row to train_episodes.csv (written through a temp copy, then renamed).
  void write_episode_row() {
    if (ep.steps == 0) return;
    std::ostringstream row;
    const double wall = wall_offset + std::chrono::duration<double>(Clock::now() - t0).count();
    row << ep.episode << ',' << ep.steps << ',' << ep.coverage / ep.steps << ',' << ep.reward / ep.steps << ','
        << ep.inside / ep.steps << ',' << ep.epsilon << ',' << (ep.losses ? ep.loss / ep.losses : 0.0) << ','
        << trainer->updates() << ',' << wall << '\n';
    const std::string tmp = csv_path() + ".tmp";
    {
      std::ifstream in(csv_path(), std::ios::binary);
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      out << in.rdbuf() << row.str();
      if (!out) throw std::runtime_error("cannot write " + tmp);
    }
    fs::rename(tmp, csv_path());
  }

  void save_outputs(bool checkpoint = true) {
    if (checkpoint) trainer->save_checkpoint(ckpt_path());
    policy::save_safetensors(opt.out_dir + "/policy.safetensors", trainer->weights(trainer->version()));
  }

  // `announced`: the version the step's "next" named on its arrival (see Pending), if it was sent then.
  void handle(const GraphStep& s, std::optional<uint32_t> announced = std::nullopt, bool starts_turn = false) {
    // A learner joins at an episode start. Steps from the middle of an episode (this learner was
    // started, or restarted, while a coordinator ran) are dropped: the coordinator sees this
    // learner's "ready" status, naming the episode it needs, and plays that episode from round 0.
    if (!any_step && s.round != 0) {
      if (skipped++ == 0)
        log("joined in the middle of episode " + std::to_string(s.episode) + " (round " + std::to_string(s.round) +
            "): waiting for an episode start");
      return;
    }
    try {
      trainer->observe(s);
    } catch (const std::exception& e) {
      if (++rejected <= 5) log(std::string("rejected graph step: ") + e.what());
      if (announced) stop_announcing("a step announced on arrival was rejected");
      return;
    }
    // A new episode, or the same number played by another coordinator run (the coordinator was
    // killed and started again): new sums. A partial episode the dead coordinator left gets no
    // train_episodes.csv row; its transitions stay in the replay buffer (they are real ones),
    // and the restarted episode begins at round 0, so the assembler pairs nothing across runs.
    if (!any_step || s.episode != ep.episode || s.run != ep.run) {
      if (any_step && !ep.closed && s.run != ep.run)
        log("coordinator run changed: episode " + std::to_string(ep.episode) + " ended after " +
            std::to_string(ep.steps) + " steps without its last round (no train_episodes.csv row; its " +
            "transitions stay in the buffer)");
      ep = EpisodeSums{};
      ep.run = s.run;
      ep.episode = s.episode;
    }
    any_step = true;
    last_run = s.run;
    last_episode = s.episode;
    last_round = s.round;
    ++ep.steps;
    if (announced) ++ep.early;
    if (starts_turn) ++ep.turns;
    ep.coverage += s.coverage;
    ep.reward += s.mean_reward;
    ep.inside += s.inside;
    ep.epsilon = s.epsilon;
    const uint32_t next_version =
        announced ? *announced : version_after(trainer->version(), trainer->updates(), trainer->ready(), s.last);
    if (cfg.learner.deterministic && !announced) {
      status(kLearnerNext, next_version);
      // From this step on, the steps that follow can be announced on arrival (see Pending).
      std::lock_guard<std::mutex> lk(inbox_mu);
      const bool ready = trainer->ready();
      ahead = Ahead{ready, s.run, s.episode, s.round, s.last, next_version,
                    trainer->updates() + (ready ? cfg.learner.updates_per_round : 0)};
      announce_ahead();
    }
    // Train: one update per round (config) once the buffer holds a batch.
    for (uint32_t k = 0; k < cfg.learner.updates_per_round && trainer->ready(); ++k) {
      const auto u0 = Clock::now();
      UpdateStats u = trainer->update();
      ep.update_s += std::chrono::duration<double>(Clock::now() - u0).count();
      last_loss = u.loss;
      ep.loss += u.loss;
      ++ep.losses;
      if (u.updates % cfg.learner.weights_every == 0) publish_weights();
    }
    if (s.last) {
      ep.closed = true;
      publish_weights();
      write_episode_row();
      if ((s.episode + 1) % cfg.learner.checkpoint_every == 0) save_outputs();
      char line[300];
      std::snprintf(line, sizeof line,
                    "episode %u: coverage %.3f reward %.3f loss %.4f updates %llu (%.2f ms each) version %u%s", s.episode,
                    ep.coverage / ep.steps, ep.reward / ep.steps, ep.losses ? ep.loss / ep.losses : 0.0,
                    static_cast<unsigned long long>(trainer->updates()), ep.losses ? 1e3 * ep.update_s / ep.losses : 0.0,
                    trainer->version(),
                    cfg.learner.deterministic
                        ? (", next sent on arrival for " + std::to_string(ep.early) + " of " + std::to_string(ep.steps) +
                           " steps, trained in " + std::to_string(ep.turns) + " turns")
                              .c_str()
                        : "");
      log(line);
    }
    if (trainer->version() != next_version) {  // a bug: the coordinator asked the agents for another version
      log("error: step " + std::to_string(s.episode) + "/" + std::to_string(s.round) + " left weights version " +
          std::to_string(trainer->version()) + ", announced " + std::to_string(next_version) +
          (announced ? " on its arrival" : ""));
      if (announced) stop_announcing("the projection was wrong");
    }
    status("ack");
  }

  // Back to announcing each step on taking it, until the main thread has taken the next one.
  void stop_announcing(const std::string& why) {
    log("announcing graph steps on arrival stopped: " + why);
    std::lock_guard<std::mutex> lk(inbox_mu);
    ahead.valid = false;
  }

  // At most how many weights versions a learner publishes between two checkpoints.
  uint32_t versions_per_checkpoint() const {
    const auto& l = cfg.learner;
    const uint64_t updates = uint64_t(cfg.episode.rounds) * l.updates_per_round;
    return static_cast<uint32_t>(l.checkpoint_every * (updates / l.weights_every + 1));
  }

  int run() {
    setup();
    std::vector<Control> cs;
    while (!stopping && !shutdown) {
      signal.wait_for(std::chrono::milliseconds(500));
      cs.clear();
      control_in->take(cs);
      for (const auto& c : cs) {
        if (c.kind == ControlKind::kEpisodeStart) run_started = true;
        // A shutdown counts only once this run has begun: a transient-local or stale one left by
        // an earlier coordinator must not end a learner that has just started.
        if (c.kind == ControlKind::kShutdown && (run_started || any_step)) shutdown = true;
      }
      while (auto p = next_pending()) handle(p->step, p->announced, p->starts_turn);
      if (std::chrono::duration<double>(Clock::now() - last_heartbeat).count() > 1.0) status(any_step ? "ack" : "ready");
    }
    // Anything still queued, then the final outputs. A step arriving from here on is not
    // announced: it would not be trained on.
    {
      std::lock_guard<std::mutex> lk(inbox_mu);
      closing = true;
    }
    while (auto p = next_pending()) handle(p->step, p->announced, p->starts_turn);
    // The checkpoint stays at the last episode end when this one is unfinished: `--resume` replays
    // an unfinished episode from round 0, so a checkpoint holding its first rounds' transitions and
    // updates would make the resumed training differ from an uninterrupted one.
    const bool unfinished = any_step && !ep.closed;
    if (unfinished)
      log("episode " + std::to_string(ep.episode) + " unfinished after " + std::to_string(ep.steps) +
          " steps: the checkpoint stays at the end of the episode before (a resume plays it again)");
    save_outputs(!unfinished);
    weights_out->wait_acked(2.0);
    log(std::string(shutdown ? "shutdown by the coordinator" : "stopped") + ": " + std::to_string(trainer->updates()) +
        " updates, policy " + opt.out_dir + "/policy.safetensors");
    return 0;
  }
};

LearnerNode::LearnerNode(LearnerOptions opt) : impl_(std::make_unique<Impl>(std::move(opt))) {}
LearnerNode::~LearnerNode() = default;
int LearnerNode::run() { return impl_->run(); }
void LearnerNode::stop() {
  impl_->stopping = true;
  impl_->signal.stop();
}

}  // namespace firl::learner
