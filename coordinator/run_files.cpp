#include "coordinator/run_files.hpp"

#include <filesystem>
#include <stdexcept>
#include <vector>

namespace firl::coordinator {

namespace fs = std::filesystem;

namespace {
// The episode number a CSV line starts with, or false (header, empty or malformed line).
bool leading_episode(const std::string& line, uint32_t& episode) {
  const size_t end = line.find(',');
  const std::string first = line.substr(0, end);
  if (first.empty() || first.size() > 9 || first.find_first_not_of("0123456789") != std::string::npos) return false;
  episode = static_cast<uint32_t>(std::stoul(first));
  return true;
}
}  // namespace

size_t CsvWriter::open(const std::string& path, const std::string& header) {
  path_ = path;
  const size_t cut = cut_torn_tail(path);
  std::error_code ec;
  const bool fresh = !fs::exists(path, ec) || fs::file_size(path, ec) == 0;
  out_.open(path, std::ios::app | std::ios::binary);
  if (!out_) throw std::runtime_error("cannot write " + path);
  if (fresh) {
    pending_ << header << '\n';
    commit();
  }
  return cut;
}

void CsvWriter::close() {
  pending_.str("");
  if (out_.is_open()) out_.close();
  out_.clear();
}

void CsvWriter::commit() {
  const std::string rows = pending_.str();
  pending_.str("");
  if (rows.empty()) return;
  // One write of whole rows, then out to the kernel: a reader or a kill sees whole rows.
  out_.write(rows.data(), static_cast<std::streamsize>(rows.size()));
  out_.flush();
  if (!out_) throw std::runtime_error("cannot write " + path_);
}

size_t cut_torn_tail(const std::string& path) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (ec || size == 0) return 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) return 0;
  // Look backwards, a block at a time, for the last newline.
  constexpr uintmax_t kBlock = 4096;
  std::vector<char> buf(kBlock);
  uintmax_t end = size;
  uintmax_t keep = 0;  // bytes up to and including the last newline
  bool found = false;
  while (end > 0 && !found) {
    const uintmax_t begin = end > kBlock ? end - kBlock : 0;
    in.seekg(static_cast<std::streamoff>(begin));
    in.read(buf.data(), static_cast<std::streamsize>(end - begin));
    if (!in) return 0;
    for (uintmax_t i = end - begin; i-- > 0;)
      if (buf[i] == '\n') {
        keep = begin + i + 1;
        found = true;
        break;
      }
    end = begin;
  }
  if (keep == size) return 0;
  in.close();
  fs::resize_file(path, keep, ec);
  if (ec) throw std::runtime_error("cannot cut the torn last line of " + path + ": " + ec.message());
  return static_cast<size_t>(size - keep);
}

std::set<uint32_t> finished_episodes(const std::string& episodes_csv) {
  std::set<uint32_t> out;
  std::ifstream in(episodes_csv);
  for (std::string line; std::getline(in, line);) {
    if (in.eof()) break;  // a last line without its newline is torn: not finished
    uint32_t ep = 0;
    if (leading_episode(line, ep)) out.insert(ep);
  }
  return out;
}

size_t keep_episodes(const std::string& csv, const std::set<uint32_t>& keep) {
  std::ifstream in(csv, std::ios::binary);
  if (!in) return 0;
  std::string kept;
  size_t dropped = 0;
  bool header = true;
  for (std::string line; std::getline(in, line);) {
    const bool whole = !in.eof();  // a last line without its newline is torn
    uint32_t ep = 0;
    if (header) {
      header = false;
      if (whole && !leading_episode(line, ep)) {
        kept += line + '\n';
        continue;
      }
    }
    if (whole && leading_episode(line, ep) && keep.count(ep)) {
      kept += line + '\n';
    } else {
      ++dropped;
    }
  }
  in.close();
  if (dropped == 0) return 0;
  const std::string tmp = csv + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << kept;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  std::error_code ec;
  fs::rename(tmp, csv, ec);
  if (ec) throw std::runtime_error("cannot replace " + csv + ": " + ec.message());
  return dropped;
}

}  // namespace firl::coordinator
