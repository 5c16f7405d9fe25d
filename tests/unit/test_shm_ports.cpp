// launch::remove_stale_shm_files: Fast DDS port files and their mutexes, and data-sharing
// segments, that no process maps go; a mapped port (and its mutex with it), a mapped segment and
// unrelated files stay.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "launch/supervisor.hpp"

namespace fs = std::filesystem;

TEST(ShmPorts, UnmappedPortsGoMappedOnesStay) {
  const fs::path dir = fs::temp_directory_path() / ("firl_shm_ports_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"fastrtps_port7001", "sem.fastrtps_port7001_mutex", "fastrtps_port7002",
                        "sem.fastrtps_port7002_mutex", "sem.fastrtps_port7003_mutex", "fastrtps_0a1b2c3d4e5f6071",
                        "fastrtps_port7004_extra", "other",
                        "fast_datasharing_01.0f.78.fd.00.28.c7.27.00.00.00.00_0.0.4.4",
                        "fast_datasharing_01.0f.78.fd.00.28.c7.27.00.00.00.00_0.0.6.3"})
    std::ofstream(dir / f) << std::string(4096, 'x');
  // Port 7002 is in use: this process maps it.
  const int fd = ::open((dir / "fastrtps_port7002").c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  void* m = ::mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd, 0);
  ASSERT_NE(m, MAP_FAILED);
  // So is the second data-sharing segment (a live writer's pool).
  const int fd_ds = ::open((dir / "fast_datasharing_01.0f.78.fd.00.28.c7.27.00.00.00.00_0.0.6.3").c_str(), O_RDWR);
  ASSERT_GE(fd_ds, 0);
  void* m_ds = ::mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd_ds, 0);
  ASSERT_NE(m_ds, MAP_FAILED);

  EXPECT_EQ(firl::launch::remove_stale_shm_files(dir.string()), 4u);
  EXPECT_FALSE(fs::exists(dir / "fast_datasharing_01.0f.78.fd.00.28.c7.27.00.00.00.00_0.0.4.4"));
  EXPECT_TRUE(fs::exists(dir / "fast_datasharing_01.0f.78.fd.00.28.c7.27.00.00.00.00_0.0.6.3"));
  EXPECT_FALSE(fs::exists(dir / "fastrtps_port7001"));
  EXPECT_FALSE(fs::exists(dir / "sem.fastrtps_port7001_mutex"));
  EXPECT_FALSE(fs::exists(dir / "sem.fastrtps_port7003_mutex"));  // its port is gone already
  EXPECT_TRUE(fs::exists(dir / "fastrtps_port7002"));
  EXPECT_TRUE(fs::exists(dir / "sem.fastrtps_port7002_mutex"));  // goes only with its port
  EXPECT_TRUE(fs::exists(dir / "fastrtps_0a1b2c3d4e5f6071"));   // a segment: fastdds shm clean's
  EXPECT_TRUE(fs::exists(dir / "fastrtps_port7004_extra"));
  EXPECT_TRUE(fs::exists(dir / "other"));

  ::munmap(m, 4096);
  ::close(fd);
  ::munmap(m_ds, 4096);
  ::close(fd_ds);
  EXPECT_EQ(firl::launch::remove_stale_shm_files(dir.string()), 3u);  // now unused: port 7002 and the pool go
  EXPECT_FALSE(fs::exists(dir / "fast_datasharing_01.0f.78.fd.00.28.c7.27.00.00.00.00_0.0.6.3"));
  fs::remove_all(dir);
}
