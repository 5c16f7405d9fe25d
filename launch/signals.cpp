#include "launch/signals.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <thread>

namespace firl::launch {

namespace {
int g_pipe[2] = {-1, -1};

// Runs on whichever thread the kernel picked: only hands the signal to the watcher thread.
// (Blocking the signals in main is not enough: libraries start threads before main, e.g.
// OpenBLAS's pool under libtorch, and a signal delivered to one of those would kill the process
// with its default action.)
void forward(int sig) {
  const int saved = errno;
  const char c = static_cast<char>(sig);
  [[maybe_unused]] ssize_t n = ::write(g_pipe[1], &c, 1);
  errno = saved;
}
}  // namespace

void on_termination(std::function<void()> stop) {
  if (g_pipe[0] < 0 && ::pipe2(g_pipe, O_CLOEXEC) != 0) return;
  struct sigaction sa = {};
  sa.sa_handler = forward;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
  std::thread([stop = std::move(stop)]() mutable {
    int count = 0;
    while (true) {
      char c = 0;
      const ssize_t n = ::read(g_pipe[0], &c, 1);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return;
      if (++count >= 3) _exit(130);  // a user insisting
      stop();
    }
  }).detach();
}

}  // namespace firl::launch
