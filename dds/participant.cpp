#include "dds/participant.hpp"

#include "dds/recipient_filter.hpp"
#include "dds/security.hpp"
#include "dds/thread_id.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/timerfd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace firl::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

uint32_t effective_domain(const config::DdsConfig& cfg) {
  const char* env = std::getenv("FIRL_DOMAIN");
  if (env == nullptr || *env == '\0') return cfg.domain;
  char* end = nullptr;
  long v = std::strtol(env, &end, 10);
  if (*end != '\0' || v < 0 || v > 232)
    throw DdsError(std::string("FIRL_DOMAIN: expected a domain id in [0, 232], got '") + env + "'");
  return static_cast<uint32_t>(v);
}

namespace {
// The RTPS default port mapping's constants (Fast DDS's PortParameters): the port base, the domain
// gain, the participant gain and the largest offset, d3 (user unicast).
constexpr uint32_t kPortBase = 7400, kDomainGain = 250, kParticipantGain = 2, kLargestOffset = 11;
constexpr uint32_t kLastPort = 65535;
}  // namespace

uint32_t participants_per_host(uint32_t domain) {
  const uint64_t first = kPortBase + uint64_t{kDomainGain} * domain + kLargestOffset;  // participant id 0's
  return first > kLastPort ? 0 : static_cast<uint32_t>((kLastPort - first) / kParticipantGain + 1);
}

int largest_domain_for(uint32_t participants) {
  if (participants == 0) participants = 1;
  const uint64_t needed = kPortBase + kLargestOffset + uint64_t{kParticipantGain} * (participants - 1);
  if (needed > kLastPort) return -1;
  return static_cast<int>(std::min<uint64_t>((kLastPort - needed) / kDomainGain, 232));
}

namespace {
bool readable(const std::string& p) { return !p.empty() && std::ifstream(p).good(); }

// Directory of the running executable, for finding <prefix>/share/firl.
std::string exe_dir() {
  char buf[4096];
  ssize_t n = ::readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  std::string s(buf, static_cast<size_t>(n));
  return s.substr(0, s.find_last_of('/'));
}
}  // namespace

std::string profiles_path(const config::DdsConfig& cfg) {
  if (!cfg.profiles_file.empty()) {
    if (!readable(cfg.profiles_file)) throw DdsError("dds.profiles_file: cannot read '" + cfg.profiles_file + "'");
    return cfg.profiles_file;
  }
  if (const char* env = std::getenv("FIRL_PROFILES"); env && *env) {
    if (!readable(env)) throw DdsError(std::string("FIRL_PROFILES: cannot read '") + env + "'");
    return env;
  }
  const std::string installed = exe_dir() + "/../share/firl/firl_profiles.xml";
  if (readable(installed)) return installed;
  const std::string source = std::string(FIRL_SOURCE_PROFILES);
  if (readable(source)) return source;
  throw DdsError("no DDS profiles file: looked in " + installed + " and " + source +
                 " (set FIRL_PROFILES or dds.profiles_file)");
}

Signal::Signal(Mode mode) : mode_(mode) {
  if (mode_ != kMovableDeadline) return;
  event_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  timer_fd_ = ::timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
  if (event_fd_ < 0 || timer_fd_ < 0) {
    const int err = errno;
    if (event_fd_ >= 0) ::close(event_fd_);
    if (timer_fd_ >= 0) ::close(timer_fd_);
    throw DdsError(std::string("cannot make a wake-up's eventfd and timerfd: ") + std::strerror(err));
  }
}

Signal::~Signal() {
  if (event_fd_ >= 0) ::close(event_fd_);
  if (timer_fd_ >= 0) ::close(timer_fd_);
}

void Signal::notify() {
  if (mode_ == kMovableDeadline) {
    // Either the waiter sees the new count before it sleeps, or this sees it sleeping (both
    // sequentially consistent): no notification is lost.
    fd_seq_.fetch_add(1);
    if (sleeping_.load()) {
      const uint64_t one = 1;
      [[maybe_unused]] const ssize_t n = ::write(event_fd_, &one, sizeof one);  // EAGAIN: already pending
    }
    return;
  }
  {
    std::lock_guard<std::mutex> lk(mu_);
    ++seq_;
  }
  cv_.notify_all();
}

bool Signal::arm(std::chrono::steady_clock::time_point deadline) {
  if (mode_ != kMovableDeadline) throw std::logic_error("Signal::arm needs a kMovableDeadline signal");
  itimerspec spec{};  // all zero: disarmed
  if (deadline != std::chrono::steady_clock::time_point::max()) {
    // steady_clock is CLOCK_MONOTONIC; a time at or before 0 would disarm, so it becomes 1 ns.
    const int64_t ns = std::max<int64_t>(
        1, std::chrono::duration_cast<std::chrono::nanoseconds>(deadline.time_since_epoch()).count());
    spec.it_value.tv_sec = static_cast<time_t>(ns / 1000000000);
    spec.it_value.tv_nsec = static_cast<long>(ns % 1000000000);
  }
  return ::timerfd_settime(timer_fd_, TFD_TIMER_ABSTIME, &spec, nullptr) == 0;
}

bool Signal::wait() {
  if (mode_ != kMovableDeadline) throw std::logic_error("Signal::wait needs a kMovableDeadline signal");
  sleeping_.store(true);
  uint64_t count;
  bool expired = false;
  // Until a notification counts, or the timer fires. An eventfd count left by a notify() that
  // was already seen (it saw the waiter sleeping just as it woke) only makes the loop go round.
  while (fd_seq_.load() == seen_ && !stopped_.load() && !expired) {
    pollfd fds[2] = {{event_fd_, POLLIN, 0}, {timer_fd_, POLLIN, 0}};
    const int polled = ::poll(fds, 2, -1);
    if (polled < 0 && errno == EINTR) continue;
    if (polled < 0 || ((fds[0].revents | fds[1].revents) & (POLLERR | POLLNVAL))) {  // not a wake-up
      const std::string why = polled < 0 ? std::strerror(errno) : "a closed or broken fd";
      sleeping_.store(false);
      throw DdsError("waiting on a wake-up's eventfd and timerfd: " + why);
    }
    while (::read(event_fd_, &count, sizeof count) > 0) {
    }
    expired = ::read(timer_fd_, &count, sizeof count) > 0;
  }
  sleeping_.store(false);
  const uint64_t now = fd_seq_.load();
  const bool notified = now != seen_ || stopped_.load();
  seen_ = now;
  return notified;
}

bool Signal::wait_until(std::chrono::steady_clock::time_point deadline) {
  if (mode_ == kMovableDeadline) {
    if (!arm(deadline)) throw DdsError(std::string("timerfd_settime: ") + std::strerror(errno));
    return wait();
  }
  std::unique_lock<std::mutex> lk(mu_);
  bool ok = cv_.wait_until(lk, deadline, [&] { return seq_ != seen_ || stopped_.load(); });
  seen_ = seq_;
  return ok;
}

void Signal::stop() {
  stopped_.store(true);
  if (mode_ == kMovableDeadline) {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(event_fd_, &one, sizeof one);
    return;
  }
  std::lock_guard<std::mutex> lk(mu_);
  cv_.notify_all();
}

namespace {

// An interface given by name (e.g. eth0) becomes its IPv4 address; addresses stay as they are.
std::string interface_address(const std::string& name) {
  in_addr a{};
  if (inet_pton(AF_INET, name.c_str(), &a) == 1) return name;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) throw DdsError("dds.interfaces: cannot list the network interfaces");
  std::string found;
  for (ifaddrs* i = list; i != nullptr; i = i->ifa_next)
    if (i->ifa_addr && i->ifa_addr->sa_family == AF_INET && name == i->ifa_name) {
      char buf[INET_ADDRSTRLEN];
      inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr, buf, sizeof buf);
      found = buf;
      break;
    }
  freeifaddrs(list);
  if (found.empty()) throw DdsError("dds.interfaces: no interface '" + name + "' with an IPv4 address on this host");
  return found;
}

// Replaces the whitelist of every UDPv4 transport in the QoS with `interfaces`.
void set_interfaces(fdds::DomainParticipantQos& qos, const std::vector<std::string>& interfaces) {
  std::vector<std::string> addresses;
  for (const auto& i : interfaces) addresses.push_back(interface_address(i));
  for (auto& t : qos.transport().user_transports) {
    auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t);
    if (!udp) continue;
    udp->interfaceWhiteList = addresses;
  }
}

// Makes the participant a client of the Discovery Server at "address:port" (server id 0).
void set_discovery_server(fdds::DomainParticipantQos& qos, const std::string& server) {
  const auto colon = server.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= server.size())
    throw DdsError("dds.server: expected address:port, got '" + server + "'");
  const std::string address = server.substr(0, colon);
  char* end = nullptr;
  long port = std::strtol(server.c_str() + colon + 1, &end, 10);
  if (*end != '\0' || port <= 0 || port > 65535)
    throw DdsError("dds.server: expected a port in [1, 65535], got '" + server.substr(colon + 1) + "'");
  eprosima::fastrtps::rtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, address);
  eprosima::fastrtps::rtps::IPLocator::setPhysicalPort(locator, static_cast<uint16_t>(port));
  eprosima::fastrtps::rtps::RemoteServerAttributes attr;
  attr.ReadguidPrefix("44.53.00.5f.45.50.52.4f.53.49.4d.41");  // Fast DDS server id 0
  attr.metatrafficUnicastLocatorList.push_back(locator);
  auto& disc = qos.wire_protocol().builtin.discovery_config;
  disc.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  disc.m_DiscoveryServers.clear();
  disc.m_DiscoveryServers.push_back(attr);
}

// The lossy test transport has no interface whitelist: allow it only where loopback is the sole
// IPv4 interface (a network namespace a test made), so it can never send on a real network.
void use_lossy_transport(fdds::DomainParticipantQos& qos, uint32_t percent) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) throw DdsError("dds.test_drop_percent: cannot list the network interfaces");
  std::string external;
  for (ifaddrs* i = list; i != nullptr; i = i->ifa_next)
    if (i->ifa_addr && i->ifa_addr->sa_family == AF_INET && std::string(i->ifa_name) != "lo") external = i->ifa_name;
  freeifaddrs(list);
  if (!external.empty())
    throw DdsError("dds.test_drop_percent: the lossy test transport may only run in an isolated network namespace, "
                   "but interface '" + external + "' has an IPv4 address here");
  auto t = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
  t->dropDataMessagesPercentage = static_cast<uint8_t>(percent);
  t->dropDataFragMessagesPercentage = static_cast<uint8_t>(percent);
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  qos.transport().user_transports.push_back(t);
}

}  // namespace

// Counts the remote participants this one knows (Fast DDS calls it from its discovery thread).
struct Participant::DiscoveryCount : public fdds::DomainParticipantListener {
  std::atomic<int> known{0};
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using S = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    if (info.status == S::DISCOVERED_PARTICIPANT) ++known;
    if (info.status == S::REMOVED_PARTICIPANT || info.status == S::DROPPED_PARTICIPANT) --known;
  }
};

int Participant::remote_participants() const { return discovery_->known.load(); }

std::string guid_prefix_text(const unsigned char* prefix) {
  std::string text;
  char byte[4];
  for (size_t i = 0; i < 12; ++i) {
    std::snprintf(byte, sizeof(byte), "%02x", static_cast<unsigned>(prefix[i]));
    text += (i ? "." : "") + std::string(byte);
  }
  return text;
}

std::string Participant::guid_prefix() const {
  const auto& prefix = participant_->guid().guidPrefix;
  static_assert(sizeof(prefix.value) == 12);
  return guid_prefix_text(prefix.value);
}

// Fast DDS names a segment fast_datasharing_<GUID prefix as dotted hex bytes>_<entity id>.
std::string Participant::data_sharing_prefix() const { return "fast_datasharing_" + guid_prefix() + "_"; }

size_t Participant::remove_data_sharing_files(const std::string& dir) const {
  const std::string mine = data_sharing_prefix();
  std::error_code ec;
  size_t removed = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir, ec))
    if (f.path().filename().string().rfind(mine, 0) == 0 && std::filesystem::remove(f.path(), ec)) ++removed;
  return removed;
}

Participant::Participant(const config::DdsConfig& cfg, const std::string& name, const std::string& identity,
                         bool shared_memory)
    : discovery_(std::make_unique<DiscoveryCount>()) {
  // Also links thread_id.cpp's syscall() into every executable that makes a participant.
  (void)thread_id_cached();
  domain_ = effective_domain(cfg);
  const std::string xml = profiles_path(cfg);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Loading the same file twice is harmless; a parse error is reported by Fast DDS as an error.
  if (factory->load_XML_profiles_file(xml) != ReturnCode_t::RETCODE_OK)
    throw DdsError("cannot load DDS profiles from " + xml);
  profile_name_ = config::to_string(cfg.profile);
  if (!shared_memory && (cfg.profile == config::Profile::kLocal || cfg.profile == config::Profile::kLocalShm))
    profile_name_ = "local-udp";
  // Tests and tools may pick another participant profile of the same file (e.g. local-udp).
  if (const char* env = std::getenv("FIRL_PARTICIPANT_PROFILE"); env && *env) profile_name_ = env;
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(profile_name_, qos) != ReturnCode_t::RETCODE_OK)
    throw DdsError("DDS participant profile '" + profile_name_ + "' not found in " + xml);
  if (cfg.profile == config::Profile::kNetwork || cfg.profile == config::Profile::kDiscoveryServer) {
    if (cfg.interfaces.empty() && cfg.profile == config::Profile::kNetwork)
      throw DdsError("dds.interfaces: the network profile needs the interface addresses to use "
                     "(e.g. [192.168.1.10]); firl never sends on unnamed interfaces");
    if (!cfg.interfaces.empty()) set_interfaces(qos, cfg.interfaces);
  }
  if (cfg.profile == config::Profile::kDiscoveryServer) set_discovery_server(qos, cfg.server);
  if (cfg.test_drop_percent > 0) use_lossy_transport(qos, cfg.test_drop_percent);
  // DDS-Security: the files are checked here, so that a bad one is named (Fast DDS only fails).
  secure_ = cfg.security.enabled;
  if (cfg.security.enabled) {
    const SecurityFiles files = security_files(cfg.security, security_identity(cfg.security, identity));
    subject_ = check_security_files(files);
    identity_ = files.identity.empty() ? subject_ : files.identity;
    for (const auto& [key, value] : security_properties(files)) qos.properties().properties().emplace_back(key, value);
  }
  qos.name(name);
  shared_memory_ = qos.transport().use_builtin_transports;
  for (const auto& t : qos.transport().user_transports)
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) shared_memory_ = true;
  // No status callbacks reach the listener (the mask): only participant discovery, which is not masked.
  participant_ = factory->create_participant(domain_, qos, discovery_.get(), fdds::StatusMask::none());
  if (participant_ == nullptr)
    throw DdsError("cannot create DDS participant '" + name + "' on domain " + std::to_string(domain_) +
                   " with profile '" + profile_name_ + "'" +
                   (identity_.empty() ? std::string()
                                      : " and DDS-Security as '" + identity_ + "' (Fast DDS's log above says why)"));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  // Every participant can filter exports by recipient, as a writer and as a reader.
  const bool filters = participant_->register_content_filter_factory(kRecipientFilterClass, &recipient_filter_factory()) ==
                       ReturnCode_t::RETCODE_OK;
  if (publisher_ == nullptr || subscriber_ == nullptr || !filters) {
    FilterGate::OwnCalls own;
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("cannot create DDS publisher/subscriber" + std::string(filters ? "" : " (or register the recipient filter)") +
                   " for participant '" + name + "'");
  }
}

std::string Participant::describe() const {
  std::string s = "profile " + profile_name_;
  if (!identity_.empty()) s += ", DDS-Security as " + identity_ + " (" + subject_ + ")";
  return s;
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  FilterGate::OwnCalls own;  // deletes every writer's and reader's filters, from this thread
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Publisher* Participant::create_partition_publisher(const std::string& partition, const std::string& topic) {
  fdds::PublisherQos pq = fdds::PUBLISHER_QOS_DEFAULT;
  pq.partition().push_back(partition.c_str());
  fdds::Publisher* pub = participant_->create_publisher(pq);
  if (pub == nullptr) throw DdsError("cannot create DDS publisher in partition " + partition + " for topic " + topic);
  return pub;
}

fdds::Subscriber* Participant::create_partition_subscriber(const std::string& partition, const std::string& topic) {
  fdds::SubscriberQos sq = fdds::SUBSCRIBER_QOS_DEFAULT;
  sq.partition().push_back(partition.c_str());
  fdds::Subscriber* sub = participant_->create_subscriber(sq);
  if (sub == nullptr) throw DdsError("cannot create DDS subscriber in partition " + partition + " for topic " + topic);
  return sub;
}

fdds::Topic* Participant::topic(const std::string& topic_name, fdds::TopicDataType* type_support) {
  fdds::TypeSupport ts(type_support);  // owns it: freed here when the type is registered already
  std::lock_guard<std::mutex> lk(mu_);
  if (auto* desc = participant_->lookup_topicdescription(topic_name)) return static_cast<fdds::Topic*>(desc);
  if (participant_->find_type(ts.get_type_name()).empty()) {
    if (ts.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw DdsError("cannot register DDS type " + ts.get_type_name());
  }
  fdds::Topic* t = participant_->create_topic(topic_name, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError("cannot create DDS topic " + topic_name);
  return t;
}

}  // namespace firl::dds
