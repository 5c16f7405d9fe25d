// SIGINT/SIGTERM/SIGHUP handling for firl's processes: call on_termination() first thing in main.
// A handler on whichever thread receives the signal passes it through a pipe to one watcher
// thread, which calls the given stop function (an atomic flag plus a condition variable in the app).
#pragma once

#include <functional>

namespace firl::launch {

// Installs the handlers and starts the thread that calls `stop` each time one of the signals
// arrives. The third signal exits at once with status 130 (a user insisting).
void on_termination(std::function<void()> stop);

}  // namespace firl::launch
