#include "launch/supervisor.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "launch/process.hpp"
#include "protocol/messages.hpp"
#ifdef FIRL_LEARNER_BLAS
#include "config/config.hpp"
#include "learner/blas.hpp"
#endif

namespace firl::launch {

// fast-discovery-server's own profile: UDP on `address` only. With `-l ADDRESS` alone the server
// still opens sockets on every interface (seen here: one bound to the external 192.0.2.2, three
// to 0.0.0.0); with this file, only on ADDRESS. Its receive buffer is 4 MB, as the clients' (the
// kernel caps it at net.core.rmem_max): with the default 208 KB, 200 clients' start-up burst
// overflowed it (43 218 datagrams dropped).
std::string discovery_server_profile(const std::string& address) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n"
         "<!-- written by firl launch for fast-discovery-server -x: UDP on " + address + " only -->\n"
         "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
         "  <profiles>\n"
         "    <transport_descriptors>\n"
         "      <transport_descriptor>\n"
         "        <transport_id>firl_server_udp</transport_id>\n"
         "        <type>UDPv4</type>\n"
         "        <receiveBufferSize>4194304</receiveBufferSize>\n"
         "        <interfaceWhiteList><address>" + address + "</address></interfaceWhiteList>\n"
         "      </transport_descriptor>\n"
         "    </transport_descriptors>\n"
         "    <participant profile_name=\"firl-discovery-server\" is_default_profile=\"true\">\n"
         "      <rtps>\n"
         "        <useBuiltinTransports>false</useBuiltinTransports>\n"
         "        <userTransports><transport_id>firl_server_udp</transport_id></userTransports>\n"
         "        <builtin><discovery_config><discoveryProtocol>SERVER</discoveryProtocol></discovery_config></builtin>\n"
         "      </rtps>\n"
         "    </participant>\n"
         "  </profiles>\n"
         "</dds>\n";
}

using Clock = std::chrono::steady_clock;

namespace {
void say(const std::string& s) {
  std::fprintf(stderr, "[firl] %s\n", s.c_str());
  std::fflush(stderr);
}
}  // namespace

void clean_shared_memory() {
  // `fastdds shm clean` (fastdds-tools) removes only segments whose owners are gone, not ports.
  if (std::system("command -v fastdds >/dev/null 2>&1 && fastdds shm clean >/dev/null 2>&1") != 0) {
    // Not installed or nothing to clean.
  }
  remove_stale_shm_files();
}

size_t remove_stale_shm_files(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // Every file any process of ours maps (others' maps are unreadable, and their files not ours).
  std::set<std::string> mapped;
  for (const auto& p : fs::directory_iterator("/proc", ec)) {
    const std::string name = p.path().filename();
    if (name.empty() || !std::isdigit(static_cast<unsigned char>(name[0]))) continue;
    std::ifstream maps(p.path() / "maps");
    for (std::string line; std::getline(maps, line);) {
      const size_t at = line.find(dir + "/");
      if (at == std::string::npos) continue;
      std::string path = line.substr(at);
      const size_t del = path.find(" (deleted)");
      if (del != std::string::npos) path.resize(del);
      mapped.insert(path);
    }
  }
  // A port's mutex goes only with its port: a live port's users may hold the mutex unmapped
  // between operations.
  static const std::regex port(R"((sem\.)?(fastrtps_port\d+)(_mutex)?)");
  static const std::regex data_sharing(R"(fast_datasharing_[0-9a-f.]+_[0-9a-f.]+)");
  size_t removed = 0;
  for (const auto& f : fs::directory_iterator(dir, ec)) {
    const std::string name = f.path().filename();
    std::smatch m;
    if (std::regex_match(name, data_sharing)) {
      if (mapped.count(f.path().string())) continue;
    } else {
      if (!std::regex_match(name, m, port) || m[1].matched != m[3].matched) continue;
      const std::string port_file = dir + "/" + m[2].str();
      if (mapped.count(f.path().string()) || mapped.count(port_file)) continue;
    }
    struct stat st {};
    if (::stat(f.path().c_str(), &st) != 0 || st.st_uid != ::geteuid()) continue;
    if (fs::remove(f.path(), ec)) ++removed;
  }
  return removed;
}

Supervisor::Supervisor(SwarmPlan plan) : plan_(std::move(plan)) {
  log_dir_ = plan_.out_dir + "/logs";
  std::filesystem::create_directories(log_dir_);
}

int Supervisor::run(const std::function<void()>& tick) {
  const std::string cfg = plan_.config_file;
  if (const size_t stale = remove_stale_shm_files())
    say("removed " + std::to_string(stale) + " stale Fast DDS shared-memory files from /dev/shm");
  // With DDS-Security, a child's identity: `--identity NAME` on its command line.
  auto identity = [&](std::vector<std::string> a, const std::string& name) {
    if (plan_.security) {
      a.push_back("--identity");
      a.push_back(name);
    }
    return a;
  };
  auto learner_argv = [&](bool resume) {
    std::vector<std::string> a = {plan_.bin_dir + "/firl-learner", "--config", cfg, "--out", plan_.out_dir};
    if (resume) a.push_back("--resume");
    return identity(a, "learner");
  };
  auto agent_argv = [&](uint32_t id) {
    std::vector<std::string> a;
    if (plan_.prefix_agents.empty() || plan_.prefix_agents.count(id)) a = plan_.agent_prefix;
    a.insert(a.end(), {plan_.bin_dir + "/firl-agent", "--config", cfg, "--id", std::to_string(id)});
    if (!plan_.agent_policy.empty()) {
      a.push_back("--agent-policy");
      a.push_back(plan_.agent_policy);
    }
    // Only the learner may publish weights under DDS-Security: agents read an eval policy themselves.
    if (plan_.security && !plan_.policy.empty()) {
      a.push_back("--policy");
      a.push_back(plan_.policy);
    }
    return identity(a, "agent-" + std::to_string(id));
  };
  // The learner's OpenBLAS settings (learner.blas_*) in its environment, so that it starts with
  // them and needs no re-exec of its own (learner/blas.hpp says why that matters).
  std::map<std::string, std::string> learner_env = plan_.env;
#ifdef FIRL_LEARNER_BLAS
  if (plan_.train) {
    try {
      for (const auto& [k, v] : learner::blas_environment(config::load_file(plan_.config_file).learner))
        learner_env.emplace(k, v);
    } catch (const std::exception& e) {
      say(std::string("the learner's OpenBLAS settings: ") + e.what() + " (the learner applies them itself)");
    }
  }
#endif

  // The discovery server before everyone (if asked): clients only find each other through it.
  std::unique_ptr<Child> discovery_server;
  if (!plan_.discovery_server.empty()) {
    discovery_server = std::make_unique<Child>(plan_.discovery_server, plan_.env, log_dir_ + "/discovery_server.log",
                                               "discovery server");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    if (!discovery_server->running()) {
      say("the discovery server exited at once (exit " + std::to_string(discovery_server->status()) + "): see " +
          log_dir_ + "/discovery_server.log");
      return 1;
    }
  }
  // A recorder first (if asked), so it hears the whole run (the coordinator waits for it, below);
  // then the learner (it publishes the initial weights), the agents, and the coordinator.
  std::unique_ptr<Child> recorder;
  if (!plan_.record_file.empty()) {
    recorder = std::make_unique<Child>(
        identity({plan_.bin_dir + "/firl", "record", "--config", cfg, "--out", plan_.record_file}, "recorder"),
        plan_.env, log_dir_ + "/record.log", "recorder");
    // The coordinator waits for it with agent processes (below); otherwise give it a head start.
    if (!plan_.agent_processes || plan_.security) std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  std::unique_ptr<Child> learner;
  uint32_t learner_restarts = 0;
  if (plan_.train) learner = std::make_unique<Child>(learner_argv(plan_.resume), learner_env, log_dir_ + "/learner.log", "learner");
  struct AgentSlot {
    std::unique_ptr<Child> child;
    uint32_t restarts = 0;
    Clock::time_point restart_at{};
    bool waiting = false;
    bool done = false;  // exited 0: told to shut down
  };
  std::vector<AgentSlot> agents(plan_.agent_processes ? plan_.num_agents : 0);
  // Agents start launch.start_batch at a time (0: all at once). Each batch after the first waits
  // until all but a tenth of the agents started so far have linked to the coordinator (logged
  // kLinkedLine), or launch.start_gap_ms has passed: a discovery server that 200 clients join at
  // once can fall behind its input for good (its socket full, tens of thousands of datagrams
  // dropped, no agent linked: bench/HISTORY.md, session 19); joined a batch at a time, it keeps
  // up, and a batch that does not link holds the next back rather than pile onto a server that is
  // behind. The batches need the coordinator, so it starts first then.
  const bool batches = plan_.start_batch > 0 && agents.size() > plan_.start_batch;
  auto agent_log = [&](uint32_t i) { return log_dir_ + "/agent_" + std::to_string(i) + ".log"; };
  std::vector<bool> linked(agents.size(), false);
  // Where each agent's log stood when the agent first started: logs are appended to, and a line
  // of an earlier launch into the same folder must not count.
  std::vector<std::streamoff> log_from(agents.size(), 0);
  auto linked_before = [&](uint32_t to) {
    uint32_t n = 0;
    for (uint32_t i = 0; i < to; ++i) {
      if (!linked[i]) {
        std::ifstream in(agent_log(i));
        in.seekg(log_from[i]);
        std::stringstream text;
        text << in.rdbuf();
        linked[i] = text.str().find(kLinkedLine) != std::string::npos;
      }
      n += linked[i];
    }
    return n;
  };
  // Starts agents from `next_agent` up to the end of its batch (all of them without batches).
  // The supervisor's loop below calls it while it also restarts crashed processes and reports
  // progress: the next batch goes once all but a tenth of those before have linked, or
  // launch.start_gap_ms after the batch before.
  uint32_t next_agent = 0;
  Clock::time_point batch_at{};
  auto start_batch = [&] {
    const uint32_t end = batches ? std::min<uint32_t>(next_agent + plan_.start_batch, agents.size())
                                 : static_cast<uint32_t>(agents.size());
    if (batches && next_agent > 0) {
      char line[160];
      std::snprintf(line, sizeof line, "starting agents %u-%u: %u of the %u before have linked, %.1f s after the last batch",
                    next_agent, end - 1, linked_before(next_agent), next_agent,
                    std::chrono::duration<double>(Clock::now() - batch_at).count());
      say(line);
    }
    for (; next_agent < end; ++next_agent) {
      std::error_code ec;
      const auto size = std::filesystem::file_size(agent_log(next_agent), ec);
      log_from[next_agent] = ec ? 0 : static_cast<std::streamoff>(size);
      agents[next_agent].child = std::make_unique<Child>(agent_argv(next_agent), plan_.env, agent_log(next_agent),
                                                         "agent " + std::to_string(next_agent));
    }
    batch_at = Clock::now();
  };
  auto next_batch_due = [&] {  // for a batch after the first
    const bool gap_over =
        Clock::now() >= batch_at + std::chrono::microseconds(static_cast<int64_t>(plan_.start_gap_ms * 1000));
    return gap_over || linked_before(next_agent) >= next_agent - next_agent / 10;
  };
  if (!batches) start_batch();
  std::vector<std::string> ca = {plan_.bin_dir + "/firl-coordinator", "--config", cfg, "--mode",
                                 plan_.train ? "train" : "eval", "--out", plan_.out_dir};
  if (!plan_.agent_processes) ca.push_back("--inproc");
  // The recording starts at round 0: the coordinator waits for the recorder to match every writer.
  // Not under DDS-Security, where Fast DDS 2.9 sometimes leaves a pair of participants unmatched
  // (docs/deploy.md, "Known limits"): there a recorder that missed an agent must not stop the run.
  if (recorder && plan_.agent_processes && !plan_.security) ca.push_back("--wait-recorder");
  if (!plan_.policy.empty()) {
    ca.push_back("--policy");
    ca.push_back(plan_.policy);
  }
  if (!plan_.agent_policy.empty()) {
    ca.push_back("--agent-policy");
    ca.push_back(plan_.agent_policy);
  }
  ca.insert(ca.end(), plan_.coordinator_args.begin(), plan_.coordinator_args.end());
  ca = identity(ca, "coordinator");
  Child coordinator(ca, plan_.env, log_dir_ + "/coordinator.log", "coordinator");
  if (batches) {
    char line[160];
    std::snprintf(line, sizeof line,
                  "starting %zu agents %u at a time: a batch once all but a tenth of those before have linked, "
                  "or %.0f s after the last",
                  agents.size(), plan_.start_batch, plan_.start_gap_ms / 1000.0);
    say(line);
    start_batch();
  }
  uint32_t coordinator_restarts = 0;
  std::vector<std::string> resume_ca = ca;
  resume_ca.push_back("--resume");

  int rc = 0;
  bool failed = false;
  bool server_gone = false;
  while (true) {
    if (tick) tick();
    // Matches made stay; participants that start after this (restarts) find no one.
    if (discovery_server && !server_gone && !discovery_server->running()) {
      server_gone = true;
      say("the discovery server exited (exit " + std::to_string(discovery_server->status()) +
          "): restarted processes will not discover the others; see " + log_dir_ + "/discovery_server.log");
    }
    if (failed) {
      say("stopping every process");
      rc = 1;
      break;
    }
    if (stop_) {
      say("stopping every process");
      rc = 130;
      break;
    }
    if (!coordinator.running() && coordinator.term_signal() != 0 && coordinator_restarts < plan_.max_restarts) {
      // Killed (not an error it reported): agents and learner wait for it; it continues the
      // run folder, replaying the episode it died in.
      say("the coordinator was killed (signal " + std::to_string(coordinator.term_signal()) +
          "); restarting it with --resume (agents and learner keep running)");
      coordinator = Child(resume_ca, plan_.env, log_dir_ + "/coordinator.log", "coordinator");
      ++coordinator_restarts;
      ++restarts_;
      continue;
    }
    if (!coordinator.running()) {
      rc = coordinator.status();
      if (rc != 0) say("the coordinator failed (exit " + std::to_string(rc) + "): see " + log_dir_ + "/coordinator.log");
      break;
    }
    // Restart crashed agents with back-off; they rejoin and get the newest weights.
    for (uint32_t i = 0; i < agents.size(); ++i) {
      AgentSlot& s = agents[i];
      if (s.done || !s.child) continue;  // exited 0, or its batch has not started yet
      if (!s.waiting && !s.child->running()) {
        if (s.child->status() == 0) {
          s.done = true;
          continue;
        }
        if (s.restarts >= plan_.max_restarts) {
          say("agent " + std::to_string(i) + " crashed " + std::to_string(s.restarts + 1) + " times: giving up");
          failed = true;
          break;
        }
        const double backoff = std::min(8.0, 0.5 * (1u << std::min(s.restarts, 4u)));
        say("agent " + std::to_string(i) + " exited (status " + std::to_string(s.child->status()) +
            "); restarting in " + std::to_string(backoff).substr(0, 3) + " s");
        s.waiting = true;
        s.restart_at = Clock::now() + std::chrono::milliseconds(static_cast<int>(backoff * 1000));
      }
      if (s.waiting && Clock::now() >= s.restart_at) {
        s.child = std::make_unique<Child>(agent_argv(i), plan_.env, agent_log(i), "agent " + std::to_string(i));
        s.waiting = false;
        ++s.restarts;
        ++restarts_;
      }
    }
    // The next batch, after the crash scan: a crash is reported before the batch it may hold up.
    if (!failed && next_agent < agents.size() && next_batch_due()) start_batch();
    if (learner && !learner->running() && learner->status() != 0) {
      if (learner_restarts >= plan_.max_restarts) {
        say("the learner crashed too often: giving up");
        failed = true;
      } else {
        say("the learner exited (status " + std::to_string(learner->status()) +
            "); restarting it from its checkpoint (the coordinator plays the unfinished episode again)");
        learner = std::make_unique<Child>(learner_argv(true), learner_env, log_dir_ + "/learner.log", "learner");
        ++learner_restarts;
        ++restarts_;
      }
    }
    // Batches still to start: look at the agents' logs more often.
    std::this_thread::sleep_for(std::chrono::milliseconds(next_agent < agents.size() ? 50 : 200));
  }
  if (tick) tick();
  // The coordinator's shutdown message ends agents and learner; give them time to save.
  if (rc == 0) {
    if (learner && !learner->wait(std::chrono::seconds(120))) say("the learner did not exit: stopping it");
    for (auto& s : agents)
      if (s.child) s.child->wait(std::chrono::seconds(10));
  }
  coordinator.stop(std::chrono::seconds(5));
  if (learner) {
    learner->stop(std::chrono::seconds(30));
    if (rc == 0 && learner->status() != 0) {
      say("the learner failed (exit " + std::to_string(learner->status()) + "): see " + log_dir_ + "/learner.log");
      failed = true;
    }
  }
  std::vector<Child*> left;
  for (auto& s : agents)
    if (s.child) left.push_back(s.child.get());
  stop_all(left, std::chrono::seconds(5));
  if (recorder) {
    recorder->stop(std::chrono::seconds(10));  // SIGTERM: it closes the file with its summary
    say("recording: " + plan_.record_file + " (see " + log_dir_ + "/record.log)");
  }
  if (discovery_server) discovery_server->stop(std::chrono::seconds(5));
  clean_shared_memory();
  if (rc == 0 && failed) rc = 1;
  return rc;
}

}  // namespace firl::launch
