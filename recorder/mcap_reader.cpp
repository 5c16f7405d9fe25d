#include "recorder/mcap_reader.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

namespace firl::recorder {

namespace {

// Chunks larger than this once decompressed are refused as implausible (a corrupted size field
// must not make the reader allocate gigabytes).
constexpr uint64_t kMaxChunkBytes = uint64_t{1} << 30;

std::string hex(uint8_t op) {
  static const char* digits = "0123456789abcdef";
  return std::string("0x") + digits[op >> 4] + digits[op & 15];
}

std::string op_name(uint8_t op) {
  switch (static_cast<Op>(op)) {
    case Op::kHeader: return "header";
    case Op::kFooter: return "footer";
    case Op::kSchema: return "schema";
    case Op::kChannel: return "channel";
    case Op::kMessage: return "message";
    case Op::kChunk: return "chunk";
    case Op::kMessageIndex: return "message index";
    case Op::kChunkIndex: return "chunk index";
    case Op::kAttachment: return "attachment";
    case Op::kAttachmentIndex: return "attachment index";
    case Op::kStatistics: return "statistics";
    case Op::kMetadata: return "metadata";
    case Op::kMetadataIndex: return "metadata index";
    case Op::kSummaryOffset: return "summary offset";
    case Op::kDataEnd: return "data end";
  }
  return "unknown record " + hex(op);
}

uint64_t load_le(const uint8_t* p, int bytes) {
  uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// Reads fields of one record's content, checking every length against the record's end.
// Errors name `record_offset` (the record's start in the file) and what was being read.
class Fields {
 public:
  Fields(const uint8_t* base, uint64_t begin, uint64_t end, uint64_t record_offset, std::string what)
      : base_(base), pos_(begin), end_(end), record_offset_(record_offset), what_(std::move(what)) {}

  uint8_t u8(const char* field) { return static_cast<uint8_t>(take(1, field)); }
  uint16_t u16(const char* field) { return static_cast<uint16_t>(take(2, field)); }
  uint32_t u32(const char* field) { return static_cast<uint32_t>(take(4, field)); }
  uint64_t u64(const char* field) { return take(8, field); }
  std::string str(const char* field) {
    const uint32_t n = u32(field);
    need(n, field);
    std::string s(reinterpret_cast<const char*>(base_ + pos_), n);
    pos_ += n;
    return s;
  }
  // A Map<string, string>: uint32 byte length, then key/value strings.
  std::map<std::string, std::string> str_map(const char* field) {
    const uint32_t n = u32(field);
    need(n, field);
    Fields inner(base_, pos_, pos_ + n, record_offset_, what_ + " " + field);
    pos_ += n;
    std::map<std::string, std::string> m;
    while (!inner.done()) {
      std::string k = inner.str("key");
      m[k] = inner.str("value");
    }
    return m;
  }
  // A byte range of n bytes: returns its start position.
  uint64_t skip(uint64_t n, const char* field) {
    need(n, field);
    const uint64_t at = pos_;
    pos_ += n;
    return at;
  }
  bool done() const { return pos_ >= end_; }
  uint64_t pos() const { return pos_; }
  uint64_t remaining() const { return end_ - pos_; }
  [[noreturn]] void fail(const std::string& msg) const { throw McapError(record_offset_, what_ + ": " + msg); }

 private:
  void need(uint64_t n, const char* field) const {
    if (end_ - pos_ < n)
      fail(std::string("field '") + field + "' needs " + std::to_string(n) + " bytes but only " +
           std::to_string(end_ - pos_) + " are left in the record");
  }
  uint64_t take(int n, const char* field) {
    need(static_cast<uint64_t>(n), field);
    const uint64_t v = load_le(base_ + pos_, n);
    pos_ += n;
    return v;
  }
  const uint8_t* base_;
  uint64_t pos_, end_, record_offset_;
  std::string what_;
};

// The output buffer of a decompression: it grows (doubling, up to the chunk's stated size) only as
// the decompressor fills it, so a chunk that claims far more than it holds costs no memory.
class GrowingOutput {
 public:
  explicit GrowingOutput(uint64_t size) : size_(size) { out_.resize(std::min<uint64_t>(size_, kInitial)); }
  // Makes room for more output when the buffer is full and the stated size allows it.
  void reserve_more() {
    if (used_ == out_.size() && out_.size() < size_)
      out_.resize(std::min<uint64_t>(size_, std::max<uint64_t>(kInitial, 2 * out_.size())));
  }
  char* free_space() { return out_.data() + used_; }
  size_t free_bytes() const { return out_.size() - used_; }
  void produced(size_t n) { used_ += n; }
  uint64_t used() const { return used_; }
  std::string take() {
    out_.resize(used_);
    return std::move(out_);
  }

 private:
  static constexpr uint64_t kInitial = 64 * 1024;
  uint64_t size_;
  std::string out_;
  size_t used_ = 0;
};

// Decompresses a chunk's records into exactly `size` bytes; throws McapError at `offset`.
std::string decompress(const std::string& compression, const uint8_t* src, uint64_t n, uint64_t size,
                       uint64_t offset) {
  if (size > kMaxChunkBytes)
    throw McapError(offset, "chunk: uncompressed size " + std::to_string(size) + " is implausible (over 1 GiB)");
  if (compression.empty()) {
    if (n != size)
      throw McapError(offset, "chunk: uncompressed chunk stores " + std::to_string(n) + " bytes but says " +
                                  std::to_string(size));
    return std::string(reinterpret_cast<const char*>(src), n);
  }
  GrowingOutput out(size);
  if (compression == "zstd") {
    const unsigned long long declared = ZSTD_getFrameContentSize(src, n);
    if (declared == ZSTD_CONTENTSIZE_ERROR) throw McapError(offset, "chunk: not a valid zstd frame");
    if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != size)
      throw McapError(offset, "chunk: zstd frame holds " + std::to_string(declared) + " bytes but the chunk says " +
                                  std::to_string(size));
    std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
    if (!ctx) throw McapError(offset, "chunk: cannot create a zstd decompression context");
    ZSTD_inBuffer in{src, static_cast<size_t>(n), 0};
    // Frame after frame until the input is used up; a call that moves nothing ends it early.
    for (;;) {
      out.reserve_more();
      ZSTD_outBuffer o{out.free_space(), out.free_bytes(), 0};
      const size_t in_before = in.pos;
      const size_t ret = ZSTD_decompressStream(ctx.get(), &o, &in);
      if (ZSTD_isError(ret)) throw McapError(offset, std::string("chunk: zstd: ") + ZSTD_getErrorName(ret));
      out.produced(o.pos);
      if (ret == 0 && in.pos == in.size) break;
      if (o.pos == 0 && in.pos == in_before) {
        if (out.used() == size)
          throw McapError(offset, "chunk: zstd frame holds more than the chunk's uncompressed size");
        throw McapError(offset, "chunk: zstd frame ends early");
      }
    }
  } else if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)))
      throw McapError(offset, "chunk: cannot create an lz4 decompression context");
    std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> guard(ctx, &LZ4F_freeDecompressionContext);
    size_t in_pos = 0;
    // Until the frame ends; a call that moves nothing ends it early.
    for (;;) {
      out.reserve_more();
      size_t in_n = n - in_pos, out_n = out.free_bytes();
      const size_t ret = LZ4F_decompress(ctx, out.free_space(), &out_n, src + in_pos, &in_n, nullptr);
      if (LZ4F_isError(ret)) throw McapError(offset, std::string("chunk: lz4: ") + LZ4F_getErrorName(ret));
      in_pos += in_n;
      out.produced(out_n);
      if (ret == 0) break;
      if (in_n == 0 && out_n == 0) {
        if (out.used() == size)
          throw McapError(offset, "chunk: lz4 frame holds more than the chunk's uncompressed size");
        throw McapError(offset, "chunk: lz4 frame ends early");
      }
    }
  } else {
    throw McapError(offset, "chunk: unknown compression '" + compression + "'");
  }
  if (out.used() != size)
    throw McapError(offset, "chunk: decompressed to " + std::to_string(out.used()) + " bytes, expected " +
                                std::to_string(size));
  return out.take();
}

}  // namespace

// The scan over the whole file: records in order, every check on the way.
class McapReader::Parser {
 public:
  Parser(McapReader& r, std::string name) : r_(r), name_(std::move(name)) {}

  void run(ReadMode mode) {
    const std::string& file = r_.buffers_[0];
    b_ = reinterpret_cast<const uint8_t*>(file.data());
    size_ = file.size();
    if (size_ < kMagicSize || std::memcmp(b_, kMagic, kMagicSize) != 0)
      throw McapError(0, name_ + " is not an MCAP file (bad magic)");
    if (mode == ReadMode::kStrict) {
      scan();
      return;
    }
    try {
      scan();
    } catch (const McapError& e) {
      if (!header_seen_) throw;
      r_.defect_ = e.what();
    }
  }

 private:
  enum class Section { kData, kSummary, kSummaryOffsets };

  void scan() {
    uint64_t pos = kMagicSize;
    for (;;) {
      if (pos == size_) throw McapError(pos, "the file ends without a footer (truncated?)");
      if (size_ - pos < kRecordPrefix)
        throw McapError(pos, "the file ends inside a record's opcode and length (truncated?)");
      const uint8_t op = b_[pos];
      const uint64_t len = load_le(b_ + pos + 1, 8);
      if (len > size_ - pos - kRecordPrefix)
        throw McapError(pos, op_name(op) + " record of " + std::to_string(len) +
                                 " bytes runs past the end of the file at " + std::to_string(size_) +
                                 " (truncated or corrupted length)");
      if (!header_seen_ && op != static_cast<uint8_t>(Op::kHeader))
        throw McapError(pos, "expected the header record after the magic, found " + op_name(op));
      Fields f(b_, pos + kRecordPrefix, pos + kRecordPrefix + len, pos, op_name(op) + " record");
      if (op != static_cast<uint8_t>(Op::kMessageIndex) && op != static_cast<uint8_t>(Op::kChunk))
        last_chunk_ = nullptr;
      if (op == static_cast<uint8_t>(Op::kFooter)) {
        footer(f, pos, len);
        return;
      }
      record(op, f, pos, len);
      pos += kRecordPrefix + len;
    }
  }

  void in_data(const Fields& f) const {
    if (section_ != Section::kData) f.fail("only allowed in the data section (before the data end record)");
  }

  void record(uint8_t op, Fields& f, uint64_t pos, uint64_t len) {
    switch (static_cast<Op>(op)) {
      case Op::kHeader:
        if (header_seen_) f.fail("a second header");
        f.str("profile");
        f.str("library");
        header_seen_ = true;
        break;
      case Op::kSchema: schema(f); break;
      case Op::kChannel: channel(f); break;
      case Op::kMessage: {
        in_data(f);
        Ref ref = message(f, 0, pos);
        r_.messages_.push_back(ref);
        ++messages_total_;
        break;
      }
      case Op::kChunk: in_data(f); chunk(f, pos, len); break;
      case Op::kMessageIndex: in_data(f); message_index(f, pos, len); break;
      case Op::kMetadata: {
        in_data(f);
        McapMetadata m;
        m.name = f.str("name");
        m.entries = f.str_map("metadata");
        metadata_at_[pos] = std::make_pair(kRecordPrefix + len, m.name);
        r_.metadata_.push_back(std::move(m));
        break;
      }
      case Op::kAttachment:
        in_data(f);
        break;  // not used by firl: skipped (its CRC is not checked)
      case Op::kDataEnd: {
        in_data(f);
        const uint32_t crc = f.u32("data_section_crc");
        if (crc != 0) {
          const uint32_t actual = crc32(b_, pos);
          if (actual != crc)
            f.fail("data section CRC mismatch (stored " + std::to_string(crc) + ", computed " +
                   std::to_string(actual) + "): the data section is corrupted");
        }
        section_ = Section::kSummary;
        break;
      }
      case Op::kChunkIndex: summary_only(f, pos); chunk_index(f); break;
      case Op::kStatistics: summary_only(f, pos); statistics(f); break;
      case Op::kMetadataIndex: {
        summary_only(f, pos);
        const uint64_t offset = f.u64("offset");
        const uint64_t length = f.u64("length");
        const std::string name = f.str("name");
        auto it = metadata_at_.find(offset);
        if (it == metadata_at_.end() || it->second.first != length || it->second.second != name)
          f.fail("metadata index '" + name + "' does not point at a metadata record of that name and length");
        break;
      }
      case Op::kAttachmentIndex: summary_only(f, pos); break;
      case Op::kSummaryOffset: {
        if (section_ == Section::kData) f.fail("summary offset before the data end record");
        if (section_ == Section::kSummary) {
          section_ = Section::kSummaryOffsets;
          summary_offset_start_ = pos;
        }
        const uint8_t group = f.u8("group_opcode");
        const uint64_t start = f.u64("group_start");
        const uint64_t length = f.u64("group_length");
        offsets_.push_back(Group{group, start, length, pos});
        break;
      }
      default:
        break;  // unknown opcodes are skipped, as the specification asks
    }
    if (section_ == Section::kSummary && op != static_cast<uint8_t>(Op::kDataEnd)) {
      if (summary_start_ == 0) summary_start_ = pos;
      summary_records_.emplace_back(pos, op);
    }
  }

  void summary_only(Fields& f, uint64_t) {
    if (section_ != Section::kSummary) f.fail("only allowed in the summary section");
  }

  void schema(Fields& f) {
    McapSchema s;
    s.id = f.u16("id");
    s.name = f.str("name");
    s.encoding = f.str("encoding");
    s.data = f.str("data");
    if (s.id == 0) f.fail("schema id 0 is reserved");
    auto it = r_.schemas_.find(s.id);
    if (it != r_.schemas_.end()) {
      if (it->second.name != s.name || it->second.encoding != s.encoding || it->second.data != s.data)
        f.fail("schema " + std::to_string(s.id) + " redefined differently");
      return;
    }
    if (section_ != Section::kData) f.fail("schema " + std::to_string(s.id) + " in the summary but not in the data");
    r_.schemas_[s.id] = std::move(s);
  }

  void channel(Fields& f) {
    McapChannel c;
    c.id = f.u16("id");
    c.schema_id = f.u16("schema_id");
    c.topic = f.str("topic");
    c.message_encoding = f.str("message_encoding");
    c.metadata = f.str_map("metadata");
    if (c.schema_id != 0 && r_.schemas_.count(c.schema_id) == 0)
      f.fail("channel " + c.topic + " refers to unknown schema " + std::to_string(c.schema_id));
    auto it = r_.channels_.find(c.id);
    if (it != r_.channels_.end()) {
      if (it->second.schema_id != c.schema_id || it->second.topic != c.topic ||
          it->second.message_encoding != c.message_encoding || it->second.metadata != c.metadata)
        f.fail("channel " + std::to_string(c.id) + " redefined differently");
      return;
    }
    if (section_ != Section::kData) f.fail("channel " + std::to_string(c.id) + " in the summary but not in the data");
    r_.channels_[c.id] = std::move(c);
  }

  // Parses a message record's fields; the payload is the rest of the record.
  Ref message(Fields& f, uint32_t buffer, uint64_t) {
    Ref ref{};
    ref.channel_id = f.u16("channel_id");
    ref.sequence = f.u32("sequence");
    ref.log_time = f.u64("log_time");
    ref.publish_time = f.u64("publish_time");
    if (r_.channels_.count(ref.channel_id) == 0)
      f.fail("message on unknown channel " + std::to_string(ref.channel_id));
    ref.buffer = buffer;
    ref.size = f.remaining();
    ref.offset = f.skip(ref.size, "data");
    return ref;
  }

  void chunk(Fields& f, uint64_t pos, uint64_t len) {
    ChunkSeen c;
    c.offset = pos;
    c.length = kRecordPrefix + len;
    c.start_time = f.u64("message_start_time");
    c.end_time = f.u64("message_end_time");
    c.uncompressed = f.u64("uncompressed_size");
    const uint32_t crc = f.u32("uncompressed_crc");
    c.compression = f.str("compression");
    c.compressed = f.u64("records length");
    const uint64_t at = f.skip(c.compressed, "records");
    if (!f.done()) f.fail("bytes left after the records");
    std::string data = decompress(c.compression, b_ + at, c.compressed, c.uncompressed, pos);
    if (crc != 0) {
      const uint32_t actual = crc32(data.data(), data.size());
      if (actual != crc)
        f.fail("CRC mismatch of the uncompressed records (stored " + std::to_string(crc) + ", computed " +
               std::to_string(actual) + "): the chunk is corrupted");
    }
    // The records inside: schemas, channels, messages.
    const auto* d = reinterpret_cast<const uint8_t*>(data.data());
    const uint32_t buffer = static_cast<uint32_t>(r_.buffers_.size());
    std::vector<Ref> refs;
    uint64_t p = 0;
    while (p < data.size()) {
      const std::string where = "record at byte " + std::to_string(p) + " of the chunk's records";
      if (data.size() - p < kRecordPrefix) throw McapError(pos, "chunk: " + where + " is cut short");
      const uint8_t op = d[p];
      const uint64_t n = load_le(d + p + 1, 8);
      if (n > data.size() - p - kRecordPrefix)
        throw McapError(pos, "chunk: " + where + " (" + op_name(op) + ") runs past the chunk's end");
      Fields inner(d, p + kRecordPrefix, p + kRecordPrefix + n, pos, "chunk: " + where + " (" + op_name(op) + ")");
      if (op == static_cast<uint8_t>(Op::kMessage)) {
        Ref ref = message(inner, buffer, p);
        if (ref.log_time < c.start_time || ref.log_time > c.end_time)
          inner.fail("log time outside the chunk's message time range");
        c.index[ref.channel_id].emplace_back(ref.log_time, p);
        refs.push_back(ref);
      } else if (op == static_cast<uint8_t>(Op::kSchema)) {
        schema(inner);
      } else if (op == static_cast<uint8_t>(Op::kChannel)) {
        channel(inner);
      } else if (op == static_cast<uint8_t>(Op::kChunk) || op == static_cast<uint8_t>(Op::kHeader) ||
                 op == static_cast<uint8_t>(Op::kFooter) || op == static_cast<uint8_t>(Op::kDataEnd)) {
        inner.fail("not allowed inside a chunk");
      }
      p += kRecordPrefix + n;
    }
    // Everything checked: keep the chunk's messages.
    r_.buffers_.push_back(std::move(data));
    r_.messages_.insert(r_.messages_.end(), refs.begin(), refs.end());
    messages_total_ += refs.size();
    ++r_.chunks_read_;
    chunks_.push_back(std::move(c));
    chunk_by_offset_[pos] = chunks_.size() - 1;
    last_chunk_ = &chunks_.back();
  }

  void message_index(Fields& f, uint64_t pos, uint64_t len) {
    if (last_chunk_ == nullptr) f.fail("message index not following a chunk");
    const uint16_t channel = f.u16("channel_id");
    const uint32_t n = f.u32("records length");
    if (n % 16 != 0) f.fail("records length " + std::to_string(n) + " is not a multiple of 16");
    std::vector<std::pair<uint64_t, uint64_t>> entries;
    for (uint32_t i = 0; i < n / 16; ++i) {
      const uint64_t t = f.u64("timestamp");
      entries.emplace_back(t, f.u64("offset"));
    }
    if (!f.done()) f.fail("bytes left after the records");
    auto expected = last_chunk_->index[channel];
    std::sort(expected.begin(), expected.end());
    std::sort(entries.begin(), entries.end());
    if (entries != expected)
      f.fail("message index of channel " + std::to_string(channel) + " does not match the chunk at offset " +
             std::to_string(last_chunk_->offset));
    if (last_chunk_->index_offsets.count(channel) != 0) f.fail("second message index for channel " + std::to_string(channel));
    last_chunk_->index_offsets[channel] = pos;
    last_chunk_->index_length += kRecordPrefix + len;
  }

  void chunk_index(Fields& f) {
    ChunkSeen c;
    c.start_time = f.u64("message_start_time");
    c.end_time = f.u64("message_end_time");
    c.offset = f.u64("chunk_start_offset");
    c.length = f.u64("chunk_length");
    const uint32_t n = f.u32("message_index_offsets length");
    Fields m(b_, f.pos(), f.pos() + n, 0, "");
    f.skip(n, "message_index_offsets");
    if (n % 10 != 0) f.fail("message_index_offsets length is not a multiple of 10");
    for (uint32_t i = 0; i < n / 10; ++i) {
      const uint16_t ch = m.u16("channel");
      c.index_offsets[ch] = m.u64("offset");
    }
    c.index_length = f.u64("message_index_length");
    c.compression = f.str("compression");
    c.compressed = f.u64("compressed_size");
    c.uncompressed = f.u64("uncompressed_size");
    auto it = chunk_by_offset_.find(c.offset);
    if (it == chunk_by_offset_.end()) f.fail("chunk index points at " + std::to_string(c.offset) + ", not at a chunk");
    const ChunkSeen& s = chunks_[it->second];
    if (s.length != c.length || s.start_time != c.start_time || s.end_time != c.end_time ||
        s.compression != c.compression || s.compressed != c.compressed || s.uncompressed != c.uncompressed ||
        s.index_offsets != c.index_offsets || s.index_length != c.index_length)
      f.fail("chunk index does not match the chunk at offset " + std::to_string(c.offset));
    ++chunk_indexes_;
  }

  void statistics(Fields& f) {
    McapStatistics& s = r_.statistics_;
    s.message_count = f.u64("message_count");
    s.schema_count = f.u16("schema_count");
    s.channel_count = f.u32("channel_count");
    s.attachment_count = f.u32("attachment_count");
    s.metadata_count = f.u32("metadata_count");
    s.chunk_count = f.u32("chunk_count");
    s.message_start_time = f.u64("message_start_time");
    s.message_end_time = f.u64("message_end_time");
    const uint32_t n = f.u32("channel_message_counts length");
    if (n % 10 != 0) f.fail("channel_message_counts length is not a multiple of 10");
    for (uint32_t i = 0; i < n / 10; ++i) {
      const uint16_t ch = f.u16("channel");
      s.channel_message_counts[ch] = f.u64("count");
    }
    // Against what the data section holds.
    std::map<uint16_t, uint64_t> counted;
    for (const auto& m : r_.messages_) ++counted[m.channel_id];
    for (auto it = counted.begin(); it != counted.end();) it = it->second == 0 ? counted.erase(it) : std::next(it);
    std::map<uint16_t, uint64_t> stated = s.channel_message_counts;
    for (auto it = stated.begin(); it != stated.end();) it = it->second == 0 ? stated.erase(it) : std::next(it);
    if (s.message_count != messages_total_ || stated != counted)
      f.fail("statistics count " + std::to_string(s.message_count) + " messages but the data section holds " +
             std::to_string(messages_total_));
    if (s.chunk_count != chunks_.size() || s.schema_count != r_.schemas_.size() ||
        s.channel_count != r_.channels_.size() || s.metadata_count != r_.metadata_.size())
      f.fail("statistics counts of chunks, schemas, channels or metadata do not match the data section");
    r_.has_statistics_ = true;
  }

  void footer(Fields& f, uint64_t pos, uint64_t len) {
    const uint64_t summary_start = f.u64("summary_start");
    const uint64_t summary_offset_start = f.u64("summary_offset_start");
    const uint32_t crc = f.u32("summary_crc");
    if (pos + kRecordPrefix + len + kMagicSize != size_)
      throw McapError(pos + kRecordPrefix + len, "expected the closing magic right after the footer");
    if (std::memcmp(b_ + size_ - kMagicSize, kMagic, kMagicSize) != 0)
      throw McapError(size_ - kMagicSize, "bad closing magic");
    if (section_ == Section::kData) f.fail("footer before the data end record");
    if (summary_start != summary_start_)
      f.fail("summary_start " + std::to_string(summary_start) + " but the summary starts at " +
             std::to_string(summary_start_));
    if (summary_offset_start != summary_offset_start_)
      f.fail("summary_offset_start " + std::to_string(summary_offset_start) + " but the summary offsets start at " +
             std::to_string(summary_offset_start_));
    if (crc != 0) {
      const uint64_t from = summary_start != 0 ? summary_start : pos;
      const uint32_t actual = crc32(b_ + from, pos + kRecordPrefix + 16 - from);
      if (actual != crc)
        f.fail("summary CRC mismatch (stored " + std::to_string(crc) + ", computed " + std::to_string(actual) +
               "): the summary is corrupted");
    }
    // Each summary offset covers exactly the records of its group.
    for (const auto& g : offsets_) {
      uint64_t covered = 0;
      for (const auto& [at, op] : summary_records_) {
        if (at < g.start || at >= g.start + g.length) continue;
        if (op != g.op)
          throw McapError(g.record, "summary offset of group " + op_name(g.op) + " covers a " + op_name(op) + " record");
        ++covered;
      }
      if (covered == 0) throw McapError(g.record, "summary offset of group " + op_name(g.op) + " covers no record");
    }
    if (chunk_indexes_ != 0 && chunk_indexes_ != chunks_.size())
      f.fail("the summary indexes " + std::to_string(chunk_indexes_) + " of " + std::to_string(chunks_.size()) +
             " chunks");
    r_.complete_ = true;
  }

  struct Group {
    uint8_t op;
    uint64_t start, length, record;
  };

  McapReader& r_;
  std::string name_;
  const uint8_t* b_ = nullptr;
  uint64_t size_ = 0;
  bool header_seen_ = false;
  Section section_ = Section::kData;
  uint64_t messages_total_ = 0;
  std::vector<ChunkSeen> chunks_;
  std::map<uint64_t, size_t> chunk_by_offset_;
  ChunkSeen* last_chunk_ = nullptr;
  size_t chunk_indexes_ = 0;
  std::map<uint64_t, std::pair<uint64_t, std::string>> metadata_at_;  // offset -> (length, name)
  uint64_t summary_start_ = 0;
  uint64_t summary_offset_start_ = 0;
  std::vector<std::pair<uint64_t, uint8_t>> summary_records_;
  std::vector<Group> offsets_;
};

McapReader McapReader::open(const std::string& path, ReadMode mode) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw McapError(0, "cannot open " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw McapError(0, "cannot read " + path);
  return from_bytes(ss.str(), mode, path);
}

McapReader McapReader::from_bytes(std::string bytes, ReadMode mode, const std::string& name) {
  McapReader r;
  r.buffers_.push_back(std::move(bytes));
  Parser p(r, name);
  p.run(mode);
  return r;
}

const McapChannel* McapReader::channel(const std::string& topic) const {
  for (const auto& [id, c] : channels_)
    if (c.topic == topic) return &c;
  return nullptr;
}

const McapSchema* McapReader::schema(uint16_t id) const {
  auto it = schemas_.find(id);
  return it == schemas_.end() ? nullptr : &it->second;
}

std::vector<McapMessage> McapReader::messages(const std::vector<std::string>& topics) const {
  std::set<uint16_t> wanted;
  for (const auto& [id, c] : channels_)
    if (topics.empty() || std::find(topics.begin(), topics.end(), c.topic) != topics.end()) wanted.insert(id);
  std::vector<McapMessage> out;
  for (const auto& r : messages_) {
    if (wanted.count(r.channel_id) == 0) continue;
    const auto* base = reinterpret_cast<const uint8_t*>(buffers_[r.buffer].data());
    out.push_back(McapMessage{r.channel_id, r.sequence, r.log_time, r.publish_time, base + r.offset,
                              static_cast<size_t>(r.size)});
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const McapMessage& a, const McapMessage& b) { return a.log_time < b.log_time; });
  return out;
}

std::map<std::string, uint64_t> McapReader::counts() const {
  std::map<std::string, uint64_t> out;
  for (const auto& [id, c] : channels_) out[c.topic] = 0;
  for (const auto& r : messages_) ++out[channels_.at(r.channel_id).topic];
  return out;
}

}  // namespace firl::recorder
