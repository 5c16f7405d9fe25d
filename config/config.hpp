// Configuration of every firl component: one plain struct per component, defaults equal to the
// case study of DESIGN.md. YAML is read into these structs once, at the edge (config/load.cpp),
// and validated there; code below the edge trusts them.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

namespace firl::config {

// One Gaussian phenomenon zeta(p) = amplitude * exp(-|p - c|^2 / (2 sigma^2)).
struct PhenomenonConfig {
  double center_x = 750.0;       // metres, used when center_uniform is empty
  double center_y = 750.0;
  std::vector<double> center_uniform;  // [lo, hi]: centre drawn uniform in [lo, hi]^2 per episode;
                                       // [x_lo, x_hi, y_lo, y_hi]: in [x_lo, x_hi] x [y_lo, y_hi]
  double amplitude = 1.0;        // peak value A
  double sigma = 100.0;          // metres
  double speed = 0.0;            // m/s; > 0 moves in a straight line
  double direction_deg = -1.0;   // heading of motion in degrees; < 0: uniform random per episode
};

struct WorldConfig {
  uint32_t lattice_rows = 5;        // agents placed on a rows x cols lattice
  uint32_t lattice_cols = 5;
  double lattice_spacing = 200.0;   // metres between lattice points
  double lattice_origin_x = 100.0;  // centre of the first lattice cell
  double lattice_origin_y = 100.0;
  double jitter = 12.5;             // uniform jitter on both axes, metres, new each episode
  double comm_range = 300.0;        // 1-hop neighbourhood radius R, metres (self excluded)
  double coverage_range = 75.0;     // omega: diameter of each agent's monitored disc, metres
  double threshold = 0.18;          // tau: an agent is inside when zeta > tau
  double dt = 1.0;                  // seconds per round
  uint32_t headings = 18;           // action headings k * 360/headings degrees
  std::vector<double> speeds = {0.0, 5.0, 10.0};  // m/s; action = heading * speeds.size() + speed
  double coverage_cell = 1.0;       // raster cell for coverage, metres (<= 2 keeps error < 0.5 %)
  double target_distance = 75.0;   // d*: reward's preferred nearest-neighbour distance, metres
  std::vector<PhenomenonConfig> phenomena = {PhenomenonConfig{}};

  uint32_t num_agents() const { return lattice_rows * lattice_cols; }
  uint32_t num_actions() const { return headings * static_cast<uint32_t>(speeds.size()); }
};

struct EpisodeConfig {
  uint32_t rounds = 200;      // rounds per episode (episodes end by time limit only)
  uint32_t episodes = 100;    // training episodes / evaluation runs
};

// Which of the paper's three methods: FIRL (GNN on field features), GNN without field, MLP.
enum class Method { kFirl, kGnn, kMlp };
// Which feature vector f_v an agent builds.
enum class FeatureSet { kFirl, kNoField };
// How an agent chooses its action.
enum class PolicyKind { kFieldFollowing, kLearned, kRandom };
// Which thread runs an agent's synchronous round: the DDS thread that delivers the message letting
// it go on (its perception, then the last awaited export), or the main thread, woken by it.
enum class RoundThread { kDds, kMain };

struct AgentConfig {
  PolicyKind policy = PolicyKind::kLearned;  // learned: waits for weights; falls back to field-following until then
  uint32_t neighbour_timeout_rounds = 3;     // a neighbour silent for more rounds drops out
  double neighbour_timeout_s = 5.0;          // ... or for more seconds (asynchronous mode)
  double export_deadline_ms = 200.0;         // sync mode: wait this long for neighbours' exports
  double async_period_s = 1.0;               // async mode: round period
  RoundThread round_thread = RoundThread::kDds;  // sync mode (agent/agent_node.cpp, try_advance)
  double epsilon = 0.0;                      // exploration when deployed (training gets it by control)
  std::string policy_file;                   // optional safetensors policy to load at start
};

struct NetworkConfig {
  uint32_t hidden = 256;      // SuperGAT / first MLP layer width
  uint32_t hidden2 = 256;     // second layer width (GNN); MLP uses mlp_hidden for both
  uint32_t mlp_hidden = 64;
};

struct LearnerConfig {
  uint32_t buffer = 1000;           // graph transitions kept (GNN methods)
  uint32_t batch = 32;              // graphs per mini-batch
  uint32_t mlp_buffer = 10000;      // per-agent transitions (MLP baseline)
  uint32_t mlp_batch = 512;
  double gamma = 0.99;
  double lr = 1e-4;                 // RMSprop learning rate
  double rms_alpha = 0.99;          // RMSprop smoothing
  double rms_eps = 1e-8;
  double grad_clip = 1.0;           // gradient values clipped to [-clip, clip]
  double huber_delta = 1.0;
  uint32_t target_sync = 200;       // updates between target-network copies
  uint32_t updates_per_round = 1;
  double eps_min = 0.02;
  double eps_max = 0.99;
  double eps_decay = 0.1;           // lambda in eps = min + (max - min) exp(-lambda episode)
  uint32_t weights_every = 50;      // publish weights every K updates (and at episode ends)
  bool deterministic = true;        // rounds wait for a due weight push (the update overlaps the next round)
  // Deterministic, agents on this host: train on the announced steps only once the rounds wait for
  // them (a push or an episode end due), leaving the cores to the agents until then. Off, or with
  // the agents in-process (coordinator.inproc): train as the steps arrive, beside the rounds.
  bool take_turns = true;
  int threads = 1;                  // libtorch intra-op threads
  // OpenBLAS under libtorch, applied by firl-learner (it sets the variables and re-executes
  // itself: OpenBLAS reads them at load time); a variable already in the environment wins.
  // blas_kernels (OPENBLAS_CORETYPE): auto = Haswell on a CPU with AVX2 and no AVX-512, OpenBLAS's
  // own choice otherwise; openblas = its own choice; or a core name (Haswell, SkylakeX, Zen, ...).
  std::string blas_kernels = "auto";
  uint32_t blas_threads = 2;        // OPENBLAS_NUM_THREADS; 0: OpenBLAS's default (one per core)
  // OPENBLAS_THREAD_TIMEOUT: an idle worker spins 2^n cycles before it sleeps (OpenBLAS: n = 28,
  // ~0.1 s, a core the agents need); 0: OpenBLAS's default
  uint32_t blas_thread_timeout = 4;
  uint32_t checkpoint_every = 1;    // episodes between checkpoints
};

enum class Profile { kLocal, kLocalUdp, kLocalShm, kNetwork, kDiscoveryServer };
// Which exports an agent subscribes to. radio: only those of the agents the coordinator's radio
// puts within comm_range + export_margin (each agent writes in a DDS partition of its own), so
// deliveries per round grow with N x neighbours; all: every agent's (N^2 deliveries per round).
enum class ExportScope { kRadio, kAll };
// How per-agent traffic (perceptions, exports) is scoped at the DDS level. partition: one topic,
// a partition per agent; topic: a topic per agent (dds/topics.hpp agent_topic), which a
// discovery server's topic filter turns into discovery that grows with N x neighbours; auto:
// topic with the discovery-server profile, partition with the others (whose simple discovery
// tells every participant of every endpoint either way, and a reader per neighbour costs more).
enum class ScopeBy { kAuto, kPartition, kTopic };

// DDS-Security with Fast DDS's builtin plugins: every participant authenticates with a certificate
// of the identity CA (PKI-DH), the signed governance and permissions say what it may publish and
// read (Access-Permissions), and protected traffic is encrypted (AES-GCM-GMAC). `dir` is a folder
// made by scripts/make_security.sh; an empty path below means that folder's file of that name.
// Paths relative to the working directory.
struct SecurityConfig {
  bool enabled = false;         // off: plain DDS
  std::string dir;              // identity_ca.pem, permissions_ca.pem, governance.p7s, permissions.p7s, identities/
  std::string identity;         // this process's identity (identities/<identity>/); empty: $FIRL_IDENTITY, else by role
                                // (coordinator, learner, agent-<id>, agent for --id auto, recorder, viewer)
  std::string identity_ca;      // default <dir>/identity_ca.pem
  std::string permissions_ca;   // default <dir>/permissions_ca.pem
  std::string governance;       // default <dir>/governance.p7s (S/MIME signed by the permissions CA)
  std::string permissions;      // default <dir>/identities/<identity>/permissions.p7s, else <dir>/permissions.p7s
                                // (S/MIME signed by the permissions CA)
  std::string certificate;      // default <dir>/identities/<identity>/cert.pem (only for a config one process reads)
  std::string private_key;      // default <dir>/identities/<identity>/key.pem (idem)
};

struct DdsConfig {
  Profile profile = Profile::kLocal;   // local: UDP on 127.0.0.1 only (no shared memory since
                                       // session 7: slower here); local-udp: the same;
                                       // local-shm: shared memory + UDP on 127.0.0.1
  uint32_t domain = 0;                 // FIRL_DOMAIN overrides
  std::vector<std::string> interfaces; // network profile: interface addresses to use
  std::string server = "127.0.0.1:11811";  // discovery-server profile: server address:port
  std::string profiles_file;           // XML profiles; empty: the installed/bundled one
  uint32_t test_drop_percent = 0;      // > 0: Fast DDS's lossy test transport drops this % of data
                                       // messages (only inside an isolated network namespace)
  ExportScope export_scope = ExportScope::kRadio;
  double export_margin = 50.0;         // metres beyond comm_range an agent already listens to: two
                                       // agents at 10 m/s close 50 m in 2.5 rounds, time to re-match
                                       // (100 agents through the server: 27.9 rounds/s against 21.9
                                       // with 100 m, 26.4 with 35 m; bench/HISTORY.md, session 18)
  double export_lead_ms = 30.0;        // with a topic per agent: see export_reach(c, round_ms); 0: off
                                       // (through the server: 25 agents 181.3 / 185.0 rounds/s against
                                       // 174.8 / 162.7 without, 50 agents 94.2 against 86.4, 100 the same)
  bool filter_exports = true;          // radio scope: an export goes only to the agents that may use it
                                       // (config::export_audience), not to the rest of the margin
                                       // (dds/recipient_filter.hpp)
  uint32_t export_slack = 8;           // subscriptions an agent keeps beyond those it wants before it
                                       // narrows its scope (agent/export_scope.hpp)
  ScopeBy scope_by = ScopeBy::kAuto;   // per_agent_topics() resolves auto
  // discovery-server profile: an endpoint unmatched this long is made again, then at doubling
  // waits (dds/rematch.hpp); 0: never. Well past the 8-14 s that 200 agents take to discover
  // through the server here: at 10 s the remade endpoints of 200 agents overran the server, and
  // no agent linked (2 runs of 2; bench/HISTORY.md, session 18).
  double rematch_after_s = 30.0;
  SecurityConfig security;             // DDS-Security (authentication, access control, encryption)
};

struct CoordinatorConfig {
  double decision_deadline_ms = 500.0;   // a missing decision after this holds position
  double discovery_timeout_s = 30.0;     // wait for the expected agents before round 1
  double learner_timeout_s = 30.0;       // deterministic training: wait for the learner's ack
  uint32_t max_learner_lag = 64;         // free-running training: rounds the learner may fall behind
  bool inproc = false;                   // host the agents' code in-process
};

struct RecordConfig {
  bool enabled = false;       // firl launch starts a recorder
  std::string file = "run.mcap";
};

// What `firl launch FILE.yaml` starts on this machine.
struct LaunchConfig {
  bool train = true;            // mode: train (coordinator + learner + agents) or eval (no learner)
  bool agent_processes = true;  // agents: processes (one firl-agent each) or inproc (inside the coordinator)
  std::string out = "runs/launch";  // run folder: logs, metrics, checkpoints
  std::string policy;           // eval: safetensors policy for the agents
  uint32_t max_restarts = 5;    // per agent (and learner, coordinator): restarts after a crash before the launch fails
  bool discovery_server = false;  // start fast-discovery-server at dds.server first (profile discovery-server)
  // Agent processes are started start_batch at a time (0: all at once); each batch after the
  // first when all but a tenth of those started so far have linked to the coordinator, or
  // start_gap_ms after the one before (launch/supervisor.cpp). Unset: config::start_batch() picks.
  std::optional<uint32_t> start_batch;
  double start_gap_ms = 30000.0;
  // Agent processes started under this command, its words before firl-agent's (a launch prefix:
  // [valgrind, --tool=callgrind], [taskset, -c, "1"], [nice, -n, "10"]); a first word without a
  // '/' is looked up on PATH. Empty: none. Only the agents of prefix_agents, all when that is empty.
  std::vector<std::string> agent_prefix;
  std::vector<uint32_t> prefix_agents;
};

// The whole configuration of a run.
struct Config {
  std::string source;          // file it came from (for messages)
  uint64_t seed = 1;           // fixes placement, phenomena, exploration and network init
  Method method = Method::kFirl;
  WorldConfig world;
  EpisodeConfig episode;
  AgentConfig agent;
  NetworkConfig network;
  LearnerConfig learner;
  DdsConfig dds;
  CoordinatorConfig coordinator;
  RecordConfig record;
  LaunchConfig launch;

  FeatureSet feature_set() const { return method == Method::kGnn ? FeatureSet::kNoField : FeatureSet::kFirl; }
};

// A configuration error: names the file, line, key, the bad value and what is allowed.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads a YAML file over the defaults. Throws ConfigError on unreadable files, syntax errors,
// unknown keys or bad values: "FILE:LINE: key 'k': expected ..., got '...'".
Config load_file(const std::string& path);
// Same, from YAML text; `name` stands for the file in messages.
Config load_string(const std::string& yaml, const std::string& name = "<string>");
// Overlays a YAML file on an existing config (e.g. a scenario on top of a base config).
void overlay_file(Config& cfg, const std::string& path);
// Writes the full config (every field) as YAML that load_string reads back to the same values.
std::string to_yaml(const Config& cfg);

// The same case study with `agents` agents on a proportionally larger area: the lattice keeps its
// spacing and becomes rows x cols = agents (rows the largest divisor <= sqrt(agents); the aspect
// cols/rows at most 4), and every phenomenon's centre, or the range it is drawn from, is stretched
// from the base lattice's area to the new one (x by cols / base cols, y by rows / base rows, about
// the area's lower-left corner). Sizes (sigma, ranges, speeds) stay as they are, so the density of
// agents is unchanged. Throws ConfigError when `agents` has no such lattice (e.g. a prime > 4).
void scale_swarm(Config& cfg, uint32_t agents);

std::string to_string(Method m);
std::string to_string(FeatureSet f);
std::string to_string(Profile p);
std::string to_string(ExportScope s);
std::string to_string(ScopeBy s);
// True when perceptions and exports go on a topic per agent (dds.scope_by, auto resolved).
bool per_agent_topics(const DdsConfig& d);
// dds.export_scope radio: the distance within which an agent listens to others' exports, metres
// (the coordinator's scope for each round, and an agent's guess before round 0).
inline double export_reach(const Config& c) { return c.world.comm_range + c.dds.export_margin; }
// The reach for a round of the coordinator, at `round_ms` a round (its recent median; 0:
// unknown). With a topic per agent a new neighbour's reader matches through the discovery
// server, which takes wall time, not rounds: the margin then also covers what two agents at top
// speed close in dds.export_lead_ms at that pace, up to another comm_range.
double export_reach(const Config& c, double round_ms);
// The distance within which an agent may use another's export of a round (dds.filter_exports
// sends it only there): comm_range + what two agents at top speed close in one round, metres. A
// round's Γ runs on the previous round's exports of this round's neighbours.
double export_audience(const Config& c);
// The agents `firl launch` starts at a time: launch.start_batch when set; else 25 with the
// discovery-server profile (200 agents at once overran the server in 6 runs of 10, in batches of
// 25 none of 7 did, 50 were slower; bench/HISTORY.md, session 19) and all at once with the others
// (simple discovery: 100 agents in batches of 25 took 74.5 s to discover against 18.6 s).
inline constexpr uint32_t kServerStartBatch = 25;
inline uint32_t start_batch(const Config& c) {
  if (c.launch.start_batch) return *c.launch.start_batch;
  return c.dds.profile == Profile::kDiscoveryServer ? kServerStartBatch : 0;
}

// The first wait before an unmatched endpoint is made again (dds/rematch.hpp): dds.rematch_after_s
// with the discovery-server profile, else 0 (never: simple discovery retries by itself).
inline double rematch_after_s(const DdsConfig& d) {
  return d.profile == Profile::kDiscoveryServer ? d.rematch_after_s : 0.0;
}
std::string to_string(PolicyKind p);
std::string to_string(RoundThread t);
Method parse_method(const std::string& s);  // throws ConfigError naming the allowed values

}  // namespace firl::config
