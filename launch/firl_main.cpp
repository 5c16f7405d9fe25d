// firl: the command users type. Subcommands:
//   launch FILE.yaml   start coordinator, learner and agents on this machine as the config says
//   train              train a policy (multi-process or in-process) into a run folder
//   eval               evaluate policies (and the field-following baseline) on test scenarios
//   plot RUN_DIR       redraw a run folder's plots
//   record / replay / rederive   MCAP recordings of the swarm's topics (recorder/)
//   view / pictures    live browser view of a swarm; pictures and animation of an episode (viewer/)
#include <CLI/CLI.hpp>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "config/config.hpp"
#include "dds/participant.hpp"
#include "dds/security.hpp"
#include "launch/process.hpp"
#include "launch/report.hpp"
#include "launch/signals.hpp"
#include "launch/supervisor.hpp"
#include "policy/policy_weights.hpp"
#include "recorder/commands.hpp"
#include "viewer/commands.hpp"

namespace fs = std::filesystem;
using namespace firl;

namespace {

std::atomic<launch::Supervisor*> g_supervisor{nullptr};
std::atomic<bool> g_stop{false};

// Where the shipped configs are: <prefix>/share/firl when installed, else the source tree.
std::string share_dir() {
  const std::string installed = launch::self_dir() + "/../share/firl";
  if (fs::exists(installed + "/launch/firl.yaml")) return installed;
  return FIRL_SOURCE_DIR;
}

// The DDS-Security paths made absolute, so that the run folder's config.yaml works from anywhere.
void absolute_security_paths(config::SecurityConfig& s) {
  for (std::string* p : {&s.dir, &s.identity_ca, &s.permissions_ca, &s.governance, &s.permissions, &s.certificate,
                         &s.private_key})
    if (!p->empty()) *p = fs::absolute(*p).lexically_normal().string();
}

config::Config load_config(const std::string& path) {
  config::Config cfg = config::load_file(path.empty() ? share_dir() + "/launch/firl.yaml" : path);
  absolute_security_paths(cfg.dds.security);
  return cfg;
}

std::string resolve_scenario(const std::string& s) {
  if (fs::exists(s)) return s;
  const std::string shipped = share_dir() + "/launch/scenarios/" + s + ".yaml";
  if (fs::exists(shipped)) return shipped;
  throw std::runtime_error("--scenario '" + s + "': no such file, and no shipped scenario of that name "
                           "(zone-fixed, two-zones, moving, train)");
}

void write_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::ofstream(tmp) << text;
  fs::rename(tmp, path);
}

// Rows (after the header) of a CSV being written by another process, and its last row's cells.
size_t csv_progress(const std::string& path, std::vector<std::string>& header, std::vector<std::string>& last) {
  std::ifstream in(path);
  std::string line, prev;
  size_t n = 0;
  bool first = true;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (first) {
      header.clear();
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) header.push_back(c);
      first = false;
      continue;
    }
    ++n;
    prev = line;
  }
  last.clear();
  std::stringstream ss(prev);
  for (std::string c; std::getline(ss, c, ',');) last.push_back(c);
  return n;
}

std::string cell(const std::vector<std::string>& header, const std::vector<std::string>& row, const std::string& name) {
  for (size_t i = 0; i < header.size() && i < row.size(); ++i)
    if (header[i] == name) return row[i];
  return "?";
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  char b[32];
  std::snprintf(b, sizeof b, "%d:%02d", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  return b;
}

// A progress bar over the coordinator's episodes.csv (a line per update when not on a terminal).
class Progress {
 public:
  Progress(std::string csv, uint32_t total, std::string what, uint32_t done_before = 0)
      : csv_(std::move(csv)), total_(total), what_(std::move(what)), before_(done_before) {}
  void tick() {
    std::vector<std::string> h, last;
    const size_t n = csv_progress(csv_, h, last);
    if (n == shown_ && !first_) return;
    first_ = false;
    shown_ = n;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const size_t done = n > before_ ? n - before_ : 0;
    const double eta = done > 0 ? el / done * (total_ - std::min<size_t>(done, total_)) : NAN;
    const int width = 30;
    const int fill = total_ ? static_cast<int>(width * std::min<size_t>(done, total_) / total_) : 0;
    std::string bar = std::string(fill, '#') + std::string(width - fill, '.');
    char line[400];
    std::snprintf(line, sizeof line, "%s [%s] %zu/%u  elapsed %s  ETA %s  coverage %s  reward %s", what_.c_str(),
                  bar.c_str(), std::min<size_t>(done, total_), total_, hms(el).c_str(), hms(eta).c_str(),
                  n ? cell(h, last, "coverage_mean").substr(0, 5).c_str() : "-",
                  n ? cell(h, last, "reward_mean").substr(0, 6).c_str() : "-");
    if (isatty(STDERR_FILENO))
      std::fprintf(stderr, "\r%s", line);
    else
      std::fprintf(stderr, "%s\n", line);
    std::fflush(stderr);
  }
  void finish() {
    tick();
    if (isatty(STDERR_FILENO)) std::fprintf(stderr, "\n");
  }

 private:
  std::string csv_;
  uint32_t total_;
  std::string what_;
  size_t before_;
  size_t shown_ = 0;
  bool first_ = true;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// Where a config came from, for messages.
std::string source_of(const config::Config& cfg) { return cfg.source.empty() ? std::string("config") : cfg.source; }

// Whether `path` is a regular file this process may execute.
bool executable_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

// The executable `name` in a folder of $PATH; "" when there is none.
std::string on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && executable_file(d + "/" + name)) return d + "/" + name;
  return "";
}

// launch.agent_prefix with its command found (a word without a '/' on PATH), checked against the
// swarm's agents.
void plan_agent_prefix(const config::Config& cfg, launch::SwarmPlan& plan) {
  const config::LaunchConfig& la = cfg.launch;
  if (la.agent_prefix.empty()) return;
  const std::string where = source_of(cfg) + ": launch.agent_prefix: ";
  if (!plan.agent_processes) {
    std::fprintf(stderr, "[firl] %snot used: the agents run inside the coordinator\n", where.c_str());
    return;
  }
  plan.agent_prefix = la.agent_prefix;
  std::string& exe = plan.agent_prefix.front();
  if (exe.find('/') == std::string::npos) {
    const std::string found = on_path(exe);
    if (found.empty()) throw std::runtime_error(where + "'" + exe + "' is not on PATH");
    exe = found;
  } else if (!executable_file(exe)) {
    throw std::runtime_error(where + "'" + exe + "' is not an executable file");
  } else {
    exe = fs::absolute(exe).string();
  }
  // The config's check knew the world of the file; `firl eval --agents N` changes it after.
  for (uint32_t id : la.prefix_agents) {
    if (id >= plan.num_agents)
      throw std::runtime_error(source_of(cfg) + ": launch.prefix_agents: agent " +
                               std::to_string(id) + " is not one of this swarm's " + std::to_string(plan.num_agents));
    plan.prefix_agents.insert(id);
  }
  std::string ids, words;
  for (uint32_t id : plan.prefix_agents) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
  for (const auto& w : plan.agent_prefix) words += (words.empty() ? "" : " ") + w;
  std::fprintf(stderr, "[firl] %s start under: %s\n", ids.empty() ? "all agents" : ("agents " + ids).c_str(),
               words.c_str());
}

// launch.discovery_server: the fast-discovery-server command for dds.server ("" when not asked);
// its profile goes to DIR/discovery_server.xml.
std::vector<std::string> discovery_server_command(const config::Config& cfg, const std::string& dir) {
  if (!cfg.launch.discovery_server) return {};
  const std::string where = source_of(cfg) + ": launch.discovery_server: ";
  if (cfg.dds.profile != config::Profile::kDiscoveryServer)
    throw std::runtime_error(where + "true needs dds.profile: discovery-server (got " + config::to_string(cfg.dds.profile) +
                             ")");
  const size_t colon = cfg.dds.server.rfind(':');
  const std::string port = colon == std::string::npos ? "" : cfg.dds.server.substr(colon + 1);
  if (colon == 0 || port.empty() || port.size() > 5 || port.find_first_not_of("0123456789") != std::string::npos ||
      std::stoul(port) == 0 || std::stoul(port) > 65535)
    throw std::runtime_error(where + "dds.server must be ADDRESS:PORT (port 1-65535), got '" + cfg.dds.server + "'");
  const std::string exe = on_path("fast-discovery-server");
  if (exe.empty())
    throw std::runtime_error(where + "fast-discovery-server is not on PATH (Debian package fastdds-tools; "
                             "scripts/install_deps.sh installs it)");
  const std::string address = cfg.dds.server.substr(0, colon);
  in_addr parsed{};
  if (::inet_pton(AF_INET, address.c_str(), &parsed) != 1)
    throw std::runtime_error(where + "dds.server must name the server by its IPv4 address, got '" + address + "'");
  fs::create_directories(dir);
  const std::string profile = dir + "/discovery_server.xml";
  write_text(profile, launch::discovery_server_profile(address));
  return {exe, "-i", "0", "-l", address, "-p", port, "-x", profile};
}

// The swarm of one run folder: its config file and processes.
launch::SwarmPlan plan_for(const config::Config& cfg, const std::string& dir, bool train, bool agent_processes) {
  launch::SwarmPlan plan;
  plan.bin_dir = launch::self_dir();
  plan.config_file = dir + "/config.yaml";
  plan.out_dir = dir;
  plan.train = train;
  plan.agent_processes = agent_processes;
  plan.num_agents = cfg.world.num_agents();
  plan.max_restarts = cfg.launch.max_restarts;
  plan.start_batch = config::start_batch(cfg);
  plan.start_gap_ms = cfg.launch.start_gap_ms;
  plan.security = cfg.dds.security.enabled;
  plan.discovery_server = discovery_server_command(cfg, dir);
  plan_agent_prefix(cfg, plan);
  return plan;
}

// With DDS-Security, the files of every identity the swarm needs are checked before anything
// starts (a child that cannot authenticate would only fail, restart and fail again).
void check_identities(const config::Config& cfg, const launch::SwarmPlan& plan) {
  if (!plan.security) return;
  const config::SecurityConfig& sec = cfg.dds.security;
  if (!sec.certificate.empty() || !sec.private_key.empty())
    throw std::runtime_error("dds.security.certificate and private_key name the files of one process, but this "
                             "swarm starts several: leave them empty (each process uses dds.security.dir/identities/"
                             "<its identity>/)");
  std::vector<std::string> names = {"coordinator"};
  if (plan.train) names.push_back("learner");
  if (!plan.record_file.empty()) names.push_back("recorder");
  for (uint32_t i = 0; plan.agent_processes && i < plan.num_agents; ++i) names.push_back("agent-" + std::to_string(i));
  for (const auto& name : names) dds::check_security_files(dds::security_files(sec, name));
  std::fprintf(stderr, "[firl] DDS-Security on: %zu identities checked in %s\n", names.size(), sec.dir.c_str());
}

// Pictures of chosen rounds of one episode and a GIF of it, from RUN/trace.csv (firl pictures).
void draw_pictures(const std::string& run_dir, uint32_t episode, const std::string& rounds) {
  std::vector<std::string> a = {"firl pictures", run_dir, "--episode", std::to_string(episode), "--rounds", rounds,
                                "--gif", "--png"};
  std::vector<char*> argv;
  for (auto& x : a) argv.push_back(x.data());
  if (viewer::pictures_main(static_cast<int>(argv.size()), argv.data()) != 0)
    std::fprintf(stderr, "[firl] pictures of %s failed\n", run_dir.c_str());
}

// Every participant the swarm makes on this host needs a port of the domain's (a domain past 230
// has too few for 200 agents, and the agents past its last port would wait for discovery in vain).
void check_domain_ports(const config::Config& cfg, const launch::SwarmPlan& plan) {
  const uint32_t domain = dds::effective_domain(cfg.dds);
  const uint32_t agents = plan.agent_processes ? plan.num_agents : 0;
  const uint32_t others = 1 + (plan.train ? 1 : 0) + (plan.record_file.empty() ? 0 : 1);
  const uint32_t fits = dds::participants_per_host(domain);
  if (agents + others <= fits) return;
  const int largest = dds::largest_domain_for(agents + others);
  const char* env = std::getenv("FIRL_DOMAIN");  // effective_domain's source: set and not empty
  throw std::runtime_error(
      "DDS domain " + std::to_string(domain) + (env && *env ? " (FIRL_DOMAIN)" : " (dds.domain)") +
      " has ports for " + std::to_string(fits) + " participants on one host (Fast DDS listens on 7400 + 250 x " +
      "domain + 11 + 2 x participant id, up to 65535), and this swarm makes " + std::to_string(agents + others) +
      " here (" + std::to_string(agents) + " agent processes, the coordinator" + (plan.train ? ", the learner" : "") +
      (plan.record_file.empty() ? "" : ", the recorder") + "): those past the last port would discover no one. " +
      (largest >= 0 ? "Use a domain of at most " + std::to_string(largest) + "." : "No domain has that many."));
}

int supervise(const config::Config& cfg, launch::SwarmPlan plan, Progress* progress) {
  check_domain_ports(cfg, plan);
  check_identities(cfg, plan);
  launch::Supervisor sup(std::move(plan));
  g_supervisor = &sup;
  if (g_stop) sup.stop();
  const int rc = sup.run([&] {
    if (progress) progress->tick();
  });
  g_supervisor = nullptr;
  if (progress) progress->finish();
  return rc;
}

// ---- launch ----
int cmd_launch(const std::string& file, const std::string& out_override) {
  config::Config cfg = load_config(file);
  const std::string out = out_override.empty() ? cfg.launch.out : out_override;
  fs::create_directories(out);
  write_text(out + "/config.yaml", config::to_yaml(cfg));
  launch::SwarmPlan plan = plan_for(cfg, out, cfg.launch.train, cfg.launch.agent_processes);
  plan.policy = cfg.launch.policy;
  if (!plan.train && cfg.agent.policy == config::PolicyKind::kLearned && plan.policy.empty())
    throw std::runtime_error(file + ": launch.mode eval with agent.policy learned needs launch.policy (a safetensors file)");
  plan.coordinator_args = {"--quiet"};
  if (cfg.record.enabled) plan.record_file = out + "/" + cfg.record.file;
  std::fprintf(stderr, "[firl] launching %s: coordinator%s, %u agents as %s, domain %s; logs in %s/logs\n",
               plan.train ? "training" : "evaluation", plan.train ? " + learner" : "", plan.num_agents,
               plan.agent_processes ? "processes" : "in-process code",
               getenv("FIRL_DOMAIN") ? getenv("FIRL_DOMAIN") : std::to_string(cfg.dds.domain).c_str(), out.c_str());
  Progress progress(out + "/episodes.csv", cfg.episode.episodes, "episodes");
  const int rc = supervise(cfg, plan, &progress);
  std::fprintf(stderr, "[firl] launch %s (exit %d); run folder %s\n", rc == 0 ? "finished" : "failed", rc, out.c_str());
  return rc;
}

// ---- train ----
int cmd_train(const std::string& config_path, const std::string& out, const std::string& method,
              const std::string& mode, int64_t episodes, int64_t seed, bool resume, const std::string& pictures) {
  config::Config cfg = load_config(config_path);
  if (!method.empty()) cfg.method = config::parse_method(method);
  if (episodes > 0) cfg.episode.episodes = static_cast<uint32_t>(episodes);
  if (seed >= 0) cfg.seed = static_cast<uint64_t>(seed);
  cfg.agent.policy = config::PolicyKind::kLearned;
  cfg.coordinator.inproc = mode == "inproc";
  fs::create_directories(out);
  write_text(out + "/config.yaml", config::to_yaml(cfg));
  uint32_t done = 0;
  if (resume && fs::exists(out + "/train_episodes.csv")) {
    done = static_cast<uint32_t>(launch::read_csv(out + "/train_episodes.csv").rows.size());
  } else {
    for (const char* f : {"/train_episodes.csv", "/episodes.csv", "/steps.csv"}) fs::remove(out + f);
    resume = false;
  }
  if (done >= cfg.episode.episodes) {
    std::fprintf(stderr, "[firl] %s already holds %u episodes\n", out.c_str(), done);
  } else {
    launch::SwarmPlan plan = plan_for(cfg, out, true, mode == "processes");
    plan.resume = resume;
    plan.coordinator_args = {"--quiet", "--first-episode", std::to_string(done), "--episodes",
                             std::to_string(cfg.episode.episodes - done)};
    if (!pictures.empty()) plan.coordinator_args.push_back("--trace");
    std::fprintf(stderr, "[firl] training %s (%s), %u episodes x %u rounds, %u agents as %s, seed %llu -> %s\n",
                 config::to_string(cfg.method).c_str(), config::to_string(cfg.feature_set()).c_str(),
                 cfg.episode.episodes, cfg.episode.rounds, cfg.world.num_agents(),
                 plan.agent_processes ? "processes" : "in-process code", static_cast<unsigned long long>(cfg.seed),
                 out.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    Progress progress(out + "/episodes.csv", cfg.episode.episodes, "train", 0);
    const int rc = supervise(cfg, plan, &progress);
    if (rc != 0) {
      std::fprintf(stderr, "[firl] training failed (exit %d); logs in %s/logs\n", rc, out.c_str());
      return rc;
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "[firl] trained in %.1f s\n", wall);
  }
  launch::plot_training(out);
  if (!pictures.empty()) draw_pictures(out, cfg.episode.episodes - 1, pictures);
  std::printf("policy: %s/policy.safetensors\nmetrics: %s/train_episodes.csv\nplots: %s/plots/\n", out.c_str(),
              out.c_str(), out.c_str());
  return 0;
}

// ---- eval ----
struct PolicyArg {
  std::string label;
  std::string file;      // empty for the field-following baseline
  config::Method method = config::Method::kFirl;
};

PolicyArg parse_policy_arg(const std::string& arg) {
  PolicyArg p;
  std::string spec = arg;
  const auto eq = arg.find('=');
  if (eq != std::string::npos) {
    p.label = arg.substr(0, eq);
    spec = arg.substr(eq + 1);
  }
  if (spec == "field-following") {
    if (p.label.empty()) p.label = "field-following";
    return p;
  }
  if (!fs::exists(spec)) throw std::runtime_error("--policy '" + spec + "': no such file (or use 'field-following')");
  policy::Weights w = policy::load_safetensors(spec);  // throws a clear error for a bad file
  p.file = spec;
  p.method = w.spec.arch == "mlp" ? config::Method::kMlp
             : w.spec.feature_set == "nofield" ? config::Method::kGnn
                                               : config::Method::kFirl;
  if (p.label.empty()) p.label = p.method == config::Method::kMlp ? "MLP" : p.method == config::Method::kGnn ? "GNN" : "FIRL";
  return p;
}

int cmd_eval(const std::vector<std::string>& policies, const std::vector<std::string>& scenarios, uint32_t runs,
             const std::string& out, const std::string& mode, const std::string& config_path, int64_t seed,
             uint32_t first_episode, const std::string& pictures, uint32_t agents) {
  if (agents > 0) {  // a count without a lattice fails here, before any run
    config::Config probe;
    config::scale_swarm(probe, agents);
  }
  std::vector<PolicyArg> ps;
  for (const auto& a : policies) ps.push_back(parse_policy_arg(a));
  std::vector<launch::EvalRun> done;
  fs::create_directories(out);
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t pi = 0; pi < ps.size(); ++pi) {
    const PolicyArg& p = ps[pi];
    for (const auto& sc : scenarios) {
      config::Config cfg = load_config(config_path);
      const std::string sc_file = resolve_scenario(sc);
      config::overlay_file(cfg, sc_file);
      if (agents > 0) config::scale_swarm(cfg, agents);
      const std::string sc_name = fs::path(sc_file).stem().string();
      cfg.method = p.method;
      cfg.episode.episodes = runs;
      if (seed >= 0) cfg.seed = static_cast<uint64_t>(seed);
      cfg.agent.policy = p.file.empty() ? config::PolicyKind::kFieldFollowing : config::PolicyKind::kLearned;
      cfg.agent.epsilon = 0.0;
      // One folder per policy given (several seeds of one method share a label and pool in the report).
      const std::string dir = out + "/runs/" + std::to_string(pi) + "-" + p.label + "/" + sc_name;
      fs::create_directories(dir);
      for (const char* f : {"/episodes.csv", "/steps.csv"}) fs::remove(dir + f);
      write_text(dir + "/config.yaml", config::to_yaml(cfg));
      launch::SwarmPlan plan = plan_for(cfg, dir, false, mode == "processes");
      plan.policy = p.file;
      plan.coordinator_args = {"--quiet", "--first-episode", std::to_string(first_episode)};
      if (!pictures.empty()) plan.coordinator_args.push_back("--trace");
      Progress progress(dir + "/episodes.csv", runs, p.label + " " + sc_name);
      const int rc = supervise(cfg, plan, &progress);
      if (rc != 0) {
        std::fprintf(stderr, "[firl] evaluation of %s on %s failed (exit %d); logs in %s/logs\n", p.label.c_str(),
                     sc_name.c_str(), rc, dir.c_str());
        return rc;
      }
      done.push_back({p.label, sc_name, dir});
      if (!pictures.empty()) draw_pictures(dir, first_episode, pictures);
    }
  }
  launch::write_eval_report(out, done);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "[firl] evaluated %zu policies x %zu scenarios x %u runs in %.1f s\n", ps.size(),
               scenarios.size(), runs, wall);
  std::ifstream md(out + "/summary.md");
  std::printf("%s", std::string(std::istreambuf_iterator<char>(md), {}).c_str());
  std::printf("\nreport: %s/summary.md, %s/summary.json, plots in %s/plots/\n", out.c_str(), out.c_str(), out.c_str());
  return 0;
}

int cmd_plot(const std::string& dir) {
  bool any = false;
  if (fs::exists(dir + "/train_episodes.csv")) {
    launch::plot_training(dir);
    any = true;
  }
  if (fs::exists(dir + "/eval_index.json")) {
    launch::redo_eval_report(dir);
    any = true;
  }
  if (!any) throw std::runtime_error(dir + ": no train_episodes.csv or eval_index.json to plot");
  std::printf("plots: %s/plots/\n", dir.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // MCAP tools and the viewer parse their own arguments.
  if (argc >= 2) {
    const std::string sub = argv[1];
    std::string name = "firl " + sub;
    std::vector<char*> args = {name.data()};
    for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
    const int n = static_cast<int>(args.size());
    if (sub == "record") return recorder::record_main(n, args.data());
    if (sub == "replay") return recorder::replay_main(n, args.data());
    if (sub == "rederive") return recorder::rederive_main(n, args.data());
    if (sub == "view") return viewer::view_main(n, args.data());
    if (sub == "pictures") return viewer::pictures_main(n, args.data());
  }
  if (argc >= 2 && argv[1][0] != '-') {
    static const std::set<std::string> known = {"launch", "train",  "eval",     "plot", "record",
                                                "replay", "rederive", "view", "pictures"};
    if (!known.count(argv[1])) {
      std::fprintf(stderr, "firl: unknown command '%s' (expected launch, train, eval, plot, record, replay, rederive, view or pictures; "
                   "see firl --help)\n", argv[1]);
      return 2;
    }
  }
  CLI::App cli{"firl: Field-Informed Reinforcement Learning swarms over DDS"};
  cli.require_subcommand(1);

  auto* launch_cmd = cli.add_subcommand("launch", "start coordinator, learner and agents on this machine");
  std::string launch_file, launch_out;
  launch_cmd->add_option("file", launch_file, "YAML config (its launch: section says what to start)")
      ->required()
      ->check(CLI::ExistingFile);
  launch_cmd->add_option("--out", launch_out, "run folder (default: launch.out of the config)");

  auto* train = cli.add_subcommand("train", "train a policy; writes a run folder");
  std::string t_config, t_out = "runs/train", t_method, t_mode = "processes";
  int64_t t_episodes = -1, t_seed = -1;
  bool t_resume = false;
  train->add_option("--config", t_config, "YAML config (default: the shipped launch/firl.yaml)")->check(CLI::ExistingFile);
  train->add_option("--out", t_out, "run folder")->capture_default_str();
  train->add_option("--method", t_method, "firl | gnn | mlp (default: the config's)")
      ->check(CLI::IsMember({"firl", "gnn", "mlp"}));
  train->add_option("--mode", t_mode, "processes (one firl-agent each) | inproc (agents inside the coordinator)")
      ->check(CLI::IsMember({"processes", "inproc"}))
      ->capture_default_str();
  train->add_option("--episodes", t_episodes, "training episodes")->check(CLI::PositiveNumber);
  train->add_option("--seed", t_seed, "seed (placement, phenomena, exploration, network init)")->check(CLI::NonNegativeNumber);
  train->add_flag("--resume", t_resume, "continue the run folder's training from its checkpoint");
  std::string t_pictures;
  train->add_option("--pictures", t_pictures, "rounds to draw of the last episode, e.g. 0,50,199 (plus a GIF)");

  auto* eval = cli.add_subcommand("eval", "evaluate policies on test scenarios; writes a report");
  std::vector<std::string> e_policies, e_scenarios;
  std::string e_out = "runs/eval", e_mode = "inproc", e_config;
  uint32_t e_runs = 64, e_first = 1000;
  int64_t e_seed = -1;
  eval->add_option("--policy", e_policies,
                   "safetensors policy, LABEL=FILE, or 'field-following' (the manual baseline); repeatable")
      ->required();
  eval->add_option("--scenario", e_scenarios, "zone-fixed | two-zones | moving | FILE.yaml; repeatable")->required();
  eval->add_option("--runs", e_runs, "runs per scenario")->check(CLI::PositiveNumber)->capture_default_str();
  eval->add_option("--out", e_out, "report folder")->capture_default_str();
  eval->add_option("--mode", e_mode, "inproc | processes")->check(CLI::IsMember({"processes", "inproc"}))->capture_default_str();
  eval->add_option("--config", e_config, "base YAML config")->check(CLI::ExistingFile);
  eval->add_option("--seed", e_seed, "seed")->check(CLI::NonNegativeNumber);
  eval->add_option("--first-episode", e_first, "episode index of the first run (keeps test placements apart from training)")
      ->capture_default_str();

  uint32_t e_agents = 0;
  eval->add_option("--agents", e_agents,
                   "evaluate with this many agents on a proportionally larger area (same lattice spacing, "
                   "phenomena stretched with the area; e.g. 50 = 5 x 10, 100 = 10 x 10; default: the config's)")
      ->check(CLI::PositiveNumber);
  std::string e_pictures;
  eval->add_option("--pictures", e_pictures, "rounds to draw of each scenario's first run, e.g. 0,50,199 (plus a GIF)");

  auto* plot_cmd = cli.add_subcommand("plot", "redraw the plots of a run folder");
  std::string p_dir;
  plot_cmd->add_option("run_dir", p_dir, "train or eval run folder")->required()->check(CLI::ExistingDirectory);

  CLI11_PARSE(cli, argc, argv);

  launch::on_termination([] {
    g_stop = true;
    if (auto* s = g_supervisor.load()) s->stop();
  });
  try {
    if (*launch_cmd) return cmd_launch(launch_file, launch_out);
    if (*train) return cmd_train(t_config, t_out, t_method, t_mode, t_episodes, t_seed, t_resume, t_pictures);
    if (*eval) return cmd_eval(e_policies, e_scenarios, e_runs, e_out, e_mode, e_config, e_seed, e_first, e_pictures, e_agents);
    if (*plot_cmd) return cmd_plot(p_dir);
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "firl: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
