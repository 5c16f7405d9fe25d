// The recording application behind `firl record`: one participant, a type-erased reader per
// topic (perceptions through a wildcard partition, so every agent's are seen), samples queued
// from the DDS threads and written by the run() thread into an McapWriter.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "recorder/mcap_writer.hpp"

namespace firl::recorder {

struct RecorderOptions {
  config::Config config;            // DDS settings (domain, profile)
  std::string out;                  // the MCAP file to write
  std::vector<std::string> topics;  // topics to record ("firl/export" or "export"); empty: all
  double duration_s = 0.0;          // stop after this long; 0: until stop()
  McapWriterOptions writer;         // compression and chunking
  bool quiet = false;               // no progress lines
};

// Per-topic outcome of a recording.
struct TopicCount {
  uint64_t recorded = 0;
  uint64_t lost = 0;  // DDS sample-lost plus sample-rejected
};

class Recorder {
 public:
  // Validates the topics (std::invalid_argument naming the known ones).
  explicit Recorder(RecorderOptions options);
  ~Recorder();
  // Records until stop() or the duration; closes the file. Returns 0, or throws on DDS or file
  // errors.
  int run();
  // Thread-safe; may be called before run().
  void stop();
  const std::map<std::string, TopicCount>& counts() const { return counts_; }
  const McapWriterStats& stats() const { return stats_; }

 private:
  struct Pending {
    uint16_t channel;
    uint64_t log_time, publish_time;
    std::string data;
  };
  RecorderOptions opt_;
  std::vector<std::string> topics_;  // full names
  std::atomic<bool> stopping_{false};
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<Pending> queue_;
  std::map<std::string, TopicCount> counts_;
  McapWriterStats stats_;
};

// Normalises a topic name ("export" -> "firl/export"); throws std::invalid_argument for unknown ones.
std::string full_topic_name(const std::string& name);

}  // namespace firl::recorder
