// dds/thread_id.hpp: syscall(SYS_gettid) answered from a per-thread cache, as Fast DDS's
// lock-ownership asserts call it; every other system call handed on with its arguments and errno.
#include <gtest/gtest.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <set>
#include <thread>
#include <vector>

#include "dds/thread_id.hpp"

namespace {
long cached_tid() { return ::syscall(SYS_gettid); }
long kernel_tid() { return static_cast<long>(::gettid()); }  // glibc's own system call, not syscall()
}  // namespace

TEST(ThreadIdCache, IsTheSyscallFastDdsCalls) { EXPECT_TRUE(firl::dds::thread_id_cached()); }

TEST(ThreadIdCache, EachThreadGetsItsOwnId) {
  EXPECT_EQ(cached_tid(), kernel_tid());
  EXPECT_EQ(cached_tid(), kernel_tid());  // from the cache now
  std::vector<long> ids(6, 0);
  std::vector<int> same(ids.size(), 0);  // not vector<bool>: its bits share words across threads
  std::vector<std::thread> threads;
  for (size_t i = 0; i < ids.size(); ++i)
    threads.emplace_back([&, i] {
      ids[i] = cached_tid();
      same[i] = cached_tid() == ids[i] && ids[i] == kernel_tid();
    });
  for (auto& t : threads) t.join();
  std::set<long> distinct(ids.begin(), ids.end());
  distinct.insert(kernel_tid());
  EXPECT_EQ(distinct.size(), ids.size() + 1);
  for (size_t i = 0; i < ids.size(); ++i) EXPECT_TRUE(same[i]) << "thread " << i;
}

TEST(ThreadIdCache, AForkedChildGetsItsNewId) {
  const long parent = cached_tid();  // fills this thread's cache, which the child inherits
  ASSERT_EQ(parent, kernel_tid());
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) ::_exit(cached_tid() == kernel_tid() && cached_tid() != parent ? 0 : 1);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child was answered its parent's thread id";
}

TEST(ThreadIdCache, OtherCallsKeepTheirArgumentsResultsAndErrno) {
  EXPECT_EQ(::syscall(SYS_getpid), ::getpid());
  errno = 0;
  EXPECT_EQ(::syscall(SYS_close, -1), -1);
  EXPECT_EQ(errno, EBADF);
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const char out[] = "firl";
  EXPECT_EQ(::syscall(SYS_write, fds[1], out, sizeof out), static_cast<long>(sizeof out));
  char in[sizeof out] = {};
  EXPECT_EQ(::syscall(SYS_read, fds[0], in, sizeof in), static_cast<long>(sizeof in));
  EXPECT_STREQ(in, out);
  ::close(fds[0]);
  ::close(fds[1]);
}
