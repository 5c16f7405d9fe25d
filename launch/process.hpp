// Child processes for `firl launch` and for the multi-process tests: start a program with
// arguments, extra environment and its output in a log file; stop it by pid (SIGTERM, then
// SIGKILL after a grace period); never by name.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace firl::launch {

class Child {
 public:
  Child() = default;
  // Starts `argv[0]` (a path) with the given arguments. Output (stdout and stderr) goes to
  // `log_path` (appended) or is inherited when empty. Throws std::runtime_error if it cannot start.
  Child(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
        const std::string& log_path, const std::string& name = "");
  ~Child();  // stops the process if still running
  Child(Child&& o) noexcept;
  Child& operator=(Child&& o) noexcept;
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& name() const { return name_; }
  // True while the process runs (reaps it when it has ended).
  bool running();
  // Exit status: the exit code, or 128 + signal; -1 while running or never started.
  int status() const { return status_; }
  // The signal that ended the process (e.g. SIGKILL), or 0 when it exited by itself or still runs.
  int term_signal() const { return term_signal_; }
  // Waits up to `timeout` for the process to end. Returns true if it ended.
  bool wait(std::chrono::duration<double> timeout);
  // Sends a signal if running.
  void signal(int sig);
  // SIGTERM, wait `grace`, then SIGKILL. Returns the exit status.
  int stop(std::chrono::duration<double> grace = std::chrono::seconds(5));

 private:
  pid_t pid_ = -1;
  int status_ = -1;
  int term_signal_ = 0;
  std::string name_;
};

// Stops many children at once: SIGTERM to all, then one shared `grace` for all of them, then
// SIGKILL to those left. (Child::stop one after another takes up to `grace` per child: minutes
// for a swarm of hundreds on a loaded machine.)
void stop_all(const std::vector<Child*>& children, std::chrono::duration<double> grace = std::chrono::seconds(5));

// Directory of the running executable (for finding sibling binaries in <build>/bin).
std::string self_dir();

}  // namespace firl::launch
