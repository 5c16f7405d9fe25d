#include "dds/thread_id.hpp"

#include <dlfcn.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>

namespace {

using SyscallFn = long (*)(long, ...);

// The C library's syscall(). Resolved on first use without a function-local static: a static's
// guard may itself wait on a futex through syscall(), which would come back here.
std::atomic<SyscallFn> g_libc_syscall{nullptr};

SyscallFn libc_syscall() {
  SyscallFn fn = g_libc_syscall.load(std::memory_order_acquire);
  if (fn == nullptr) {
    fn = reinterpret_cast<SyscallFn>(::dlsym(RTLD_NEXT, "syscall"));
    if (fn == nullptr) {  // no C library after this executable: nothing can work
      std::fputs("firl: dlsym(RTLD_NEXT, \"syscall\") found no C library syscall()\n", stderr);
      std::abort();
    }
    g_libc_syscall.store(fn, std::memory_order_release);
  }
  return fn;
}

// Resolved before main() too, so that a first call from a signal handler finds it (dlsym is not
// async-signal-safe); a call before this constructor resolves it itself.
__attribute__((constructor)) void resolve_libc_syscall() { (void)libc_syscall(); }

// This thread's kernel id, 0 until the first SYS_gettid on the thread.
thread_local long t_tid = 0;

// The child of a fork() runs the forking thread under a new id. (vfork(), _Fork() and raw clone()
// run no atfork handlers; nothing in firl makes a child that way and then calls syscall().)
void forget_tid_in_child() { t_tid = 0; }
const int kAtFork = pthread_atfork(nullptr, nullptr, forget_tid_in_child);

}  // namespace

// Every syscall() call of this process comes here: its libraries' through the dynamic linker.
// Like the C library's, it passes on six argument words whatever the call's number: the kernel
// uses only as many as the call has. Those beyond a caller's arguments are its registers and
// stack, read but never used, so AddressSanitizer is told not to check the reads (it reports a
// stack-buffer-underflow for a call of fewer than six arguments).
extern "C" __attribute__((no_sanitize("address"))) long syscall(long number, ...) noexcept {
  if (number == SYS_gettid) {
    if (t_tid == 0) t_tid = libc_syscall()(SYS_gettid);
    return t_tid;
  }
  va_list ap;
  va_start(ap, number);
  long a[6];
  for (long& x : a) x = va_arg(ap, long);
  va_end(ap);
  return libc_syscall()(number, a[0], a[1], a[2], a[3], a[4], a[5]);
}

namespace firl::dds {

bool thread_id_cached() {
  (void)kAtFork;
  return ::dlsym(RTLD_DEFAULT, "syscall") == reinterpret_cast<void*>(&::syscall);
}

}  // namespace firl::dds
