// YAML -> config structs, validated once. Every error names the file, the line, the key, the bad
// value and what is allowed; unknown keys are errors, never silently ignored.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "config/config.hpp"

namespace firl::config {
namespace {

// learner.blas_kernels: auto, openblas, or a core name as OPENBLAS_CORETYPE takes it.
bool valid_blas_kernels(const std::string& s) {
  if (s.empty() || s.size() > 32) return false;
  for (char c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) return false;
  return true;
}

// Renders a node's value for an error message.
std::string show(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsNull()) return "null";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

// One mapping of the file, read key by key. finish() rejects keys nobody asked for.
class Section {
 public:
  Section(const YAML::Node& node, std::string file, std::string name)
      : node_(node), file_(std::move(file)), name_(std::move(name)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(node_, name_, "expected a mapping", show(node_));
  }

  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& what,
                         const std::string& got) const {
    std::ostringstream os;
    os << file_ << ":" << (at.Mark().line >= 0 ? at.Mark().line + 1 : 0) << ": key '" << key
       << "': " << what << ", got '" << got << "'";
    throw ConfigError(os.str());
  }

  bool has(const char* key) const {
    const YAML::Node& n = node_;
    return n && n.IsMap() && n[key];
  }
  // The value under `key`, or an undefined node when absent (so `if (!n)` means "not given").
  YAML::Node raw(const char* key) {
    seen_.insert(key);
    if (!has(key)) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& n = node_;
    return n[key];
  }

  void number(const char* key, double& out, double lo, double hi, const char* what) {
    YAML::Node n = raw(key);
    if (!n) return;
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v) || v < lo || v > hi)
      fail(n, key, std::string("expected ") + what, show(n));
    out = v;
  }
  void positive(const char* key, double& out) { number(key, out, 1e-300, 1e300, "a positive number"); }
  void nonneg(const char* key, double& out) { number(key, out, 0.0, 1e300, "a non-negative number"); }
  void fraction(const char* key, double& out) { number(key, out, 0.0, 1.0, "a number in [0, 1]"); }

  template <class U>
  void integer(const char* key, U& out, long long lo, long long hi) {
    YAML::Node n = raw(key);
    if (!n) return;
    long long v = 0;
    std::ostringstream what;
    what << "expected an integer in [" << lo << ", " << hi << "]";
    if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v) || v < lo || v > hi) fail(n, key, what.str(), show(n));
    out = static_cast<U>(v);
  }
  void boolean(const char* key, bool& out) {
    YAML::Node n = raw(key);
    if (!n) return;
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail(n, key, "expected true or false", show(n));
    out = v;
  }
  void string(const char* key, std::string& out) {
    YAML::Node n = raw(key);
    if (!n) return;
    if (!n.IsScalar()) fail(n, key, "expected a string", show(n));
    out = n.Scalar();
  }
  template <class E>
  void choice(const char* key, E& out, const std::vector<std::pair<const char*, E>>& allowed) {
    YAML::Node n = raw(key);
    if (!n) return;
    std::string list;
    for (const auto& a : allowed) {
      if (n.IsScalar() && n.Scalar() == a.first) {
        out = a.second;
        return;
      }
      list += (list.empty() ? "" : "|") + std::string(a.first);
    }
    fail(n, key, "expected one of " + list, show(n));
  }
  void numbers(const char* key, std::vector<double>& out, size_t min_len, size_t max_len, bool nonneg_only) {
    YAML::Node n = raw(key);
    if (!n) return;
    std::ostringstream what;
    what << "expected a list of " << min_len;
    if (max_len != min_len) what << " to " << max_len;
    what << (nonneg_only ? " non-negative" : "") << " numbers";
    if (!n.IsSequence() || n.size() < min_len || n.size() > max_len) fail(n, key, what.str(), show(n));
    std::vector<double> v;
    for (const auto& e : n) {
      double x = 0;
      if (!e.IsScalar() || !YAML::convert<double>::decode(e, x) || !std::isfinite(x) || (nonneg_only && x < 0))
        fail(e, key, what.str(), show(n));
      v.push_back(x);
    }
    out = v;
  }
  // A list of integers in [lo, hi], each once (`what` names them in the error).
  template <class U>
  void integers(const char* key, std::vector<U>& out, long long lo, long long hi, const char* what) {
    YAML::Node n = raw(key);
    if (!n) return;
    std::ostringstream expected;
    expected << "expected a list of " << what << " in [" << lo << ", " << hi << "], each once";
    if (!n.IsSequence()) fail(n, key, expected.str(), show(n));
    std::vector<U> v;
    for (const auto& e : n) {
      long long x = 0;
      if (!e.IsScalar() || !YAML::convert<long long>::decode(e, x) || x < lo || x > hi ||
          std::find(v.begin(), v.end(), static_cast<U>(x)) != v.end())
        fail(e, key, expected.str(), show(n));
      v.push_back(static_cast<U>(x));
    }
    out = v;
  }
  void strings(const char* key, std::vector<std::string>& out) {
    YAML::Node n = raw(key);
    if (!n) return;
    if (!n.IsSequence()) fail(n, key, "expected a list of strings", show(n));
    out.clear();
    for (const auto& e : n) {
      if (!e.IsScalar()) fail(e, key, "expected a list of strings", show(n));
      out.push_back(e.Scalar());
    }
  }

  // Every key present must have been read.
  void finish() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      // A complex key ("? [a, b]", a mapping as a key) can name no setting.
      if (!kv.first.IsScalar() && !kv.first.IsNull())
        fail(kv.first, name_, "expected plain names as keys, not a list or a mapping", show(kv.first));
      const std::string k = kv.first.as<std::string>();
      if (!seen_.count(k)) {
        std::string list;
        for (const auto& s : seen_) list += (list.empty() ? "" : ", ") + s;
        fail(kv.first, k, "unknown key in '" + name_ + "' (known: " + list + ")", k);
      }
    }
  }
  const std::string& file() const { return file_; }

 private:
  YAML::Node node_;
  std::string file_;
  std::string name_;
  std::set<std::string> seen_;
};

void read_phenomenon(Section& s, PhenomenonConfig& p) {
  std::vector<double> c = {p.center_x, p.center_y};
  if (s.has("center")) {
    s.numbers("center", c, 2, 2, false);
    p.center_x = c[0];
    p.center_y = c[1];
    p.center_uniform.clear();
  }
  s.numbers("center_uniform", p.center_uniform, 2, 4, false);
  const std::vector<double>& u = p.center_uniform;
  if (!u.empty() && (u.size() == 3 || u[0] > u[1] || (u.size() == 4 && u[2] > u[3])))
    s.fail(s.raw("center_uniform"), "center_uniform",
           "expected [lo, hi] (both axes) or [x_lo, x_hi, y_lo, y_hi], each lo <= hi", show(s.raw("center_uniform")));
  s.positive("amplitude", p.amplitude);
  s.positive("sigma", p.sigma);
  s.nonneg("speed", p.speed);
  s.number("direction_deg", p.direction_deg, -1.0, 360.0, "a heading in [0, 360] degrees, or -1 for random");
  s.finish();
}

void read_world(Section& s, WorldConfig& w) {
  s.integer("lattice_rows", w.lattice_rows, 1, 100);
  s.integer("lattice_cols", w.lattice_cols, 1, 100);
  s.positive("lattice_spacing", w.lattice_spacing);
  s.number("lattice_origin_x", w.lattice_origin_x, -1e9, 1e9, "a number");
  s.number("lattice_origin_y", w.lattice_origin_y, -1e9, 1e9, "a number");
  s.nonneg("jitter", w.jitter);
  s.positive("comm_range", w.comm_range);
  s.positive("coverage_range", w.coverage_range);
  s.positive("threshold", w.threshold);
  s.positive("dt", w.dt);
  s.integer("headings", w.headings, 1, 360);
  s.numbers("speeds", w.speeds, 1, 16, true);
  s.number("coverage_cell", w.coverage_cell, 0.05, 10.0, "a cell size in [0.05, 10] metres");
  s.positive("target_distance", w.target_distance);
  YAML::Node ph = s.raw("phenomena");
  if (ph) {
    if (!ph.IsSequence() || ph.size() == 0)
      s.fail(ph, "phenomena", "expected a non-empty list of phenomena", show(ph));
    w.phenomena.clear();
    for (const auto& e : ph) {
      PhenomenonConfig p;
      Section ps(e, s.file(), "world.phenomena[]");
      read_phenomenon(ps, p);
      w.phenomena.push_back(p);
    }
  }
  s.finish();
}

void read_all(const YAML::Node& root, const std::string& file, Config& cfg) {
  Section top(root, file, "top level");
  YAML::Node seed = top.raw("seed");
  if (seed) {
    unsigned long long v = 0;
    if (!seed.IsScalar() || !YAML::convert<unsigned long long>::decode(seed, v))
      top.fail(seed, "seed", "expected a non-negative integer", show(seed));
    cfg.seed = v;
  }
  top.choice<Method>("method", cfg.method, {{"firl", Method::kFirl}, {"gnn", Method::kGnn}, {"mlp", Method::kMlp}});

  Section world(top.raw("world"), file, "world");
  read_world(world, cfg.world);

  Section ep(top.raw("episode"), file, "episode");
  ep.integer("rounds", cfg.episode.rounds, 1, 1000000);
  ep.integer("episodes", cfg.episode.episodes, 1, 1000000);
  ep.finish();

  Section ag(top.raw("agent"), file, "agent");
  ag.choice<PolicyKind>("policy", cfg.agent.policy,
                        {{"learned", PolicyKind::kLearned}, {"field-following", PolicyKind::kFieldFollowing},
                         {"random", PolicyKind::kRandom}});
  ag.integer("neighbour_timeout_rounds", cfg.agent.neighbour_timeout_rounds, 1, 1000000);
  ag.positive("neighbour_timeout_s", cfg.agent.neighbour_timeout_s);
  ag.positive("export_deadline_ms", cfg.agent.export_deadline_ms);
  ag.positive("async_period_s", cfg.agent.async_period_s);
  ag.choice<RoundThread>("round_thread", cfg.agent.round_thread, {{"dds", RoundThread::kDds}, {"main", RoundThread::kMain}});
  ag.fraction("epsilon", cfg.agent.epsilon);
  ag.string("policy_file", cfg.agent.policy_file);
  ag.finish();

  Section net(top.raw("network"), file, "network");
  net.integer("hidden", cfg.network.hidden, 1, 65536);
  net.integer("hidden2", cfg.network.hidden2, 1, 65536);
  net.integer("mlp_hidden", cfg.network.mlp_hidden, 1, 65536);
  net.finish();

  Section ln(top.raw("learner"), file, "learner");
  LearnerConfig& l = cfg.learner;
  ln.integer("buffer", l.buffer, 1, 100000000);
  ln.integer("batch", l.batch, 1, 1000000);
  ln.integer("mlp_buffer", l.mlp_buffer, 1, 100000000);
  ln.integer("mlp_batch", l.mlp_batch, 1, 1000000);
  ln.fraction("gamma", l.gamma);
  ln.positive("lr", l.lr);
  ln.fraction("rms_alpha", l.rms_alpha);
  ln.positive("rms_eps", l.rms_eps);
  ln.positive("grad_clip", l.grad_clip);
  ln.positive("huber_delta", l.huber_delta);
  ln.integer("target_sync", l.target_sync, 1, 100000000);
  ln.integer("updates_per_round", l.updates_per_round, 0, 1000);
  ln.fraction("eps_min", l.eps_min);
  ln.fraction("eps_max", l.eps_max);
  ln.nonneg("eps_decay", l.eps_decay);
  ln.integer("weights_every", l.weights_every, 1, 100000000);
  ln.boolean("deterministic", l.deterministic);
  ln.boolean("take_turns", l.take_turns);
  ln.integer("threads", l.threads, 1, 256);
  ln.string("blas_kernels", l.blas_kernels);
  ln.integer("blas_threads", l.blas_threads, 0, 256);
  ln.integer("blas_thread_timeout", l.blas_thread_timeout, 0, 30);
  ln.integer("checkpoint_every", l.checkpoint_every, 1, 1000000);
  ln.finish();
  if (l.batch > l.buffer) ln.fail(root["learner"]["batch"] ? root["learner"]["batch"] : root, "batch",
                                  "expected at most learner.buffer (" + std::to_string(l.buffer) + ")",
                                  std::to_string(l.batch));
  if (l.blas_thread_timeout > 0 && l.blas_thread_timeout < 4)
    ln.fail(root["learner"]["blas_thread_timeout"], "blas_thread_timeout",
            "expected 0 (OpenBLAS's default) or an integer in [4, 30]", std::to_string(l.blas_thread_timeout));
  if (!valid_blas_kernels(l.blas_kernels))
    ln.fail(root["learner"]["blas_kernels"], "blas_kernels",
            "expected auto, openblas or an OpenBLAS core name (letters and digits: Haswell, SkylakeX, Zen, ...)",
            l.blas_kernels);
  if (l.eps_min > l.eps_max) ln.fail(root["learner"]["eps_min"] ? root["learner"]["eps_min"] : root, "eps_min",
                                     "expected at most eps_max", std::to_string(l.eps_min));

  Section dds(top.raw("dds"), file, "dds");
  dds.choice<Profile>("profile", cfg.dds.profile,
                      {{"local", Profile::kLocal}, {"local-udp", Profile::kLocalUdp}, {"local-shm", Profile::kLocalShm},
                       {"network", Profile::kNetwork},
                       {"discovery-server", Profile::kDiscoveryServer}});
  dds.integer("domain", cfg.dds.domain, 0, 232);
  dds.strings("interfaces", cfg.dds.interfaces);
  dds.string("server", cfg.dds.server);
  dds.string("profiles_file", cfg.dds.profiles_file);
  dds.integer("test_drop_percent", cfg.dds.test_drop_percent, 0, 100);
  dds.choice<ExportScope>("export_scope", cfg.dds.export_scope,
                          {{"radio", ExportScope::kRadio}, {"all", ExportScope::kAll}});
  dds.nonneg("export_margin", cfg.dds.export_margin);
  dds.nonneg("export_lead_ms", cfg.dds.export_lead_ms);
  dds.boolean("filter_exports", cfg.dds.filter_exports);
  dds.integer("export_slack", cfg.dds.export_slack, 0, 100000);
  dds.nonneg("rematch_after_s", cfg.dds.rematch_after_s);
  dds.choice<ScopeBy>("scope_by", cfg.dds.scope_by,
                      {{"auto", ScopeBy::kAuto}, {"partition", ScopeBy::kPartition}, {"topic", ScopeBy::kTopic}});
  YAML::Node sec_node = dds.raw("security");
  Section sec(sec_node, file, "dds.security");
  SecurityConfig& sc = cfg.dds.security;
  sec.boolean("enabled", sc.enabled);
  sec.string("dir", sc.dir);
  sec.string("identity", sc.identity);
  sec.string("identity_ca", sc.identity_ca);
  sec.string("permissions_ca", sc.permissions_ca);
  sec.string("governance", sc.governance);
  sec.string("permissions", sc.permissions);
  sec.string("certificate", sc.certificate);
  sec.string("private_key", sc.private_key);
  sec.finish();
  if (sc.identity.find_first_of("/\\") != std::string::npos || sc.identity == "." || sc.identity == "..")
    sec.fail(sec.raw("identity"), "identity", "expected a name without '/' (a folder of <dir>/identities)", sc.identity);
  // With security on, every file must be known: from `dir`, or each path given.
  if (sc.enabled && sc.dir.empty()) {
    for (const auto& [key, value] :
         std::vector<std::pair<const char*, const std::string*>>{{"identity_ca", &sc.identity_ca},
                                                                 {"permissions_ca", &sc.permissions_ca},
                                                                 {"governance", &sc.governance},
                                                                 {"permissions", &sc.permissions},
                                                                 {"certificate", &sc.certificate},
                                                                 {"private_key", &sc.private_key}})
      if (value->empty())
        sec.fail(sec_node ? sec_node : root["dds"], "dir",
                 std::string("expected the folder made by scripts/make_security.sh when enabled is true (or every "
                             "file path; '") + key + "' is missing)",
                 "");
  }
  dds.finish();

  Section co(top.raw("coordinator"), file, "coordinator");
  co.positive("decision_deadline_ms", cfg.coordinator.decision_deadline_ms);
  co.positive("discovery_timeout_s", cfg.coordinator.discovery_timeout_s);
  co.positive("learner_timeout_s", cfg.coordinator.learner_timeout_s);
  co.integer("max_learner_lag", cfg.coordinator.max_learner_lag, 1, 100000);
  co.boolean("inproc", cfg.coordinator.inproc);
  co.finish();

  Section rec(top.raw("record"), file, "record");
  rec.boolean("enabled", cfg.record.enabled);
  rec.string("file", cfg.record.file);
  rec.finish();

  Section la(top.raw("launch"), file, "launch");
  la.choice<bool>("mode", cfg.launch.train, {{"train", true}, {"eval", false}});
  la.choice<bool>("agents", cfg.launch.agent_processes, {{"processes", true}, {"inproc", false}});
  la.string("out", cfg.launch.out);
  la.string("policy", cfg.launch.policy);
  la.integer("max_restarts", cfg.launch.max_restarts, 0, 1000);
  la.boolean("discovery_server", cfg.launch.discovery_server);
  if (la.raw("start_batch")) {
    uint32_t b = 0;
    la.integer("start_batch", b, 0, 100000);
    cfg.launch.start_batch = b;
  }
  la.nonneg("start_gap_ms", cfg.launch.start_gap_ms);
  la.strings("agent_prefix", cfg.launch.agent_prefix);
  for (const auto& w : cfg.launch.agent_prefix)
    if (w.empty()) la.fail(la.raw("agent_prefix"), "agent_prefix", "expected a command's words, none empty", "\"\"");
  const long long last_agent = static_cast<long long>(cfg.world.num_agents()) - 1;
  la.integers("prefix_agents", cfg.launch.prefix_agents, 0, last_agent, "agent ids");
  if (!cfg.launch.prefix_agents.empty() && cfg.launch.agent_prefix.empty())
    la.fail(la.raw("prefix_agents"), "prefix_agents",
            "names the agents started under launch.agent_prefix, which is empty", show(la.raw("prefix_agents")));
  la.finish();

  top.finish();
}

void overlay(Config& cfg, const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::ostringstream os;
    os << name << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    throw ConfigError(os.str());
  }
  if (!root || root.IsNull()) return;  // empty file: all defaults
  if (!root.IsMap()) {
    std::ostringstream os;
    os << name << ":1: expected a mapping of sections (world, episode, agent, learner, ...), got '" << show(root) << "'";
    throw ConfigError(os.str());
  }
  Config next = cfg;  // keep the last good state on error
  read_all(root, name, next);
  cfg = next;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

Config load_string(const std::string& yaml, const std::string& name) {
  Config cfg;
  cfg.source = name;
  overlay(cfg, yaml, name);
  return cfg;
}

Config load_file(const std::string& path) { return load_string(read_text(path), path); }

void overlay_file(Config& cfg, const std::string& path) { overlay(cfg, read_text(path), path); }

std::string to_string(Method m) {
  switch (m) {
    case Method::kFirl: return "firl";
    case Method::kGnn: return "gnn";
    case Method::kMlp: return "mlp";
  }
  return "?";
}
std::string to_string(FeatureSet f) { return f == FeatureSet::kFirl ? "firl" : "nofield"; }
std::string to_string(Profile p) {
  switch (p) {
    case Profile::kLocal: return "local";
    case Profile::kLocalUdp: return "local-udp";
    case Profile::kLocalShm: return "local-shm";
    case Profile::kNetwork: return "network";
    case Profile::kDiscoveryServer: return "discovery-server";
  }
  return "?";
}
std::string to_string(ExportScope s) { return s == ExportScope::kRadio ? "radio" : "all"; }
std::string to_string(ScopeBy s) {
  switch (s) {
    case ScopeBy::kAuto: return "auto";
    case ScopeBy::kPartition: return "partition";
    case ScopeBy::kTopic: return "topic";
  }
  return "?";
}
double export_reach(const Config& c, double round_ms) {
  double margin = c.dds.export_margin;
  if (per_agent_topics(c.dds) && round_ms > 0 && c.dds.export_lead_ms > 0 && !c.world.speeds.empty()) {
    const double top = *std::max_element(c.world.speeds.begin(), c.world.speeds.end());
    const double closing_per_round = 2 * top * c.world.dt;  // metres
    margin = std::max(margin, std::min(c.world.comm_range, closing_per_round * c.dds.export_lead_ms / round_ms));
  }
  return c.world.comm_range + margin;
}

double export_audience(const Config& c) {
  const double top = c.world.speeds.empty() ? 0.0 : *std::max_element(c.world.speeds.begin(), c.world.speeds.end());
  // A hair more, so that a pair exactly at the bound, both moving apart at top speed, is not
  // lost to rounding in radius_neighbours' d² <= r².
  return (c.world.comm_range + 2 * std::max(0.0, top) * c.world.dt) * (1 + 1e-9);
}

bool per_agent_topics(const DdsConfig& d) {
  return d.scope_by == ScopeBy::kTopic || (d.scope_by == ScopeBy::kAuto && d.profile == Profile::kDiscoveryServer);
}
std::string to_string(PolicyKind p) {
  switch (p) {
    case PolicyKind::kLearned: return "learned";
    case PolicyKind::kFieldFollowing: return "field-following";
    case PolicyKind::kRandom: return "random";
  }
  return "?";
}

std::string to_string(RoundThread t) { return t == RoundThread::kDds ? "dds" : "main"; }

Method parse_method(const std::string& s) {
  if (s == "firl") return Method::kFirl;
  if (s == "gnn") return Method::kGnn;
  if (s == "mlp") return Method::kMlp;
  throw ConfigError("method '" + s + "': expected one of firl|gnn|mlp");
}

std::string to_yaml(const Config& c) {
  YAML::Emitter e;
  auto seq = [&](const std::vector<double>& v) {
    e << YAML::Flow << YAML::BeginSeq;
    for (double x : v) e << x;
    e << YAML::EndSeq;
  };
  e << YAML::BeginMap;
  e << YAML::Key << "seed" << YAML::Value << c.seed;
  e << YAML::Key << "method" << YAML::Value << to_string(c.method);
  const WorldConfig& w = c.world;
  e << YAML::Key << "world" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "lattice_rows" << YAML::Value << w.lattice_rows;
  e << YAML::Key << "lattice_cols" << YAML::Value << w.lattice_cols;
  e << YAML::Key << "lattice_spacing" << YAML::Value << w.lattice_spacing;
  e << YAML::Key << "lattice_origin_x" << YAML::Value << w.lattice_origin_x;
  e << YAML::Key << "lattice_origin_y" << YAML::Value << w.lattice_origin_y;
  e << YAML::Key << "jitter" << YAML::Value << w.jitter;
  e << YAML::Key << "comm_range" << YAML::Value << w.comm_range;
  e << YAML::Key << "coverage_range" << YAML::Value << w.coverage_range;
  e << YAML::Key << "threshold" << YAML::Value << w.threshold;
  e << YAML::Key << "dt" << YAML::Value << w.dt;
  e << YAML::Key << "headings" << YAML::Value << w.headings;
  e << YAML::Key << "speeds" << YAML::Value;
  seq(w.speeds);
  e << YAML::Key << "coverage_cell" << YAML::Value << w.coverage_cell;
  e << YAML::Key << "target_distance" << YAML::Value << w.target_distance;
  e << YAML::Key << "phenomena" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : w.phenomena) {
    e << YAML::BeginMap;
    if (p.center_uniform.empty()) {
      e << YAML::Key << "center" << YAML::Value;
      seq({p.center_x, p.center_y});
    } else {
      e << YAML::Key << "center_uniform" << YAML::Value;
      seq(p.center_uniform);
    }
    e << YAML::Key << "amplitude" << YAML::Value << p.amplitude;
    e << YAML::Key << "sigma" << YAML::Value << p.sigma;
    e << YAML::Key << "speed" << YAML::Value << p.speed;
    e << YAML::Key << "direction_deg" << YAML::Value << p.direction_deg;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  e << YAML::Key << "episode" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "rounds" << YAML::Value << c.episode.rounds;
  e << YAML::Key << "episodes" << YAML::Value << c.episode.episodes;
  e << YAML::EndMap;
  const AgentConfig& a = c.agent;
  e << YAML::Key << "agent" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "policy" << YAML::Value << to_string(a.policy);
  e << YAML::Key << "neighbour_timeout_rounds" << YAML::Value << a.neighbour_timeout_rounds;
  e << YAML::Key << "neighbour_timeout_s" << YAML::Value << a.neighbour_timeout_s;
  e << YAML::Key << "export_deadline_ms" << YAML::Value << a.export_deadline_ms;
  e << YAML::Key << "async_period_s" << YAML::Value << a.async_period_s;
  e << YAML::Key << "round_thread" << YAML::Value << to_string(a.round_thread);
  e << YAML::Key << "epsilon" << YAML::Value << a.epsilon;
  e << YAML::Key << "policy_file" << YAML::Value << a.policy_file;
  e << YAML::EndMap;
  e << YAML::Key << "network" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "hidden" << YAML::Value << c.network.hidden;
  e << YAML::Key << "hidden2" << YAML::Value << c.network.hidden2;
  e << YAML::Key << "mlp_hidden" << YAML::Value << c.network.mlp_hidden;
  e << YAML::EndMap;
  const LearnerConfig& l = c.learner;
  e << YAML::Key << "learner" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "buffer" << YAML::Value << l.buffer;
  e << YAML::Key << "batch" << YAML::Value << l.batch;
  e << YAML::Key << "mlp_buffer" << YAML::Value << l.mlp_buffer;
  e << YAML::Key << "mlp_batch" << YAML::Value << l.mlp_batch;
  e << YAML::Key << "gamma" << YAML::Value << l.gamma;
  e << YAML::Key << "lr" << YAML::Value << l.lr;
  e << YAML::Key << "rms_alpha" << YAML::Value << l.rms_alpha;
  e << YAML::Key << "rms_eps" << YAML::Value << l.rms_eps;
  e << YAML::Key << "grad_clip" << YAML::Value << l.grad_clip;
  e << YAML::Key << "huber_delta" << YAML::Value << l.huber_delta;
  e << YAML::Key << "target_sync" << YAML::Value << l.target_sync;
  e << YAML::Key << "updates_per_round" << YAML::Value << l.updates_per_round;
  e << YAML::Key << "eps_min" << YAML::Value << l.eps_min;
  e << YAML::Key << "eps_max" << YAML::Value << l.eps_max;
  e << YAML::Key << "eps_decay" << YAML::Value << l.eps_decay;
  e << YAML::Key << "weights_every" << YAML::Value << l.weights_every;
  e << YAML::Key << "deterministic" << YAML::Value << l.deterministic;
  e << YAML::Key << "take_turns" << YAML::Value << l.take_turns;
  e << YAML::Key << "threads" << YAML::Value << l.threads;
  e << YAML::Key << "blas_kernels" << YAML::Value << l.blas_kernels;
  e << YAML::Key << "blas_threads" << YAML::Value << l.blas_threads;
  e << YAML::Key << "blas_thread_timeout" << YAML::Value << l.blas_thread_timeout;
  e << YAML::Key << "checkpoint_every" << YAML::Value << l.checkpoint_every;
  e << YAML::EndMap;
  e << YAML::Key << "dds" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "profile" << YAML::Value << to_string(c.dds.profile);
  e << YAML::Key << "domain" << YAML::Value << c.dds.domain;
  e << YAML::Key << "interfaces" << YAML::Value << YAML::Flow << c.dds.interfaces;
  e << YAML::Key << "server" << YAML::Value << c.dds.server;
  e << YAML::Key << "profiles_file" << YAML::Value << c.dds.profiles_file;
  e << YAML::Key << "test_drop_percent" << YAML::Value << c.dds.test_drop_percent;
  e << YAML::Key << "export_scope" << YAML::Value << to_string(c.dds.export_scope);
  e << YAML::Key << "export_margin" << YAML::Value << c.dds.export_margin;
  e << YAML::Key << "export_lead_ms" << YAML::Value << c.dds.export_lead_ms;
  e << YAML::Key << "filter_exports" << YAML::Value << c.dds.filter_exports;
  e << YAML::Key << "export_slack" << YAML::Value << c.dds.export_slack;
  e << YAML::Key << "rematch_after_s" << YAML::Value << c.dds.rematch_after_s;
  e << YAML::Key << "scope_by" << YAML::Value << to_string(c.dds.scope_by);
  const SecurityConfig& sc = c.dds.security;
  e << YAML::Key << "security" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "enabled" << YAML::Value << sc.enabled;
  e << YAML::Key << "dir" << YAML::Value << sc.dir;
  e << YAML::Key << "identity" << YAML::Value << sc.identity;
  e << YAML::Key << "identity_ca" << YAML::Value << sc.identity_ca;
  e << YAML::Key << "permissions_ca" << YAML::Value << sc.permissions_ca;
  e << YAML::Key << "governance" << YAML::Value << sc.governance;
  e << YAML::Key << "permissions" << YAML::Value << sc.permissions;
  e << YAML::Key << "certificate" << YAML::Value << sc.certificate;
  e << YAML::Key << "private_key" << YAML::Value << sc.private_key;
  e << YAML::EndMap;
  e << YAML::EndMap;
  e << YAML::Key << "coordinator" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "decision_deadline_ms" << YAML::Value << c.coordinator.decision_deadline_ms;
  e << YAML::Key << "discovery_timeout_s" << YAML::Value << c.coordinator.discovery_timeout_s;
  e << YAML::Key << "learner_timeout_s" << YAML::Value << c.coordinator.learner_timeout_s;
  e << YAML::Key << "max_learner_lag" << YAML::Value << c.coordinator.max_learner_lag;
  e << YAML::Key << "inproc" << YAML::Value << c.coordinator.inproc;
  e << YAML::EndMap;
  e << YAML::Key << "record" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "enabled" << YAML::Value << c.record.enabled;
  e << YAML::Key << "file" << YAML::Value << c.record.file;
  e << YAML::EndMap;
  e << YAML::Key << "launch" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "mode" << YAML::Value << (c.launch.train ? "train" : "eval");
  e << YAML::Key << "agents" << YAML::Value << (c.launch.agent_processes ? "processes" : "inproc");
  e << YAML::Key << "out" << YAML::Value << c.launch.out;
  e << YAML::Key << "policy" << YAML::Value << c.launch.policy;
  e << YAML::Key << "max_restarts" << YAML::Value << c.launch.max_restarts;
  e << YAML::Key << "discovery_server" << YAML::Value << c.launch.discovery_server;
  if (c.launch.start_batch) e << YAML::Key << "start_batch" << YAML::Value << *c.launch.start_batch;
  e << YAML::Key << "start_gap_ms" << YAML::Value << c.launch.start_gap_ms;
  if (!c.launch.agent_prefix.empty())
    e << YAML::Key << "agent_prefix" << YAML::Value << YAML::Flow << c.launch.agent_prefix;
  if (!c.launch.prefix_agents.empty())
    e << YAML::Key << "prefix_agents" << YAML::Value << YAML::Flow << c.launch.prefix_agents;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace firl::config
