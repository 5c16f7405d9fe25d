#include "viewer/view_server.hpp"

#include <httplib.h>

#include <chrono>
#include <stdexcept>
#include <thread>

namespace firl::viewer {

struct ViewServer::Impl {
  ViewState& state;
  double max_rate_hz;
  httplib::Server server;
  std::atomic<bool> stopping{false};
  std::atomic<int> streams{0};

  Impl(ViewState& s, double hz) : state(s), max_rate_hz(hz) {}
};

ViewServer::ViewServer(ViewState& state, double max_rate_hz)
    : impl_(std::make_unique<Impl>(state, max_rate_hz)) {
  Impl* im = impl_.get();
  auto& srv = im->server;
  srv.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(page_html(), "text/html; charset=utf-8");
  });
  srv.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  srv.Get("/healthz", [](const httplib::Request&, httplib::Response& res) { res.set_content("ok\n", "text/plain"); });
  srv.Get("/state.json", [im](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(im->state.snapshot().dump(), "application/json");
  });
  srv.Get("/events", [im](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Accel-Buffering", "no");
    ++im->streams;
    // Per stream: the last version sent (max: nothing sent yet) and when.
    auto last = std::make_shared<uint64_t>(UINT64_MAX);
    auto sent_at = std::make_shared<std::chrono::steady_clock::time_point>();
    res.set_chunked_content_provider(
        "text/event-stream",
        [im, last, sent_at](size_t, httplib::DataSink& sink) {
          using Clock = std::chrono::steady_clock;
          const auto period = std::chrono::duration<double>(1.0 / std::max(0.1, im->max_rate_hz));
          const auto t0 = Clock::now();
          while (!im->stopping) {
            const uint64_t v = im->state.version();
            if (v != *last && Clock::now() - *sent_at >= period) {
              const std::string frame = "data: " + im->state.snapshot().dump() + "\n\n";
              *last = v;
              *sent_at = Clock::now();
              return sink.write(frame.data(), frame.size());
            }
            if (Clock::now() - t0 > std::chrono::seconds(1)) {
              static const char ka[] = ": keep-alive\n\n";
              return sink.write(ka, sizeof(ka) - 1);
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          }
          sink.done();
          return true;
        },
        [im](bool) { --im->streams; });
  });
}

ViewServer::~ViewServer() { stop(); }

int ViewServer::bind(const std::string& addr, int port) {
  auto& srv = impl_->server;
  int bound = -1;
  if (port == 0) {
    bound = srv.bind_to_any_port(addr.c_str());
  } else if (srv.bind_to_port(addr.c_str(), port)) {
    bound = port;
  }
  if (bound <= 0) throw std::runtime_error("cannot listen on " + addr + ":" + std::to_string(port));
  return bound;
}

void ViewServer::serve() {
  if (!impl_->stopping) impl_->server.listen_after_bind();
}

void ViewServer::stop() {
  impl_->stopping = true;
  impl_->server.stop();
}

}  // namespace firl::viewer
