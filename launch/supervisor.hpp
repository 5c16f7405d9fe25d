// Starts and supervises one swarm on this machine: the learner (when training), N firl-agent
// processes (unless the agents run in-process) and the coordinator, each with its log file in
// the run folder. An agent that crashes is restarted with back-off and rejoins; a crashed learner
// restarts from its checkpoint; a coordinator killed by a signal restarts with --resume (it
// replays the episode it died in, the others wait for it meanwhile). stop() (Ctrl-C, SIGTERM) stops every child; run() returns
// non-zero if something failed. Children are tracked and stopped by pid, never by name.
// With DDS-Security every child authenticates as its own identity: coordinator, learner,
// agent-<id>, recorder (the folders of scripts/make_security.sh).
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace firl::launch {

// fast-discovery-server's profile (its -x file) for a server on `address` only (supervisor.cpp).
std::string discovery_server_profile(const std::string& address);

struct SwarmPlan {
  std::string bin_dir;                    // where firl-agent, firl-coordinator, firl-learner are
  std::string config_file;                // the config every process reads
  std::string out_dir;                    // run folder (logs/ go here)
  bool train = true;                      // start a learner, coordinator in train mode
  bool agent_processes = true;            // false: the coordinator hosts the agents (--inproc)
  uint32_t num_agents = 25;
  uint32_t max_restarts = 5;              // per agent, and for the learner and the coordinator
  uint32_t start_batch = 0;               // agents started at once (0: all); the next batch when
  double start_gap_ms = 30000.0;          // those linked, or start_gap_ms after (config::LaunchConfig)
  std::string policy;                     // eval: policy file for the coordinator to hand out
  std::string agent_policy;               // eval: override agent.policy (e.g. field-following)
  std::vector<std::string> coordinator_args;  // extra arguments (--episodes, --first-episode ...)
  bool resume = false;                    // the learner resumes from its checkpoint
  std::string record_file;                // non-empty: `firl record --out` this file for the whole run
  std::vector<std::string> discovery_server;  // non-empty: this command (fast-discovery-server ...)
                                              // starts first and stops last
  std::map<std::string, std::string> env; // extra environment for every child
  std::vector<std::string> agent_prefix;  // agents start under this command (launch.agent_prefix, resolved)
  std::set<uint32_t> prefix_agents;       // the agents that do; empty: all
  bool security = false;                  // DDS-Security: each child gets its identity (--identity), and
                                          // in eval the agents get the policy file (only the learner
                                          // may publish weights)
};

class Supervisor {
 public:
  explicit Supervisor(SwarmPlan plan);
  // Runs until the coordinator ends (or stop()); `tick` is called about every 200 ms.
  // Returns 0 when the coordinator finished its episodes and nothing failed beyond repair.
  int run(const std::function<void()>& tick = nullptr);
  void stop() { stop_ = true; }
  // Restarts performed so far (agents, learner and coordinator).
  uint32_t restarts() const { return restarts_; }
  const std::string& log_dir() const { return log_dir_; }

 private:
  SwarmPlan plan_;
  std::string log_dir_;
  std::atomic<bool> stop_{false};
  uint32_t restarts_ = 0;
};

// Removes Fast DDS shared-memory files no live process uses (left by SIGKILLed children).
void clean_shared_memory();

// Removes, from `dir` (/dev/shm), Fast DDS shared-memory port files (`fastrtps_portN`) and their
// mutexes (`sem.fastrtps_portN_mutex`), and data-sharing segments (`fast_datasharing_*`), that
// this user owns and no process maps (/proc/*/maps). `fastdds shm clean` leaves them; a port
// whose mutex a SIGKILLed process held stays locked, and the next process of the same domain and
// participant index that opens it dies after a timeout ("Interprocess mutex timeout when
// locking", seen at N = 100 and 200); a data-sharing segment's owner maps it for its whole life.
// Returns the files removed.
size_t remove_stale_shm_files(const std::string& dir = "/dev/shm");

}  // namespace firl::launch
