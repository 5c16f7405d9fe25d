// The machine's floor under firl's synchronous round: N agent processes and one coordinator
// process exchange one round's messages as plain UDP datagrams on 127.0.0.1, with no DDS and no
// work. Each round the coordinator sends every agent a perception; an agent that has its
// perception sends its export to K other agents, and once it has the K exports of the round sends
// the coordinator a decision; the coordinator starts the next round when it has all N decisions.
// That is firl's pattern (2 + 2K datagrams per agent and round, one process per agent, blocking
// reads), so what this costs per agent and per datagram as N grows is what the machine charges
// for N processes on its cores, whatever the middleware.
//
// Prints one row per N (medians over --repeats runs, interleaved across N), with each figure's
// ratio to the first N's.
// With --touch KB every agent also walks KB of its own memory (one write per cache line) for each
// datagram it takes: a stand-in for a middleware's per-message working set, to see what the
// machine's caches charge when N processes take turns on its cores. --stride B writes once per B
// bytes instead (a multiple of 64): --touch 2048 --stride 4096 writes the 512 lines of --touch 32
// on 512 pages instead of 8, to tell a cost per cache line from one per page (TLB, page tables).
// --chase visits those lines in a random cycle, each read giving the next line's place (a chain
// of dependent loads, as a middleware's lists, maps and pointers are), which the hardware cannot
// prefetch as it does the sequential walk's.
// Usage: bench_floor [--agents 25,50,100,200] [--neighbours K] [--seconds S] [--repeats R]
//                    [--bytes PERCEPTION,EXPORT,DECISION] [--touch KB] [--stride B] [--chase]
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

enum Kind : uint32_t { kPerception = 1, kExport = 2, kDecision = 3 };
// Perception flags: the agent starts or ends its timed window, or stops.
enum Flag : uint32_t { kNone = 0, kMarkStart = 1, kStop = 2 };

struct Header {
  uint32_t kind;
  uint32_t round;
  uint32_t flag;
  uint32_t from;
};

struct Options {
  std::vector<int> agents{25, 50, 100, 200};
  int neighbours = 7;
  double seconds = 4.0;
  int repeats = 3;
  // firl's messages on the wire, roughly (idl/firl.idl with a neighbourhood of 7, and RTPS's headers).
  std::size_t perception_bytes = 360, export_bytes = 200, decision_bytes = 160;
  std::size_t touch_bytes = 0;  // memory an agent walks per datagram it takes
  std::size_t touch_stride = 64;  // one write per this many bytes of it
  bool chase = false;              // in a random cycle of dependent loads, not in address order
};

// An agent's working set: `bytes` of its own memory, walked once per datagram with one write per
// `stride` bytes, in address order or (chase) in a random cycle whose every line holds the place
// of the next. Volatile, so the walk is not optimised away.
[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

class WorkingSet {
 public:
  // `bytes` a multiple of `stride`, `stride` of 64 (parse() checks both).
  WorkingSet(std::size_t bytes, std::size_t stride, bool chase, uint32_t seed)
      : step_(stride / sizeof(uint64_t)), lines_(bytes / stride), mem_(std::max<std::size_t>(lines_, 1) * step_),
        chase_(chase) {
    if (!chase_ || lines_ == 0) return;
    // Sattolo's shuffle: one cycle through every line.
    std::vector<uint64_t> next(lines_);
    for (std::size_t i = 0; i < lines_; ++i) next[i] = i;
    std::mt19937_64 rng(seed);
    for (std::size_t i = lines_ - 1; i > 0; --i) std::swap(next[i], next[std::uniform_int_distribution<std::size_t>(0, i - 1)(rng)]);
    for (std::size_t i = 0; i < lines_; ++i) mem_[i * step_] = next[i];
    // The chain must come back to its start after visiting every line once, not before.
    std::size_t visited = 0;
    uint64_t at = 0;
    do {
      at = mem_[at * step_];
      ++visited;
    } while (at != 0 && visited <= lines_);
    if (visited != lines_) fail("--chase: the chain visits " + std::to_string(visited) + " of " + std::to_string(lines_) + " lines");
  }
  void walk() {
    volatile uint64_t* m = mem_.data();
    if (!chase_) {
      for (std::size_t i = 0; i < lines_; ++i) m[i * step_] = m[i * step_] + 1;
      return;
    }
    uint64_t at = 0;
    for (std::size_t i = 0; i < lines_; ++i) {
      volatile uint64_t* line = m + at * step_;
      line[1] = line[1] + 1;  // a write beside the link
      at = line[0];
    }
  }

 private:
  std::size_t step_, lines_;  // step_: a stride in uint64_t
  std::vector<uint64_t> mem_;
  bool chase_;
};

double cpu_seconds(const rusage& ru) {
  return double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
}

// What an agent process spent: CPU seconds, and the times it blocked (voluntary context switches).
struct Usage {
  double cpu = 0, wakes = 0;
};

Usage self_usage() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return {cpu_seconds(ru), double(ru.ru_nvcsw)};
}

double self_cpu() { return self_usage().cpu; }

struct Endpoint {
  int fd = -1;
  sockaddr_in addr{};
};

Endpoint bound_socket() {
  Endpoint e;
  e.fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (e.fd < 0) fail(std::string("socket: ") + std::strerror(errno));
  const int buf = 4 << 20;  // as much as net.core.rmem_max allows: N decisions arrive at once
  ::setsockopt(e.fd, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
  e.addr.sin_family = AF_INET;
  e.addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  e.addr.sin_port = 0;
  if (::bind(e.fd, reinterpret_cast<const sockaddr*>(&e.addr), sizeof e.addr) != 0)
    fail(std::string("bind 127.0.0.1: ") + std::strerror(errno));
  socklen_t len = sizeof e.addr;
  ::getsockname(e.fd, reinterpret_cast<sockaddr*>(&e.addr), &len);
  return e;
}

void send_to(int fd, const sockaddr_in& to, std::vector<char>& buf, const Header& h) {
  std::memcpy(buf.data(), &h, sizeof h);
  while (::sendto(fd, buf.data(), buf.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) < 0) {
    if (errno != EINTR && errno != ENOBUFS && errno != EAGAIN) fail(std::string("sendto: ") + std::strerror(errno));
  }
}

// One agent process: `successors` get its exports. Its usage over the timed window goes to *out.
[[noreturn]] void agent_main(uint32_t id, const Endpoint& self, const sockaddr_in& coordinator,
                             const std::vector<sockaddr_in>& successors, const Options& opt, Usage* out) {
  std::vector<char> in(64 * 1024), exp(opt.export_bytes), dec(opt.decision_bytes);
  WorkingSet working(opt.touch_bytes, opt.touch_stride, opt.chase, id + 1);
  uint32_t round = 0, pending[2] = {0, 0};
  bool perceived = false;
  Usage start;
  const auto k = static_cast<uint32_t>(successors.size());
  for (;;) {
    const ssize_t n = ::recv(self.fd, in.data(), in.size(), 0);
    if (n < static_cast<ssize_t>(sizeof(Header))) {
      if (n < 0 && errno == EINTR) continue;
      std::_Exit(3);
    }
    Header h;
    std::memcpy(&h, in.data(), sizeof h);
    working.walk();
    if (h.kind == kPerception) {
      if (h.flag == kStop) {
        const Usage end = self_usage();
        *out = Usage{end.cpu - start.cpu, end.wakes - start.wakes};
        std::_Exit(0);
      }
      if (h.flag == kMarkStart) start = self_usage();
      round = h.round;
      perceived = true;
      for (const sockaddr_in& to : successors) send_to(self.fd, to, exp, Header{kExport, round, kNone, id});
    } else if (h.kind == kExport) {
      ++pending[h.round & 1];
    }
    if (perceived && pending[round & 1] >= k) {
      pending[round & 1] -= k;
      perceived = false;
      send_to(self.fd, coordinator, dec, Header{kDecision, round, kNone, id});
    }
  }
}

struct Result {
  double rounds_per_s = 0, cpu_s_per_round = 0;  // the whole swarm's CPU (coordinator included)
  double util = 0;                               // CPU over wall time (cores busy)
  double wakes_per_agent_round = 0;              // an agent's voluntary context switches
};

Result run_once(int agents, const Options& opt) {
  const int k = std::min(opt.neighbours, agents - 1);
  Endpoint coord = bound_socket();
  std::vector<Endpoint> ends;
  for (int i = 0; i < agents; ++i) ends.push_back(bound_socket());
  void* shared = ::mmap(nullptr, sizeof(Usage) * agents, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shared == MAP_FAILED) fail("mmap");
  auto* usage = static_cast<Usage*>(shared);
  std::vector<pid_t> pids;
  auto kill_all = [&] {
    for (pid_t p : pids) ::kill(p, SIGKILL);
    for (pid_t p : pids) ::waitpid(p, nullptr, 0);
    pids.clear();
  };
  for (int i = 0; i < agents; ++i) {
    std::vector<sockaddr_in> successors;
    for (int j = 1; j <= k; ++j) successors.push_back(ends[(i + j) % agents].addr);
    const pid_t pid = ::fork();
    if (pid < 0) {
      kill_all();
      fail(std::string("fork: ") + std::strerror(errno));
    }
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() == 1) std::_Exit(5);  // the parent died before the death signal was set
      try {
        agent_main(static_cast<uint32_t>(i), ends[i], coord.addr, successors, opt, &usage[i]);
      } catch (const std::exception& e) {  // never unwind into the parent's code in a child
        std::fprintf(stderr, "bench_floor: agent %d: %s\n", i, e.what());
        std::_Exit(4);
      }
    }
    pids.push_back(pid);
  }
  std::vector<char> per(opt.perception_bytes), in(64 * 1024);
  Result r;
  try {
    uint32_t round = 0;
    auto one_round = [&](uint32_t flag) {
      for (int i = 0; i < agents; ++i) send_to(coord.fd, ends[i].addr, per, Header{kPerception, round, flag, 0});
      for (int got = 0; got < agents;) {
        pollfd p{coord.fd, POLLIN, 0};
        const int polled = ::poll(&p, 1, 5000);
        if (polled < 0) {
          if (errno == EINTR) continue;
          fail(std::string("poll: ") + std::strerror(errno));
        }
        if (polled == 0)
          fail("round " + std::to_string(round) + ": " + std::to_string(agents - got) +
               " decisions missing after 5 s (a datagram lost? check net.core.rmem_max)");
        const ssize_t n = ::recv(coord.fd, in.data(), in.size(), 0);
        Header h;
        if (n >= static_cast<ssize_t>(sizeof h)) {
          std::memcpy(&h, in.data(), sizeof h);
          if (h.kind == kDecision && h.round == round) ++got;
        }
      }
      ++round;
    };
    for (int w = 0; w < 50; ++w) one_round(kNone);  // the caches and run queues settle
    const double cpu0 = self_cpu();
    const auto t0 = Clock::now();
    one_round(kMarkStart);
    uint32_t timed = 1;
    while (std::chrono::duration<double>(Clock::now() - t0).count() < opt.seconds) {
      one_round(kNone);
      ++timed;
    }
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    double total_cpu = self_cpu() - cpu0;
    for (int i = 0; i < agents; ++i) send_to(coord.fd, ends[i].addr, per, Header{kPerception, round, kStop, 0});
    bool all_ok = true;
    while (!pids.empty()) {  // a pid reaped leaves the list at once: kill_all() must not signal it
      int status = 0;
      ::waitpid(pids.back(), &status, 0);
      pids.pop_back();
      all_ok = all_ok && WIFEXITED(status) && WEXITSTATUS(status) == 0;
    }
    if (!all_ok) fail("an agent process failed (exit status other than 0)");
    double wakes = 0;
    for (int i = 0; i < agents; ++i) total_cpu += usage[i].cpu, wakes += usage[i].wakes;
    r.rounds_per_s = timed / wall;
    r.wakes_per_agent_round = wakes / agents / timed;
    r.cpu_s_per_round = total_cpu / timed;
    r.util = total_cpu / wall;
  } catch (...) {
    kill_all();
    throw;
  }
  ::munmap(shared, sizeof(Usage) * agents);
  for (Endpoint& e : ends) ::close(e.fd);
  ::close(coord.fd);
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, ',');) out.push_back(part);
  return out;
}

long parse_int(const std::string& flag, const std::string& v, long lo, long hi) {
  char* end = nullptr;
  errno = 0;
  const long x = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || x < lo || x > hi)
    fail(flag + ": '" + v + "' is not a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: bench_floor [--agents 25,50,100,200] [--neighbours K] [--seconds S] [--repeats R]\n"
          "                   [--bytes PERCEPTION,EXPORT,DECISION] [--touch KB] [--stride B] [--chase]\n");
      std::exit(0);
    }
    if (a == "--chase") {
      o.chase = true;
      continue;
    }
    if (i + 1 >= argc) fail("missing value after " + a);
    const std::string v = argv[++i];
    if (a == "--agents") {
      o.agents.clear();
      for (const std::string& n : split(v)) o.agents.push_back(static_cast<int>(parse_int(a, n, 2, 2000)));
      if (o.agents.empty()) fail("--agents: no agent count given");
    } else if (a == "--neighbours") {
      o.neighbours = static_cast<int>(parse_int(a, v, 1, 64));
    } else if (a == "--seconds") {
      char* end = nullptr;
      o.seconds = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !(o.seconds > 0 && o.seconds <= 600)) fail("--seconds: '" + v + "' is not in (0, 600]");
    } else if (a == "--repeats") {
      o.repeats = static_cast<int>(parse_int(a, v, 1, 100));
    } else if (a == "--bytes") {
      const auto parts = split(v);
      if (parts.size() != 3) fail("--bytes: expected PERCEPTION,EXPORT,DECISION, got '" + v + "'");
      o.perception_bytes = static_cast<std::size_t>(parse_int(a, parts[0], sizeof(Header), 60000));
      o.export_bytes = static_cast<std::size_t>(parse_int(a, parts[1], sizeof(Header), 60000));
      o.decision_bytes = static_cast<std::size_t>(parse_int(a, parts[2], sizeof(Header), 60000));
    } else if (a == "--touch") {
      o.touch_bytes = static_cast<std::size_t>(parse_int(a, v, 0, 64 * 1024)) * 1024;
    } else if (a == "--stride") {
      o.touch_stride = static_cast<std::size_t>(parse_int(a, v, 64, 1 << 20));
      if (o.touch_stride % 64 != 0) fail("--stride: '" + v + "' is not a multiple of 64");
    } else {
      fail("unknown option " + a);
    }
  }
  if (o.touch_bytes % o.touch_stride != 0)
    fail("--touch: " + std::to_string(o.touch_bytes / 1024) + " KB is not a whole number of --stride " +
         std::to_string(o.touch_stride) + " bytes");
  if (o.chase && o.touch_bytes == 0) fail("--chase: give the memory to walk with --touch KB");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options opt = parse(argc, argv);
    WorkingSet(opt.touch_bytes, opt.touch_stride, opt.chase, 1);  // its checks, here rather than in each agent
    const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
    std::printf("machine: %ld cores; UDP on 127.0.0.1, one process per agent, %d exports (at most N - 1) out and in per agent and round, "
                "datagrams of %zu/%zu/%zu bytes, %zu KB walked per datagram taken (a write per %zu bytes%s); %.1f s per run, medians of %d runs "
                "interleaved across N\n",
                cores, opt.neighbours, opt.perception_bytes, opt.export_bytes, opt.decision_bytes,
                opt.touch_bytes / 1024, opt.touch_stride, opt.chase ? ", in a random chain" : "", opt.seconds, opt.repeats);
    std::fflush(stdout);  // the header before stderr's progress lines
    std::vector<std::vector<Result>> runs(opt.agents.size());
    for (int rep = 0; rep < opt.repeats; ++rep) {
      for (std::size_t i = 0; i < opt.agents.size(); ++i) {
        runs[i].push_back(run_once(opt.agents[i], opt));
        std::fprintf(stderr, "  run %d/%d, N = %d: %.1f rounds/s\n", rep + 1, opt.repeats, opt.agents[i],
                     runs[i].back().rounds_per_s);
      }
    }
    std::printf("%-6s %10s %16s %8s %18s %8s %16s %8s %6s %18s\n", "N", "rounds/s", "us/round/agent", "ratio",
                "cpu_us/agent-round", "ratio", "cpu_us/datagram", "ratio", "cores", "wakes/agent-round");
    double base_wall = 0, base_cpu = 0, base_msg = 0;
    for (std::size_t i = 0; i < opt.agents.size(); ++i) {
      const int n = opt.agents[i];
      const int k = std::min(opt.neighbours, n - 1);
      std::vector<double> rate, cpu, util, wakes;
      for (const Result& r : runs[i]) {
        rate.push_back(r.rounds_per_s);
        cpu.push_back(r.cpu_s_per_round);
        util.push_back(r.util);
        wakes.push_back(r.wakes_per_agent_round);
      }
      const double rps = median(rate);
      const double wall_us = 1e6 / (rps * n);
      const double cpu_us = 1e6 * median(cpu) / n;
      const double msg_us = cpu_us / (2.0 + 2.0 * k);  // a datagram sent or taken, as bench/README counts
      if (i == 0) base_wall = wall_us, base_cpu = cpu_us, base_msg = msg_us;
      std::printf("%-6d %10.1f %16.2f %7.2fx %18.2f %7.2fx %16.2f %7.2fx %6.2f %18.2f\n", n, rps, wall_us,
                  wall_us / base_wall, cpu_us, cpu_us / base_cpu, msg_us, msg_us / base_msg, median(util), median(wakes));
    }
    std::printf("(us/round/agent: wall time per agent and round; cpu_us: user+sys of every process, the coordinator's "
                "included, per agent and round and per datagram an agent sends or takes (2 + 2 x min(%d, N - 1)); "
                "cores: CPU over wall time; wakes: an agent's voluntary context switches)\n",
                opt.neighbours);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_floor: %s\n", e.what());
    return 1;
  }
}
