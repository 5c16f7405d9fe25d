// The coordinator's metrics files in a run folder (steps.csv, episodes.csv, trace.csv): appended
// row by row while a run goes on, readable at any time, and left whole when the coordinator is
// killed. A restarted coordinator (--resume) continues the same files: it finds the episodes
// already finished and takes the rows of an unfinished one out again.
#pragma once

#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace firl::coordinator {

// Appends rows to a CSV file, writing the header when the file is new. Rows are gathered in
// memory and reach the file in one write per commit(), so a process killed between commits
// leaves whole rows only; a torn last line (a kill inside that very write) is cut off when the
// file is opened again.
class CsvWriter {
 public:
  // Opens `path` for appending. Returns the bytes of a torn last line it cut off (0 normally).
  // Throws std::runtime_error when the file cannot be written.
  size_t open(const std::string& path, const std::string& header);
  bool is_open() const { return out_.is_open(); }
  // The rows of the next commit; each must end with '\n'.
  std::ostringstream& row() { return pending_; }
  // Writes the rows gathered since the last commit and flushes. Throws std::runtime_error.
  void commit();
  // Closes the file (rows not committed are dropped); open() may then be called again.
  void close();

 private:
  std::string path_;
  std::ofstream out_;
  std::ostringstream pending_;
};

// Cuts off a last line that has no newline (a row torn by a kill). Returns the bytes cut; 0
// when the file is missing, empty or ends with a newline.
size_t cut_torn_tail(const std::string& path);

// The episode numbers (first column) of the rows of an episodes.csv; a missing file has none.
// Rows whose first field is not a number are skipped.
std::set<uint32_t> finished_episodes(const std::string& episodes_csv);

// Rewrites a CSV whose first column is the episode (steps.csv, trace.csv) without the rows of
// episodes outside `keep`; the header stays. Written through a temporary file and a rename, so
// the file is either the old one or the new one. Returns the rows taken out (0: file untouched).
// Throws std::runtime_error when it cannot write.
size_t keep_episodes(const std::string& csv, const std::set<uint32_t>& keep);

}  // namespace firl::coordinator
