#include "launch/signals.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <thread>

namespace firl::launch {

void on_termination(std::function<void()> stop) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set, stop = std::move(stop)]() mutable {
    int count = 0;
    while (true) {
      int sig = 0;
      if (sigwait(&set, &sig) != 0) continue;
      if (++count >= 3) _exit(130);  // a user insisting
      stop();
    }
  }).detach();
}

}  // namespace firl::launch
