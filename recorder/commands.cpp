#include "recorder/commands.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <thread>

#include "config/config.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "launch/signals.hpp"
#include "recorder/dds_bridge.hpp"
#include "recorder/mcap_reader.hpp"
#include "recorder/recorder.hpp"
#include "recorder/rederive.hpp"

namespace firl::recorder {

namespace {

using Clock = std::chrono::steady_clock;

config::Config load_config(const std::string& path, int64_t domain, const std::string& identity) {
  config::Config cfg = path.empty() ? config::Config{} : config::load_file(path);
  if (domain >= 0) cfg.dds.domain = static_cast<uint32_t>(domain);
  if (!identity.empty()) cfg.dds.security.identity = identity;
  return cfg;
}

// The stop flag of the replay loop, set from the signal watcher thread.
struct StopFlag {
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::condition_variable cv;
  void set() {
    stop = true;
    cv.notify_all();
  }
  // Sleeps until `t` or a stop. Returns false when stopped.
  bool sleep_until(Clock::time_point t) {
    std::unique_lock<std::mutex> lk(mu);
    cv.wait_until(lk, t, [&] { return stop.load(); });
    return !stop;
  }
};

}  // namespace

// ---------------------------------------------------------------- record

int record_main(int argc, char** argv) {
  CLI::App cli{"firl record: record the swarm's DDS topics into an MCAP file"};
  std::string out, config_path, compression = "zstd", identity;
  std::vector<std::string> topics;
  int64_t domain = -1;
  double duration = 0.0, chunk_seconds = 1.0;
  size_t chunk_bytes = 1 << 20;
  bool quiet = false;
  cli.add_option("--out", out, "MCAP file to write")->required();
  cli.add_option("--topics", topics, "topics to record (e.g. perception export decision); default: all");
  cli.add_option("--domain", domain, "DDS domain id (FIRL_DOMAIN overrides)")->check(CLI::Range(0, 232));
  cli.add_option("--duration", duration, "stop after this many seconds (default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--config", config_path, "YAML config (DDS profile and domain)")->check(CLI::ExistingFile);
  cli.add_option("--compression", compression, "chunk compression")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}))
      ->capture_default_str();
  cli.add_option("--chunk-bytes", chunk_bytes, "close a chunk at this many bytes")->capture_default_str();
  cli.add_option("--chunk-seconds", chunk_seconds, "close a chunk when its first message is this old")
      ->capture_default_str();
  cli.add_flag("--quiet", quiet, "no progress lines");
  cli.add_option("--identity", identity, "DDS-Security identity (default: recorder)");

  // Static: the signal watcher thread outlives this function.
  static std::atomic<Recorder*> app{nullptr};
  static std::atomic<bool> stop_requested{false};
  // Before any thread starts (CLI11 starts none; DDS does).
  launch::on_termination([] {
    stop_requested = true;
    if (Recorder* r = app.load()) r->stop();
  });
  CLI11_PARSE(cli, argc, argv);
  try {
    RecorderOptions opt;
    opt.config = load_config(config_path, domain, identity);
    opt.out = out;
    opt.topics = topics;
    opt.duration_s = duration;
    opt.writer.compression = parse_compression(compression);
    opt.writer.chunk_bytes = chunk_bytes;
    opt.writer.chunk_seconds = chunk_seconds;
    opt.quiet = quiet;
    Recorder rec(std::move(opt));
    app = &rec;
    if (stop_requested) rec.stop();
    const int rc = rec.run();
    app = nullptr;
    return rc;
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "firl record: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "firl record: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl record: error: %s\n", e.what());
    return 1;
  }
}

// ---------------------------------------------------------------- replay

int replay_main(int argc, char** argv) {
  CLI::App cli{"firl replay: republish an MCAP recording on DDS with its original timing"};
  std::string file, config_path, identity;
  std::vector<std::string> topics;
  double rate = 1.0, start_s = 0.0, wait_timeout = 10.0, discovery_s = 1.0;
  bool loop = false, quiet = false;
  int64_t domain = -1;
  int wait_readers = 0;
  cli.add_option("file", file, "MCAP file")->required()->check(CLI::ExistingFile);
  cli.add_option("--rate", rate, "speed factor (2: twice as fast; 0: as fast as possible)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cli.add_flag("--loop", loop, "start again at the end, until Ctrl-C");
  cli.add_option("--topics", topics, "topics to replay (default: all recorded)");
  cli.add_option("--start", start_s, "skip the first S seconds of the recording")->check(CLI::NonNegativeNumber);
  cli.add_option("--domain", domain, "DDS domain id (FIRL_DOMAIN overrides)")->check(CLI::Range(0, 232));
  cli.add_option("--config", config_path, "YAML config (DDS profile and domain)")->check(CLI::ExistingFile);
  cli.add_option("--discovery", discovery_s, "seconds to let discovery run before publishing")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cli.add_option("--wait-readers", wait_readers, "before publishing, wait until every writer has N readers")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--wait-timeout", wait_timeout, "give up waiting for readers after S seconds")->capture_default_str();
  cli.add_flag("--quiet", quiet, "no progress");
  cli.add_option("--identity", identity,
                 "DDS-Security identity (default: replay; it needs a grant to publish what it replays)");

  static StopFlag stop;  // static: the signal watcher thread outlives this function
  launch::on_termination([] { stop.set(); });
  CLI11_PARSE(cli, argc, argv);
  try {
    const config::Config cfg = load_config(config_path, domain, identity);
    McapReader rec = McapReader::open(file, ReadMode::kRecover);
    if (!rec.complete())
      std::fprintf(stderr, "firl replay: %s is incomplete (%s); replaying its %zu readable messages\n", file.c_str(),
                   rec.defect().c_str(), rec.message_count());
    std::vector<std::string> wanted;
    for (const auto& t : topics) wanted.push_back(full_topic_name(t));
    std::vector<McapMessage> msgs = rec.messages(wanted);
    if (msgs.empty()) {
      std::fprintf(stderr, "firl replay: nothing to replay in %s\n", file.c_str());
      return 1;
    }
    const uint64_t t_first = msgs.front().log_time;
    const uint64_t t_from = t_first + static_cast<uint64_t>(start_s * 1e9);
    msgs.erase(std::remove_if(msgs.begin(), msgs.end(), [&](const McapMessage& m) { return m.log_time < t_from; }),
               msgs.end());
    if (msgs.empty()) {
      std::fprintf(stderr, "firl replay: nothing after --start %.3f s\n", start_s);
      return 1;
    }

    // One writer per (topic, partition or per-agent topic); perceptions and exports go to their
    // agent's partition, or (dds.scope_by topic) to their agent's topic.
    const bool by_topic = config::per_agent_topics(cfg.dds);
    firl::dds::Participant participant(cfg.dds, "firl-replay", "replay");
    std::map<std::pair<uint16_t, std::string>, std::unique_ptr<RawWriter>> writers;
    std::vector<RawWriter*> target(msgs.size(), nullptr);
    size_t skipped = 0;
    for (size_t i = 0; i < msgs.size(); ++i) {
      const McapChannel& ch = rec.channels().at(msgs[i].channel_id);
      const TopicType* type = find_topic_type(ch.topic);
      if (type == nullptr || ch.message_encoding != "cdr") {
        ++skipped;
        continue;
      }
      std::string partition, topic;
      uint32_t agent = 0;
      if (type->partitioned) {
        if (!type->agent_of(msgs[i].data, msgs[i].size, agent)) {
          ++skipped;
          continue;
        }
        if (by_topic)
          topic = firl::dds::agent_topic(type->topic, agent);
        else
          partition = type->partition(agent);
      }
      auto& w = writers[{ch.id, partition + topic}];
      if (!w) w = std::make_unique<RawWriter>(participant, *type, partition, topic);
      target[i] = w.get();
    }
    if (skipped != 0) std::fprintf(stderr, "firl replay: skipping %zu messages of unknown topics or encodings\n", skipped);

    // Discovery: a fixed time, or until every writer has its readers.
    const auto wait_end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                             wait_readers > 0 ? wait_timeout : discovery_s));
    while (!stop.stop && Clock::now() < wait_end) {
      if (wait_readers > 0) {
        bool all = true;
        for (const auto& [k, w] : writers) all = all && w->matched() >= wait_readers;
        if (all) break;
      }
      stop.sleep_until(Clock::now() + std::chrono::milliseconds(50));
    }
    if (!quiet)
      std::fprintf(stderr, "firl replay: %zu messages, %.1f s of recording, rate %g, domain %u, %zu writers\n",
                   msgs.size(), (msgs.back().log_time - msgs.front().log_time) * 1e-9, rate, participant.domain(),
                   writers.size());

    // Publishing: message i at (log_time_i - log_time_0) / rate after the start of the pass.
    const bool tty = isatty(STDERR_FILENO) != 0;
    uint64_t published = 0, refused = 0;
    std::map<std::string, uint64_t> per_topic;
    int pass = 0;
    const auto publish_start = Clock::now();
    do {
      const auto t0 = Clock::now();
      auto last_progress = t0;
      const uint64_t base = msgs.front().log_time;
      for (size_t i = 0; i < msgs.size() && !stop.stop; ++i) {
        if (rate > 0) {
          const double dt = (msgs[i].log_time - base) * 1e-9 / rate;
          if (!stop.sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt))))
            break;
        }
        if (target[i] == nullptr) continue;
        if (target[i]->write(msgs[i].data, msgs[i].size)) {
          ++published;
          ++per_topic[rec.channels().at(msgs[i].channel_id).topic];
        } else {
          ++refused;
        }
        const auto now = Clock::now();
        if (!quiet && (now - last_progress > std::chrono::milliseconds(tty ? 200 : 5000) || i + 1 == msgs.size())) {
          const double frac = double(i + 1) / msgs.size();
          const int bar = static_cast<int>(frac * 30);
          std::fprintf(stderr, "%s[%.*s%*s] %5.1f%%  %zu/%zu  t=%.1f s%s", tty ? "\r" : "", bar,
                       "##############################", 30 - bar, "", 100 * frac, i + 1, msgs.size(),
                       (msgs[i].log_time - base) * 1e-9, loop ? (" pass " + std::to_string(pass + 1)).c_str() : "");
          if (!tty) std::fprintf(stderr, "\n");
          std::fflush(stderr);
          last_progress = now;
        }
      }
      if (!quiet && tty) std::fprintf(stderr, "\n");
      ++pass;
    } while (loop && !stop.stop);

    const double publish_s = std::chrono::duration<double>(Clock::now() - publish_start).count();
    // Let reliable readers get everything before the writers go away.
    for (auto& [k, w] : writers) w->wait_acked(5.0);
    std::printf("firl replay: published %llu messages (%llu refused) in %d pass%s, %.3f s\n",
                static_cast<unsigned long long>(published), static_cast<unsigned long long>(refused), pass,
                pass == 1 ? "" : "es", publish_s);
    for (const auto& [t, n] : per_topic) std::printf("%-18s %10llu\n", t.c_str(), static_cast<unsigned long long>(n));
    std::fflush(stdout);
    writers.clear();
    return refused == 0 ? 0 : 1;
  } catch (const McapError& e) {
    std::fprintf(stderr, "firl replay: %s: %s\n", file.c_str(), e.what());
    return 1;
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "firl replay: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "firl replay: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl replay: error: %s\n", e.what());
    return 1;
  }
}

// ---------------------------------------------------------------- rederive

int rederive_main(int argc, char** argv) {
  CLI::App cli{"firl rederive: re-run one agent on its recorded inputs and compare its decisions"};
  std::string file, config_path, agent_policy;
  int64_t agent = -1;
  bool quiet = false;
  cli.add_option("file", file, "MCAP file")->required()->check(CLI::ExistingFile);
  cli.add_option("--agent", agent, "agent id")->required()->check(CLI::NonNegativeNumber);
  cli.add_option("--config", config_path, "YAML config of the run (world, agent, method)")->check(CLI::ExistingFile);
  cli.add_option("--agent-policy", agent_policy, "override agent.policy (learned|field-following|random)")
      ->check(CLI::IsMember({"learned", "field-following", "random"}));
  cli.add_flag("--quiet", quiet, "only the summary line");
  CLI11_PARSE(cli, argc, argv);
  try {
    config::Config cfg = load_config(config_path, -1, "");
    if (!agent_policy.empty())
      cfg.agent.policy = agent_policy == "learned"  ? config::PolicyKind::kLearned
                         : agent_policy == "random" ? config::PolicyKind::kRandom
                                                    : config::PolicyKind::kFieldFollowing;
    if (agent >= static_cast<int64_t>(cfg.world.num_agents())) {
      std::fprintf(stderr, "firl rederive: --agent %lld is outside the swarm of %u agents of the config\n",
                   static_cast<long long>(agent), cfg.world.num_agents());
      return 2;
    }
    McapReader rec = McapReader::open(file, ReadMode::kRecover);
    if (!rec.complete())
      std::fprintf(stderr, "firl rederive: %s is incomplete (%s); using its %zu readable messages\n", file.c_str(),
                   rec.defect().c_str(), rec.message_count());
    const RederiveReport rep = rederive(rec, static_cast<uint32_t>(agent), cfg);
    for (const auto& n : rep.notes) std::printf("note: %s\n", n.c_str());
    std::set<std::pair<uint32_t, uint32_t>> bad_rounds;
    for (const auto& d : rep.divergences) {
      bad_rounds.insert({d.episode, d.round});
      if (!quiet) std::printf("divergence: episode %u round %u: %s\n", d.episode, d.round, d.what.c_str());
    }
    std::printf("firl rederive: agent %u, policy %s: %u episodes, %u rounds compared, %zu divergent, %u without a "
                "recorded decision, %u with inputs missing from the recording\n",
                rep.agent, config::to_string(cfg.agent.policy).c_str(), rep.episodes, rep.rounds, bad_rounds.size(),
                rep.missing, rep.incomplete);
    std::fflush(stdout);
    if (!bad_rounds.empty()) return 1;
    return rep.rounds > 0 ? 0 : 1;
  } catch (const McapError& e) {
    std::fprintf(stderr, "firl rederive: %s: %s\n", file.c_str(), e.what());
    return 1;
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "firl rederive: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firl rederive: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace firl::recorder
