#include "launch/process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace firl::launch {

Child::Child(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env,
             const std::string& log_path, const std::string& name)
    : name_(name.empty() ? (argv.empty() ? "" : argv[0]) : name) {
  if (argv.empty()) throw std::runtime_error("Child: empty command line");
  // Build argv and the environment before fork: nothing allocates in the child.
  std::vector<std::string> envs;
  for (char** e = environ; *e != nullptr; ++e) {
    std::string kv(*e);
    const std::string key = kv.substr(0, kv.find('='));
    if (!env.count(key)) envs.push_back(kv);
  }
  for (const auto& [k, v] : env) envs.push_back(k + "=" + v);
  std::vector<char*> cargv, cenv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  for (const auto& e : envs) cenv.push_back(const_cast<char*>(e.c_str()));
  cenv.push_back(nullptr);
  int fd = -1;
  if (!log_path.empty()) {
    fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot open log file " + log_path + ": " + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  pid_t pid = ::fork();
  if (pid < 0) {
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("fork failed for " + argv[0] + ": " + std::strerror(errno));
  }
  if (pid == 0) {
    // Child: own process group so a terminal's Ctrl-C reaches it only through the parent; and a
    // SIGTERM when the parent dies (even by SIGKILL), so no swarm is left behind. (The signal
    // follows the forking thread: children are started from the main thread.)
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(128 + SIGTERM);  // the parent died before prctl
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
    }
    int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);
    ::execve(cargv[0], cargv.data(), cenv.data());
    const char msg[] = "exec failed\n";
    (void)!::write(STDERR_FILENO, msg, sizeof(msg) - 1);
    ::_exit(127);
  }
  if (fd >= 0) ::close(fd);
  pid_ = pid;
}

Child::~Child() {
  if (pid_ > 0) stop(std::chrono::seconds(3));
}

Child::Child(Child&& o) noexcept
    : pid_(o.pid_), status_(o.status_), term_signal_(o.term_signal_), name_(std::move(o.name_)) {
  o.pid_ = -1;
}

Child& Child::operator=(Child&& o) noexcept {
  if (this != &o) {
    if (pid_ > 0) stop(std::chrono::seconds(3));
    pid_ = o.pid_;
    status_ = o.status_;
    term_signal_ = o.term_signal_;
    name_ = std::move(o.name_);
    o.pid_ = -1;
  }
  return *this;
}

bool Child::running() {
  if (pid_ <= 0) return false;
  int st = 0;
  pid_t r = ::waitpid(pid_, &st, WNOHANG);
  if (r == 0) return true;
  if (r == pid_) {
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    term_signal_ = WIFSIGNALED(st) ? WTERMSIG(st) : 0;
  }
  pid_ = -1;
  return false;
}

bool Child::wait(std::chrono::duration<double> timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// To the child's process group (the child made its own, setpgid at start), so that what it
// forked gets the signal too (an agent under a launch prefix that runs it rather than exec'ing
// it: time, strace -f); to the child alone before it has made its group.
void Child::signal(int sig) {
  if (pid_ > 0 && running() && ::kill(-pid_, sig) != 0) ::kill(pid_, sig);
}

int Child::stop(std::chrono::duration<double> grace) {
  if (pid_ <= 0) return status_;
  signal(SIGTERM);
  if (!wait(grace)) {
    signal(SIGKILL);
    wait(std::chrono::seconds(5));
  }
  return status_;
}

void stop_all(const std::vector<Child*>& children, std::chrono::duration<double> grace) {
  for (Child* c : children) c->signal(SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  for (Child* c : children) {
    const auto left = deadline - std::chrono::steady_clock::now();
    c->wait(std::max<std::chrono::duration<double>>(left, std::chrono::seconds(0)));
  }
  for (Child* c : children) c->signal(SIGKILL);
  for (Child* c : children) c->wait(std::chrono::seconds(5));
}

std::string self_dir() {
  char buf[4096];
  ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  std::string s(buf, static_cast<size_t>(n));
  return s.substr(0, s.find_last_of('/'));
}

}  // namespace firl::launch
