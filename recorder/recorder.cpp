#include "recorder/recorder.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <set>
#include <stdexcept>

#include "dds/endpoint.hpp"
#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "protocol/messages.hpp"
#include "recorder/dds_bridge.hpp"

namespace firl::recorder {

namespace {
uint64_t wall_ns() {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

// Remote writers a recorder of `topic` must have matched before round 0 of a swarm of `agents`
// agent processes (the coordinator's writers and each agent's); 0: none awaited.
int writers_before_round_zero(const std::string& topic, uint32_t agents) {
  if (topic == "firl/perception" || topic == "firl/export" || topic == "firl/decision") return static_cast<int>(agents);
  if (topic == "firl/graph_step" || topic == "firl/control") return 1;
  return 0;
}

// The readers of one recorded topic: one, or one per agent's topic (dds.scope_by topic).
class TopicReaders {
 public:
  void add(std::unique_ptr<RawReader> r) { readers_.push_back(std::move(r)); }
  int matched() const {
    int n = 0;
    for (const auto& r : readers_) n += r->matched();
    return n;
  }
  uint64_t lost() const {
    uint64_t n = 0;
    for (const auto& r : readers_) n += r->lost();
    return n;
  }

 private:
  std::vector<std::unique_ptr<RawReader>> readers_;
};
}  // namespace

std::string full_topic_name(const std::string& name) {
  const std::string full = name.rfind("firl/", 0) == 0 ? name : "firl/" + name;
  if (find_topic_type(full) != nullptr) return full;
  std::string known;
  for (const auto& t : topic_types()) known += (known.empty() ? "" : ", ") + t.topic;
  throw std::invalid_argument("unknown topic '" + name + "' (known: " + known + ")");
}

Recorder::Recorder(RecorderOptions options) : opt_(std::move(options)) {
  if (opt_.out.empty()) throw std::invalid_argument("no output file");
  if (opt_.topics.empty()) {
    for (const auto& t : topic_types()) topics_.push_back(t.topic);
  } else {
    for (const auto& t : opt_.topics) {
      const std::string full = full_topic_name(t);
      if (std::find(topics_.begin(), topics_.end(), full) == topics_.end()) topics_.push_back(full);
    }
  }
  // The status reader is created last: its match by a process shows all the others' (run()).
  std::stable_partition(topics_.begin(), topics_.end(), [](const std::string& t) { return t != "firl/status"; });
}

Recorder::~Recorder() = default;

void Recorder::stop() {
  stopping_ = true;
  cv_.notify_all();
}

int Recorder::run() {
  using Clock = std::chrono::steady_clock;
  McapWriter writer(opt_.out, opt_.writer);
  firl::dds::Participant participant(opt_.config.dds, "firl-record", "recorder");
  const bool by_topic = config::per_agent_topics(opt_.config.dds);

  // One schema per message type (the whole IDL, as omgidl wants the dependencies too), one
  // channel per topic.
  std::vector<const TopicType*> types;
  std::vector<uint16_t> channel_of;
  for (const auto& name : topics_) {
    const TopicType* t = find_topic_type(name);
    const uint16_t schema = writer.add_schema(t->type_name, "omgidl", firl_idl_text());
    std::map<std::string, std::string> meta;
    if (t->partitioned && by_topic) meta["topic"] = t->topic + "/<id>";
    if (t->partitioned && !by_topic) meta["partition"] = t->partition_pattern;
    types.push_back(t);
    channel_of.push_back(writer.add_channel(schema, t->topic, "cdr", meta));
  }

  // Whose Status this recorder has heard (for its readiness, below): agents by id, and the last
  // coordinator run.
  std::set<uint32_t> agents_heard;
  uint64_t coordinator_run = 0;
  // Readers: their callbacks only queue (DDS threads); this thread writes.
  std::vector<TopicReaders> readers;
  for (size_t i = 0; i < types.size(); ++i) {
    const uint16_t channel = channel_of[i];
    const bool is_status = types[i]->topic == "firl/status";
    auto queue_sample = [this, channel, is_status, &agents_heard, &coordinator_run](const uint8_t* data, size_t size,
                                                                                    uint64_t source_ns) {
      Pending p{channel, wall_ns(), source_ns, std::string(reinterpret_cast<const char*>(data), size)};
      Status st;
      const bool status = is_status && decode(data, size, st);
      std::lock_guard<std::mutex> lk(mu_);
      queue_.push_back(std::move(p));  // no wake-up per sample: the writer thread drains every 50 ms
      if (status && st.role == Role::kAgent) agents_heard.insert(st.id);
      if (status && st.role == Role::kCoordinator) coordinator_run = st.run;
    };
    // Perceptions and exports live in one partition per agent, where a wildcard subscriber sees
    // them all, or (dds.scope_by topic) on one topic per agent of the swarm, each read here.
    TopicReaders& r = readers.emplace_back();
    if (!types[i]->partitioned)
      r.add(std::make_unique<RawReader>(participant, *types[i], "", queue_sample));
    else if (!by_topic)
      r.add(std::make_unique<RawReader>(participant, *types[i], "*", queue_sample));
    else
      for (uint32_t id = 0; id < opt_.config.world.num_agents(); ++id)
        r.add(std::make_unique<RawReader>(participant, *types[i], "", queue_sample,
                                          firl::dds::agent_topic(types[i]->topic, id)));
  }
  if (!opt_.quiet) {
    std::fprintf(stderr, "firl record: recording %zu topics on domain %u into %s\n", types.size(),
                 participant.domain(), opt_.out.c_str());
    std::fflush(stderr);
  }

  const auto start = Clock::now();
  const uint64_t start_wall = wall_ns();
  auto last_progress = start;
  std::vector<uint64_t> recorded(types.size(), 0);  // channel ids are 0..n-1 in `types` order
  std::vector<Pending> batch;
  auto drain = [&] {
    {
      std::lock_guard<std::mutex> lk(mu_);
      batch.swap(queue_);
    }
    for (const auto& p : batch) {
      writer.write(p.channel, p.log_time, p.publish_time, p.data.data(), p.data.size());
      ++recorded[p.channel];
    }
    batch.clear();
  };
  // Matched writers per topic (status: this recorder's own too), printed when they change (tools
  // and tests wait on them).
  std::string matched_line;
  auto report_matched = [&] {
    std::string line = "firl record: matched writers:";
    for (size_t i = 0; i < types.size(); ++i)
      line += " " + types[i]->topic.substr(5) + "=" + std::to_string(readers[i].matched());
    if (line == matched_line) return;
    matched_line = line;
    if (!opt_.quiet) {
      std::fprintf(stderr, "%s\n", line.c_str());
      std::fflush(stderr);
    }
  };
  // Readiness, for a coordinator started with --wait-recorder: a Status (role tool) every 500 ms
  // that says kRecorderReady, with the coordinator's run, once this recorder has matched every
  // writer of round 0 (the coordinator's and each of config.world's agents') and heard a Status
  // of that coordinator and of every agent; else what it still waits for. Hearing a process's
  // Status shows that the other side of the match is done too: that process has matched this
  // recorder's status reader, announced by discovery (a reliable, ordered stream) after every
  // other reader of this recorder, so its writers have matched those readers as well. The
  // recorder's own samples are not recorded (RawReader skips its participant's).
  std::unique_ptr<dds::Writer<Status>> status_out;
  try {
    status_out = std::make_unique<dds::Writer<Status>>(participant);
  } catch (const dds::DdsError& e) {  // e.g. a DDS-Security grant without it: record all the same
    std::fprintf(stderr, "firl record: note: cannot publish its status (%s); a coordinator started with "
                 "--wait-recorder will not start\n", e.what());
  }
  const uint32_t instance = new_instance_id();
  const uint32_t agents = opt_.config.world.num_agents();
  Clock::time_point last_status{};
  std::string last_ready_text;
  uint64_t last_run = 0;
  // Without the status topic (--topics), readiness is this recorder's side of the matches only.
  const bool records_status = std::find(topics_.begin(), topics_.end(), "firl/status") != topics_.end();
  auto announce = [&](Clock::time_point now) {
    std::string waiting;
    for (size_t i = 0; i < types.size(); ++i) {
      const int want = writers_before_round_zero(types[i]->topic, agents), have = readers[i].matched();
      if (have < want)
        waiting += " " + types[i]->topic.substr(5) + " " + std::to_string(have) + "/" + std::to_string(want);
    }
    uint64_t run = 0;
    size_t heard = 0;
    {
      std::lock_guard<std::mutex> lk(mu_);
      run = coordinator_run;
      for (uint32_t a : agents_heard) heard += a < agents ? 1 : 0;
    }
    if (records_status && heard < agents) waiting += " agent-status " + std::to_string(heard) + "/" + std::to_string(agents);
    if (records_status && run == 0) waiting += " coordinator-status 0/1";
    const std::string text = waiting.empty() ? std::string(kRecorderReady) : "recorder waiting for:" + waiting;
    if (!status_out || (text == last_ready_text && run == last_run && now - last_status < std::chrono::milliseconds(500)))
      return;
    Status s;
    s.role = Role::kTool;
    s.id = instance;
    s.run = run;  // the coordinator run it is ready for
    s.text = text;
    status_out->write(s);
    last_status = now;
    last_ready_text = text;
    last_run = run;
  };
  // Until stopped or the duration is over: write what arrives, close chunks that got old.
  while (!stopping_) {
    report_matched();
    announce(Clock::now());
    {
      std::unique_lock<std::mutex> lk(mu_);
      cv_.wait_for(lk, std::chrono::milliseconds(50), [&] { return stopping_.load(); });
    }
    drain();
    const auto now = Clock::now();
    writer.poll(now);
    if (opt_.duration_s > 0 && std::chrono::duration<double>(now - start).count() >= opt_.duration_s) break;
    if (!opt_.quiet && now - last_progress >= std::chrono::seconds(5)) {
      std::fprintf(stderr, "firl record: %llu messages, %llu bytes\n",
                   static_cast<unsigned long long>(writer.stats().messages),
                   static_cast<unsigned long long>(writer.stats().file_bytes));
      std::fflush(stderr);
      last_progress = now;
    }
  }

  // Teardown: lost counts, readers first (no more callbacks), then the rest of the queue.
  std::vector<uint64_t> lost(types.size(), 0);
  for (size_t i = 0; i < types.size(); ++i) lost[i] = readers[i].lost();
  readers.clear();
  drain();
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();

  // The counts, into the file's metadata and onto the terminal.
  std::map<std::string, std::string> meta;
  meta["recorder"] = "firl record";
  meta["domain"] = std::to_string(participant.domain());
  meta["start_time_ns"] = std::to_string(start_wall);
  meta["duration_s"] = std::to_string(seconds);
  for (size_t i = 0; i < types.size(); ++i) {
    counts_[types[i]->topic] = TopicCount{recorded[i], lost[i]};
    meta["recorded/" + types[i]->topic] = std::to_string(recorded[i]);
    meta["lost/" + types[i]->topic] = std::to_string(lost[i]);
  }
  writer.add_metadata("firl", meta);
  writer.close();
  stats_ = writer.stats();

  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
  std::printf("firl record: %s: %llu messages in %llu chunks, %.1f s, %llu bytes (records %llu -> %llu compressed), "
              "cpu %.2f s, max rss %ld KB\n",
              opt_.out.c_str(), static_cast<unsigned long long>(stats_.messages),
              static_cast<unsigned long long>(stats_.chunks), seconds,
              static_cast<unsigned long long>(stats_.file_bytes),
              static_cast<unsigned long long>(stats_.uncompressed_bytes),
              static_cast<unsigned long long>(stats_.compressed_bytes), cpu, ru.ru_maxrss);
  std::printf("%-18s %10s %10s\n", "topic", "recorded", "lost");
  for (const auto& [topic, c] : counts_)
    std::printf("%-18s %10llu %10llu\n", topic.c_str(), static_cast<unsigned long long>(c.recorded),
                static_cast<unsigned long long>(c.lost));
  std::fflush(stdout);
  return 0;
}

}  // namespace firl::recorder
