// A streaming MCAP writer: messages go into chunks (zstd, lz4 or uncompressed, with the CRC-32 of
// the uncompressed records), each followed by its message index records; closing the file adds
// the metadata, the summary (schemas, channels, statistics, chunk and metadata indexes), the
// summary offsets and the footer, so standard readers can seek.
//
// Crash safety: the header, schemas and channels are written at once, and each chunk is written
// and flushed to the operating system as soon as it is complete (at options.chunk_bytes of
// records, or when its first message is options.chunk_seconds old, see poll()). A process killed
// with SIGKILL therefore leaves every complete chunk on disk; McapReader in recover mode reads them.
//
// Not thread-safe: one thread writes (the recorder queues samples from DDS threads to it).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "recorder/mcap_format.hpp"

namespace firl::recorder {

struct McapWriterOptions {
  std::string profile;                    // Header profile ("" = none)
  std::string library = "firl-recorder";  // Header library
  Compression compression = Compression::kZstd;
  int zstd_level = 3;                     // zstd compression level
  size_t chunk_bytes = 1 << 20;           // close a chunk at this many uncompressed bytes
  double chunk_seconds = 1.0;             // ... or when its first message is this old (poll())
};

// What has been written so far.
struct McapWriterStats {
  uint64_t messages = 0;
  uint64_t chunks = 0;
  uint64_t uncompressed_bytes = 0;  // records inside chunks, before compression
  uint64_t compressed_bytes = 0;    // the same, as stored
  uint64_t file_bytes = 0;          // bytes written to the file
};

class McapWriter {
 public:
  // Creates (truncates) `path` and writes the magic and the header. Throws McapError if the
  // file cannot be opened or written.
  McapWriter(const std::string& path, McapWriterOptions options = {});
  // Closes the file (see close()); errors are swallowed here, call close() to see them.
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Adds a schema and writes it to the file at once. Returns its id (1, 2, ...).
  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  // Adds a channel (schema_id 0: schemaless) and writes it at once. Returns its id (0, 1, ...).
  // Throws std::invalid_argument for an unknown schema id.
  uint16_t add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  // Appends a message to the current chunk (times in ns); closes the chunk when it is full.
  // Throws std::invalid_argument for an unknown channel, McapError when the file write fails.
  void write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const void* data, size_t size);
  // Closes the current chunk when its first message is older than options.chunk_seconds.
  void poll(std::chrono::steady_clock::time_point now = std::chrono::steady_clock::now());
  // Writes the current chunk (if any) and its message indexes, and flushes the file.
  void flush_chunk();
  // A metadata record (name and key/value pairs), written into the data section on close().
  void add_metadata(const std::string& name, const std::map<std::string, std::string>& entries);
  // Writes the last chunk, metadata, data end, summary, summary offsets, footer and magic, and
  // closes the file. Idempotent. Throws McapError if a write fails.
  void close();

  const McapWriterStats& stats() const { return stats_; }
  const std::string& path() const { return path_; }

 private:
  struct ChannelInfo {
    uint16_t schema_id = 0;
    std::string topic;
    std::string encoding;
    std::map<std::string, std::string> metadata;
    uint32_t sequence = 0;
    uint64_t count = 0;
  };
  struct SchemaInfo {
    std::string name, encoding, data;
  };
  struct ChunkIndexEntry {
    uint64_t start_time = 0, end_time = 0, chunk_offset = 0, chunk_length = 0;
    std::map<uint16_t, uint64_t> index_offsets;
    uint64_t index_length = 0, compressed = 0, uncompressed = 0;
  };
  struct MetadataEntry {
    std::string name;
    std::map<std::string, std::string> entries;
  };

  // Writes one record (opcode, length, content) to the file; updates the data-section CRC.
  void emit(Op op, const std::string& content);
  void emit_bytes(const void* p, size_t n);
  std::string compress(const std::string& in) const;

  std::string path_;
  McapWriterOptions options_;
  std::FILE* file_ = nullptr;
  bool closed_ = false;
  uint64_t offset_ = 0;      // bytes written so far
  uint32_t data_crc_ = 0;    // CRC of everything written before the data end record
  uint32_t summary_crc_ = 0; // CRC from the summary start on
  bool in_summary_ = false;
  McapWriterStats stats_;

  std::map<uint16_t, SchemaInfo> schemas_;
  std::map<uint16_t, ChannelInfo> channels_;
  std::vector<ChunkIndexEntry> chunk_indexes_;
  std::vector<MetadataEntry> metadata_;

  // The chunk being filled: its records, and per channel (log time, offset in the records).
  std::string chunk_;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;
  uint64_t chunk_start_time_ = 0, chunk_end_time_ = 0;
  std::chrono::steady_clock::time_point chunk_opened_{};
  uint64_t message_start_time_ = 0, message_end_time_ = 0;
};

}  // namespace firl::recorder
