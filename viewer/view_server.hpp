// The web side of `firl view`: an HTTP/1.1 server (cpp-httplib, Debian's libcpp-httplib-dev)
// serving the page, one JSON frame, and a stream of frames as server-sent events.
//   GET /            the page (viewer/page/index.html, embedded at build time)
//   GET /state.json  the current frame
//   GET /events      text/event-stream: a frame whenever the state changed (at most
//                    max_rate_hz), a comment line every second otherwise (keep-alive)
//   GET /healthz     "ok"
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "viewer/view_state.hpp"

namespace firl::viewer {

// The page, as embedded by the build (viewer/page/index.html).
const std::string& page_html();

class ViewServer {
 public:
  ViewServer(ViewState& state, double max_rate_hz = 10.0);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  // Binds addr:port (port 0: any free port). Returns the bound port. Throws std::runtime_error.
  int bind(const std::string& addr, int port);
  // Serves until stop(). Call bind() first.
  void serve();
  // Thread-safe; ends serve() and every open event stream.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace firl::viewer
