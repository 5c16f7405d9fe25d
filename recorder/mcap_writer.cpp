#include "recorder/mcap_writer.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace firl::recorder {

McapWriter::McapWriter(const std::string& path, McapWriterOptions options)
    : path_(path), options_(std::move(options)) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw McapError(0, "cannot create " + path + ": " + std::strerror(errno));
  emit_bytes(kMagic, kMagicSize);
  std::string h;
  Encoder e(h);
  e.str(options_.profile);
  e.str(options_.library);
  emit(Op::kHeader, h);
  if (std::fflush(file_) != 0) throw McapError(offset_, "cannot write " + path_ + ": " + std::strerror(errno));
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
  }
  if (file_ != nullptr) std::fclose(file_);
}

void McapWriter::emit_bytes(const void* p, size_t n) {
  if (std::fwrite(p, 1, n, file_) != n)
    throw McapError(offset_, "cannot write " + path_ + ": " + std::strerror(errno));
  if (in_summary_)
    summary_crc_ = crc32(p, n, summary_crc_);
  else
    data_crc_ = crc32(p, n, data_crc_);
  offset_ += n;
  stats_.file_bytes = offset_;
}

void McapWriter::emit(Op op, const std::string& content) {
  std::string prefix;
  Encoder e(prefix);
  e.u8(static_cast<uint8_t>(op));
  e.u64(content.size());
  emit_bytes(prefix.data(), prefix.size());
  emit_bytes(content.data(), content.size());
}

uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  const uint16_t id = static_cast<uint16_t>(schemas_.size() + 1);
  schemas_[id] = SchemaInfo{name, encoding, data};
  std::string c;
  Encoder e(c);
  e.u16(id);
  e.str(name);
  e.str(encoding);
  e.str(data);  // uint32 length + bytes, as a string
  emit(Op::kSchema, c);
  std::fflush(file_);
  return id;
}

namespace {
void encode_channel(std::string& c, uint16_t id, uint16_t schema_id, const std::string& topic,
                    const std::string& encoding, const std::map<std::string, std::string>& metadata) {
  Encoder e(c);
  e.u16(id);
  e.u16(schema_id);
  e.str(topic);
  e.str(encoding);
  std::string map;
  Encoder m(map);
  for (const auto& [k, v] : metadata) {
    m.str(k);
    m.str(v);
  }
  e.str(map);  // Map<string, string>: uint32 byte length + entries
}
}  // namespace

uint16_t McapWriter::add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  if (schema_id != 0 && schemas_.count(schema_id) == 0)
    throw std::invalid_argument("channel " + topic + ": unknown schema id " + std::to_string(schema_id));
  const uint16_t id = static_cast<uint16_t>(channels_.size());
  ChannelInfo& ch = channels_[id];
  ch.schema_id = schema_id;
  ch.topic = topic;
  ch.encoding = message_encoding;
  ch.metadata = metadata;
  std::string c;
  encode_channel(c, id, schema_id, topic, message_encoding, metadata);
  emit(Op::kChannel, c);
  std::fflush(file_);
  return id;
}

void McapWriter::write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const void* data, size_t size) {
  auto it = channels_.find(channel_id);
  if (it == channels_.end()) throw std::invalid_argument("unknown channel id " + std::to_string(channel_id));
  if (closed_) throw std::logic_error("McapWriter::write after close");
  ChannelInfo& ch = it->second;
  // Opening a chunk: remember when, for poll().
  if (chunk_.empty()) {
    chunk_opened_ = std::chrono::steady_clock::now();
    chunk_start_time_ = log_time;
    chunk_end_time_ = log_time;
  }
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  // The message record, inside the chunk.
  Encoder e(chunk_);
  e.u8(static_cast<uint8_t>(Op::kMessage));
  e.u64(2 + 4 + 8 + 8 + size);
  e.u16(channel_id);
  e.u32(ch.sequence++);
  e.u64(log_time);
  e.u64(publish_time);
  e.raw(data, size);
  chunk_start_time_ = std::min(chunk_start_time_, log_time);
  chunk_end_time_ = std::max(chunk_end_time_, log_time);
  if (stats_.messages == 0) {
    message_start_time_ = log_time;
    message_end_time_ = log_time;
  }
  message_start_time_ = std::min(message_start_time_, log_time);
  message_end_time_ = std::max(message_end_time_, log_time);
  ++ch.count;
  ++stats_.messages;
  if (chunk_.size() >= options_.chunk_bytes) flush_chunk();
}

void McapWriter::poll(std::chrono::steady_clock::time_point now) {
  if (chunk_.empty()) return;
  if (std::chrono::duration<double>(now - chunk_opened_).count() >= options_.chunk_seconds) flush_chunk();
}

std::string McapWriter::compress(const std::string& in) const {
  std::string out;
  switch (options_.compression) {
    case Compression::kNone: return in;
    case Compression::kZstd: {
      out.resize(ZSTD_compressBound(in.size()));
      const size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), options_.zstd_level);
      if (ZSTD_isError(n)) throw McapError(offset_, std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
      out.resize(n);
      return out;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs;
      std::memset(&prefs, 0, sizeof prefs);
      prefs.frameInfo.contentSize = in.size();
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n)) throw McapError(offset_, std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
      out.resize(n);
      return out;
    }
  }
  return in;
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) {
    if (file_ != nullptr) std::fflush(file_);
    return;
  }
  const std::string stored = compress(chunk_);
  ChunkIndexEntry idx;
  idx.start_time = chunk_start_time_;
  idx.end_time = chunk_end_time_;
  idx.chunk_offset = offset_;
  idx.compressed = stored.size();
  idx.uncompressed = chunk_.size();
  // The chunk record.
  std::string c;
  Encoder e(c);
  e.u64(chunk_start_time_);
  e.u64(chunk_end_time_);
  e.u64(chunk_.size());
  e.u32(crc32(chunk_.data(), chunk_.size()));
  e.str(compression_name(options_.compression));
  e.u64(stored.size());
  e.raw(stored.data(), stored.size());
  emit(Op::kChunk, c);
  idx.chunk_length = offset_ - idx.chunk_offset;
  // One message index per channel present in the chunk, in channel order.
  const uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    idx.index_offsets[channel] = offset_;
    std::string m;
    Encoder me(m);
    me.u16(channel);
    me.u32(static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      me.u64(t);
      me.u64(off);
    }
    emit(Op::kMessageIndex, m);
  }
  idx.index_length = offset_ - index_start;
  chunk_indexes_.push_back(std::move(idx));
  // Hand the complete chunk to the operating system: it survives a SIGKILL from now on.
  if (std::fflush(file_) != 0) throw McapError(offset_, "cannot write " + path_ + ": " + std::strerror(errno));
  ++stats_.chunks;
  stats_.uncompressed_bytes += chunk_.size();
  stats_.compressed_bytes += stored.size();
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::add_metadata(const std::string& name, const std::map<std::string, std::string>& entries) {
  metadata_.push_back(MetadataEntry{name, entries});
}

void McapWriter::close() {
  if (closed_ || file_ == nullptr) return;
  flush_chunk();
  // Metadata records in the data section, remembered for the metadata index.
  struct MetaPos {
    uint64_t offset, length;
    std::string name;
  };
  std::vector<MetaPos> meta_pos;
  for (const auto& m : metadata_) {
    std::string c;
    Encoder e(c);
    e.str(m.name);
    std::string map;
    Encoder me(map);
    for (const auto& [k, v] : m.entries) {
      me.str(k);
      me.str(v);
    }
    e.str(map);
    const uint64_t at = offset_;
    emit(Op::kMetadata, c);
    meta_pos.push_back(MetaPos{at, offset_ - at, m.name});
  }
  // Data end: the CRC of the whole data section (magic included).
  {
    std::string c;
    Encoder e(c);
    e.u32(data_crc_);
    emit(Op::kDataEnd, c);
  }
  // Summary: groups of records of one opcode each, located by the summary offsets.
  in_summary_ = true;
  summary_crc_ = 0;
  const uint64_t summary_start = offset_;
  struct Group {
    Op op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Op op, auto&& body) {
    const uint64_t start = offset_;
    body();
    if (offset_ > start) groups.push_back(Group{op, start, offset_ - start});
  };
  group(Op::kSchema, [&] {
    for (const auto& [id, s] : schemas_) {
      std::string c;
      Encoder e(c);
      e.u16(id);
      e.str(s.name);
      e.str(s.encoding);
      e.str(s.data);
      emit(Op::kSchema, c);
    }
  });
  group(Op::kChannel, [&] {
    for (const auto& [id, ch] : channels_) {
      std::string c;
      encode_channel(c, id, ch.schema_id, ch.topic, ch.encoding, ch.metadata);
      emit(Op::kChannel, c);
    }
  });
  group(Op::kStatistics, [&] {
    std::string c;
    Encoder e(c);
    e.u64(stats_.messages);
    e.u16(static_cast<uint16_t>(schemas_.size()));
    e.u32(static_cast<uint32_t>(channels_.size()));
    e.u32(0);  // attachments
    e.u32(static_cast<uint32_t>(metadata_.size()));
    e.u32(static_cast<uint32_t>(chunk_indexes_.size()));
    e.u64(message_start_time_);
    e.u64(message_end_time_);
    std::string map;
    Encoder me(map);
    for (const auto& [id, ch] : channels_) {
      me.u16(id);
      me.u64(ch.count);
    }
    e.str(map);
    emit(Op::kStatistics, c);
  });
  group(Op::kChunkIndex, [&] {
    for (const auto& idx : chunk_indexes_) {
      std::string c;
      Encoder e(c);
      e.u64(idx.start_time);
      e.u64(idx.end_time);
      e.u64(idx.chunk_offset);
      e.u64(idx.chunk_length);
      std::string map;
      Encoder me(map);
      for (const auto& [ch, off] : idx.index_offsets) {
        me.u16(ch);
        me.u64(off);
      }
      e.str(map);
      e.u64(idx.index_length);
      e.str(compression_name(options_.compression));
      e.u64(idx.compressed);
      e.u64(idx.uncompressed);
      emit(Op::kChunkIndex, c);
    }
  });
  group(Op::kMetadataIndex, [&] {
    for (const auto& m : meta_pos) {
      std::string c;
      Encoder e(c);
      e.u64(m.offset);
      e.u64(m.length);
      e.str(m.name);
      emit(Op::kMetadataIndex, c);
    }
  });
  // Summary offsets, then the footer (its CRC covers the summary through summary_offset_start).
  const uint64_t summary_offset_start = offset_;
  for (const auto& g : groups) {
    std::string c;
    Encoder e(c);
    e.u8(static_cast<uint8_t>(g.op));
    e.u64(g.start);
    e.u64(g.length);
    emit(Op::kSummaryOffset, c);
  }
  {
    std::string head;
    Encoder e(head);
    e.u8(static_cast<uint8_t>(Op::kFooter));
    e.u64(8 + 8 + 4);
    e.u64(summary_start);
    e.u64(summary_offset_start);
    emit_bytes(head.data(), head.size());
    std::string tail;
    Encoder t(tail);
    t.u32(summary_crc_);
    emit_bytes(tail.data(), tail.size());
  }
  emit_bytes(kMagic, kMagicSize);
  closed_ = true;
  const bool flushed = std::fflush(file_) == 0;
  const bool ok = std::fclose(file_) == 0 && flushed;
  file_ = nullptr;
  if (!ok) throw McapError(offset_, "cannot write " + path_ + ": " + std::strerror(errno));
}

}  // namespace firl::recorder
