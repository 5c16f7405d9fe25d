#include "viewer/commands.hpp"

#include <filesystem>
#include <CLI/CLI.hpp>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include "config/config.hpp"
#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "launch/signals.hpp"
#include "viewer/pictures.hpp"
#include "viewer/view_server.hpp"
#include "viewer/view_state.hpp"

namespace firl::viewer {

int view_main(int argc, char** argv) {
  CLI::App cli{"firl view: the swarm live in the browser (a local page fed by the swarm's DDS topics)"};
  cli.name(argc > 0 ? argv[0] : "firl view");
  std::string config_path, bind_addr = "127.0.0.1", port_file, identity;
  std::vector<std::string> scenarios;
  int64_t domain = -1, seed = -1;
  int port = 8080;
  cli.add_option("--config", config_path, "YAML config of the swarm (world size, phenomena, seed)")
      ->check(CLI::ExistingFile);
  cli.add_option("--scenario", scenarios, "YAML files overlaid on the config, in order")->check(CLI::ExistingFile);
  cli.add_option("--domain", domain, "DDS domain id (FIRL_DOMAIN overrides)")->check(CLI::Range(0, 232));
  cli.add_option("--port", port, "HTTP port (0: any free port)")->check(CLI::Range(0, 65535))->capture_default_str();
  cli.add_option("--bind", bind_addr, "address to listen on")->capture_default_str();
  cli.add_option("--seed", seed, "the run's seed until an episode-start control says it")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--port-file", port_file, "write the bound port to this file once listening");
  cli.add_option("--identity", identity, "DDS-Security identity (default: viewer)");
  CLI11_PARSE(cli, argc, argv);

  std::atomic<bool> stop{false};
  ViewServer* server_ptr = nullptr;
  std::mutex mu;
  firl::launch::on_termination([&] {
    stop = true;
    std::lock_guard<std::mutex> lk(mu);
    if (server_ptr) server_ptr->stop();
  });
  try {
    config::Config cfg = config_path.empty() ? config::Config{} : config::load_file(config_path);
    for (const auto& s : scenarios) config::overlay_file(cfg, s);
    if (domain >= 0) cfg.dds.domain = static_cast<uint32_t>(domain);
    if (seed >= 0) cfg.seed = static_cast<uint64_t>(seed);
    if (!identity.empty()) cfg.dds.security.identity = identity;
    ViewState state(cfg);

    dds::Participant participant(cfg.dds, "firl-view", "viewer");
    // Exports and perceptions: one partition (or topic, dds.scope_by) per agent.
    const bool by_topic = config::per_agent_topics(cfg.dds);
    const uint32_t n = cfg.world.num_agents();
    dds::AllAgentsReader<Export> exports(participant, by_topic, n, dds::kAllExports,
                                         [&](Export&& m) { state.on_export(m); });
    dds::Reader<Decision> decisions(participant, nullptr, [&](Decision&& m) { state.on_decision(m); });
    dds::Reader<GraphStep> graph(participant, nullptr, [&](GraphStep&& m) { state.on_graph_step(m); });
    dds::Reader<Control> control(participant, nullptr, [&](Control&& m) { state.on_control(m); });
    dds::Reader<Status> status(participant, nullptr, [&](Status&& m) { state.on_status(m); });
    dds::AllAgentsReader<Perception> perceptions(participant, by_topic, n, "firl/agent/*",
                                                 [&](Perception&& m) { state.on_perception(m); });

    ViewServer server(state);
    const int bound = server.bind(bind_addr, port);
    {
      std::lock_guard<std::mutex> lk(mu);
      server_ptr = &server;
    }
    if (stop) server.stop();
    std::printf("view: http://%s:%d/ (DDS domain %u, %u agents expected)\n", bind_addr.c_str(), bound,
                participant.domain(), state.expected_agents());
    std::fflush(stdout);
    if (!port_file.empty()) {
      const std::string tmp = port_file + ".tmp";
      std::ofstream(tmp) << bound << "\n";
      std::rename(tmp.c_str(), port_file.c_str());
    }
    server.serve();
    {
      std::lock_guard<std::mutex> lk(mu);
      server_ptr = nullptr;
    }
    std::printf("view: stopped\n");
    return 0;
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "firl view: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl view: error: %s\n", e.what());
    return 1;
  }
}

int pictures_main(int argc, char** argv) {
  CLI::App cli{"firl pictures: pictures of chosen rounds of an episode (SVG, PNG) and its animation (GIF)"};
  cli.name(argc > 0 ? argv[0] : "firl pictures");
  std::string run_dir, config_path, out_dir, rounds_arg;
  int64_t episode = 0;
  bool gif = false, png = false;
  uint32_t every = 1;
  int size = 800;
  cli.add_option("run_dir", run_dir, "run folder with trace.csv (firl-coordinator --trace) and config.yaml")
      ->required()
      ->check(CLI::ExistingDirectory);
  cli.add_option("--episode", episode, "episode to draw")->check(CLI::NonNegativeNumber)->capture_default_str();
  cli.add_option("--rounds", rounds_arg, "comma-separated rounds (default: first, middle, last)");
  cli.add_flag("--gif", gif, "also an animated GIF of the whole episode (gnuplot)");
  cli.add_flag("--png", png, "also PNG of each picture (rsvg-convert)");
  cli.add_option("--every", every, "GIF: every k-th round")->check(CLI::PositiveNumber)->capture_default_str();
  cli.add_option("--size", size, "picture size in pixels")->check(CLI::Range(100, 4000))->capture_default_str();
  cli.add_option("--config", config_path, "config of the run (default: RUN_DIR/config.yaml)")
      ->check(CLI::ExistingFile);
  cli.add_option("--out", out_dir, "output folder (default: RUN_DIR/pictures)");
  CLI11_PARSE(cli, argc, argv);
  try {
    PictureOptions opt;
    opt.episode = static_cast<uint32_t>(episode);
    opt.gif = gif;
    opt.png = png;
    opt.gif_every = every;
    opt.size_px = size;
    opt.out_dir = out_dir.empty() ? run_dir + "/pictures" : out_dir;
    if (!rounds_arg.empty()) {
      std::istringstream in(rounds_arg);
      for (std::string t; std::getline(in, t, ',');) {
        size_t used = 0;
        unsigned long v = 0;
        try {
          v = std::stoul(t, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != t.size()) {
          std::fprintf(stderr, "%s: --rounds: expected comma-separated round numbers, got '%s'\n", cli.get_name().c_str(),
                       rounds_arg.c_str());
          return 2;
        }
        opt.rounds.push_back(static_cast<uint32_t>(v));
      }
    }
    std::string cfg_file = config_path;
    if (cfg_file.empty() && std::ifstream(run_dir + "/config.yaml")) cfg_file = run_dir + "/config.yaml";
    const config::Config cfg = cfg_file.empty() ? config::Config{} : config::load_file(cfg_file);
    if (cfg_file.empty()) std::fprintf(stderr, "%s: no config.yaml in %s: using the defaults\n", cli.get_name().c_str(), run_dir.c_str());
    // The coordinator's --trace writes trace.csv (its first columns: episode,round,id,x,y,zeta).
    const std::string trace = std::filesystem::exists(run_dir + "/trace.csv") ? run_dir + "/trace.csv"
                                                                               : run_dir + "/positions.csv";
    const auto rows = read_positions_csv(trace);
    const PictureResult res = write_episode_pictures(cfg, rows, opt);
    for (const auto& f : res.svg) std::printf("svg: %s\n", f.c_str());
    for (const auto& f : res.png) std::printf("png: %s\n", f.c_str());
    if (!res.gif.empty()) std::printf("gif: %s\n", res.gif.c_str());
    for (const auto& n : res.notes) std::printf("note: %s\n", n.c_str());
    return 0;
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "%s: %s\n", cli.get_name().c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", cli.get_name().c_str(), e.what());
    return 1;
  }
}

}  // namespace firl::viewer
