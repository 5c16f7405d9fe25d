// SIGINT/SIGTERM handling for firl's processes: call on_termination() first thing in main, before
// any thread starts (DDS creates threads); the signals are then delivered to one watcher thread,
// which calls the given stop function (an atomic flag plus a condition variable in the app).
#pragma once

#include <functional>

namespace firl::launch {

// Blocks SIGINT, SIGTERM and SIGHUP in this thread (and so in every thread it starts later) and
// starts a thread that calls `stop` each time one arrives. The second signal of the same kind
// while stopping exits at once with status 130.
void on_termination(std::function<void()> stop);

}  // namespace firl::launch
