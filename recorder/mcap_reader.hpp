// An MCAP reader that checks everything it reads: magic, record lengths, chunk CRCs and
// decompression, message indexes against their chunks, chunk and metadata indexes, statistics,
// and the data-section and summary CRCs. A defect raises McapError with the byte offset; no input
// makes it crash or read out of bounds.
//
// Two modes: kStrict accepts only a whole, valid file; kRecover reads records from the start up
// to the first defect and keeps every complete chunk before it (a recorder killed mid-write, a
// truncated copy), reporting the defect in defect().
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "recorder/mcap_format.hpp"

namespace firl::recorder {

struct McapSchema {
  uint16_t id = 0;
  std::string name;
  std::string encoding;
  std::string data;
};

struct McapChannel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;
  std::map<std::string, std::string> metadata;
};

// A message; `data` points into the reader's buffers (valid while the reader lives, unmoved).
struct McapMessage {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0;      // ns
  uint64_t publish_time = 0;  // ns
  const uint8_t* data = nullptr;
  size_t size = 0;
};

struct McapStatistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t attachment_count = 0;
  uint32_t metadata_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

struct McapMetadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

enum class ReadMode { kStrict, kRecover };

class McapReader {
 public:
  // Reads and checks the file. Throws McapError (with the offset) on any defect in kStrict mode,
  // and in kRecover mode only when not even the magic and header are readable (or the file
  // cannot be read at all).
  static McapReader open(const std::string& path, ReadMode mode = ReadMode::kStrict);
  // The same over bytes in memory; `name` stands for the file in messages.
  static McapReader from_bytes(std::string bytes, ReadMode mode = ReadMode::kStrict,
                               const std::string& name = "<memory>");

  const std::map<uint16_t, McapSchema>& schemas() const { return schemas_; }
  const std::map<uint16_t, McapChannel>& channels() const { return channels_; }
  const std::vector<McapMetadata>& metadata() const { return metadata_; }
  // The channel of that topic, or nullptr.
  const McapChannel* channel(const std::string& topic) const;
  const McapSchema* schema(uint16_t id) const;
  // Statistics from the summary, or nullptr when the file has none (or it was not reached).
  const McapStatistics* statistics() const { return has_statistics_ ? &statistics_ : nullptr; }

  // True when the whole file, summary and footer included, was read without a defect.
  bool complete() const { return complete_; }
  // kRecover: what stopped the reading ("" when complete), starting with "offset N: ".
  const std::string& defect() const { return defect_; }
  uint64_t chunk_count() const { return chunks_read_; }
  size_t message_count() const { return messages_.size(); }
  uint64_t file_size() const { return buffers_.empty() ? 0 : buffers_[0].size(); }

  // Messages in log-time order (file order among equal times); only those of `topics` when not
  // empty.
  std::vector<McapMessage> messages(const std::vector<std::string>& topics = {}) const;
  // Number of messages of each topic.
  std::map<std::string, uint64_t> counts() const;

 private:
  struct Ref {
    uint16_t channel_id;
    uint32_t sequence;
    uint64_t log_time, publish_time;
    uint32_t buffer;  // 0: the file; else a decompressed chunk
    uint64_t offset, size;
  };
  struct ChunkSeen {
    uint64_t offset, length, start_time, end_time, uncompressed, compressed;
    std::string compression;
    std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> index;  // from its records
    std::map<uint16_t, uint64_t> index_offsets;                           // message index records
    uint64_t index_length = 0;
  };
  class Parser;
  friend class Parser;

  std::deque<std::string> buffers_;  // [0]: the file; then decompressed chunks (never moved)
  std::map<uint16_t, McapSchema> schemas_;
  std::map<uint16_t, McapChannel> channels_;
  std::vector<McapMetadata> metadata_;
  McapStatistics statistics_;
  bool has_statistics_ = false;
  bool complete_ = false;
  std::string defect_;
  uint64_t chunks_read_ = 0;
  std::vector<Ref> messages_;
};

}  // namespace firl::recorder
