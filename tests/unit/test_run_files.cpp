// Unit tests of the coordinator's run-folder files: CSV rows appended whole, a torn last line cut
// off on reopening, and what --resume keeps (finished episodes) and takes out (unfinished ones).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "coordinator/run_files.hpp"

namespace firl::coordinator {
namespace {

namespace fs = std::filesystem;

// A fresh folder for one test.
std::string temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("firl_run_files_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

TEST(CsvWriter, HeaderOnceThenWholeRows) {
  const std::string path = temp_dir("header") + "/steps.csv";
  {
    CsvWriter w;
    EXPECT_EQ(w.open(path, "episode,round"), 0u);
    w.row() << 0 << ',' << 0 << '\n';
    EXPECT_EQ(read(path), "episode,round\n");  // nothing before the commit
    w.commit();
    EXPECT_EQ(read(path), "episode,round\n0,0\n");
  }
  CsvWriter again;  // an existing file: appended, no second header
  again.open(path, "episode,round");
  again.row() << "0,1\n0,2\n";
  again.commit();
  EXPECT_EQ(read(path), "episode,round\n0,0\n0,1\n0,2\n");
}

TEST(CsvWriter, OpeningCutsATornLastLine) {
  const std::string path = temp_dir("torn") + "/steps.csv";
  write(path, "episode,round\n0,0\n0,1\n0,");
  CsvWriter w;
  EXPECT_EQ(w.open(path, "episode,round"), 2u);
  w.row() << "1,0\n";
  w.commit();
  EXPECT_EQ(read(path), "episode,round\n0,0\n0,1\n1,0\n");
}

TEST(CutTornTail, CasesAndLongLines) {
  const std::string dir = temp_dir("cut");
  write(dir + "/whole.csv", "a\nb\n");
  EXPECT_EQ(cut_torn_tail(dir + "/whole.csv"), 0u);
  EXPECT_EQ(read(dir + "/whole.csv"), "a\nb\n");
  write(dir + "/no_newline.csv", "abc");
  EXPECT_EQ(cut_torn_tail(dir + "/no_newline.csv"), 3u);
  EXPECT_EQ(read(dir + "/no_newline.csv"), "");
  EXPECT_EQ(cut_torn_tail(dir + "/missing.csv"), 0u);
  // A torn line longer than the block the search reads at a time.
  const std::string head(5000, 'x'), tail(9000, 'y');
  write(dir + "/long.csv", head + "\n" + tail);
  EXPECT_EQ(cut_torn_tail(dir + "/long.csv"), 9000u);
  EXPECT_EQ(read(dir + "/long.csv"), head + "\n");
}

TEST(Resume, FinishedEpisodesIgnoreATornRow) {
  const std::string path = temp_dir("finished") + "/episodes.csv";
  EXPECT_TRUE(finished_episodes(path).empty());
  write(path, "episode,steps\n0,20\n3,20\n4,2");
  EXPECT_EQ(finished_episodes(path), (std::set<uint32_t>{0, 3}));
}

TEST(Resume, KeepEpisodesDropsUnfinishedRows) {
  const std::string path = temp_dir("keep") + "/steps.csv";
  write(path, "episode,round\n0,0\n0,1\n1,0\n1,1\n2,0\n2,");
  EXPECT_EQ(keep_episodes(path, {0, 1}), 2u);
  EXPECT_EQ(read(path), "episode,round\n0,0\n0,1\n1,0\n1,1\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  // Nothing to drop: the file is not rewritten.
  const auto before = fs::last_write_time(path);
  EXPECT_EQ(keep_episodes(path, {0, 1}), 0u);
  EXPECT_EQ(fs::last_write_time(path), before);
  // No episode finished: only the header stays.
  EXPECT_EQ(keep_episodes(path, {}), 4u);
  EXPECT_EQ(read(path), "episode,round\n");
  EXPECT_EQ(keep_episodes(path + ".missing", {}), 0u);
}

}  // namespace
}  // namespace firl::coordinator
