// The kernel thread id served from a per-thread cache to Fast DDS's lock-ownership asserts.
//
// Debian builds Fast DDS 2.9 without NDEBUG, so its debug checks are compiled in: every method
// of a reliable reader's WriterProxy asserts that the reader's mutex is held by the calling
// thread, comparing the mutex's owner with syscall(SYS_gettid). Fast DDS calls them once per
// sequence number of a GAP (the writer-side filters' and the discovery server's), per heartbeat
// and per sample handed on: at N = 200 the agents made ~185 000 of these system calls a second,
// eight times all their other system calls together, at 0.94 us each on this machine's VMs
// (bench/HISTORY.md, session 23).
//
// thread_id.cpp defines syscall() in every executable that makes a dds::Participant (every firl
// process that uses DDS; Participant's constructor links it in). Fast DDS's calls
// reach it (an executable's definitions come first in the dynamic linker's lookup): it answers
// SYS_gettid from a thread-local cache filled by the first call on each thread, and hands every
// other call to the C library's syscall() unchanged, errno included. A thread's id never changes,
// except in the child of a fork(), whose cache a pthread_atfork handler clears.
#pragma once

namespace firl::dds {

// True when syscall(SYS_gettid), as Fast DDS calls it, is answered by the cache of
// thread_id.cpp, i.e. this process's syscall() is firl's. Participant construction calls it,
// which also makes every executable that makes a participant link the cache in.
bool thread_id_cached();

}  // namespace firl::dds
