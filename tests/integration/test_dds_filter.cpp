// Exports go only to the agents they name (dds/recipient_filter.hpp), filtered on the writer's
// side: real participants of this process on domain 46, UDP on 127.0.0.1 only (profile local),
// with Fast DDS's intra-process delivery off, so that they talk as processes do (a writer filters
// only for readers of other processes). Readers of agents 1 and 2 filter for themselves, a third
// (a recorder's) does not; the writer's participant makes a filter for each filtering reader it
// matches, and each reader takes exactly the exports that name it or no one. Then readers come
// and go while a thread writes without pause: the writer's filters change under its writes
// (dds::FilterGate).
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/log/Log.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <atomic>

#include "dds/endpoint.hpp"
#include "harness.hpp"

using namespace firl;
namespace fdds = firl::dds;
using namespace firl::testing;

namespace {
Export addressed(uint32_t round, std::vector<uint32_t> to) {
  Export e;
  e.agent_id = 9;
  e.round = round;
  e.features = {0.5f, 0.25f};
  e.recipients = std::move(to);
  return e;
}
// Participants of this process talk over their transports, as those of separate processes do.
void as_separate_processes() {
  eprosima::fastrtps::LibrarySettingsAttributes settings;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  ::setenv("FIRL_DOMAIN", "46", 1);
}

std::vector<uint32_t> rounds(fdds::Reader<Export>& r) {
  std::vector<Export> got;
  r.take(got);
  std::vector<uint32_t> out;
  for (const auto& e : got) out.push_back(e.round);
  return out;
}

// One writer and three readers of agent 9's exports, by `make`'s topic or partition; the writer
// filters for `writer_filters` of them (none that data-sharing serves: the reader filters those).
void check(size_t writer_filters, const std::function<std::unique_ptr<fdds::Writer<Export>>(fdds::Participant&)>& make_writer,
           const std::function<std::unique_ptr<fdds::Reader<Export>>(fdds::Participant&, std::optional<uint32_t>)>& make_reader) {
  as_separate_processes();
  config::DdsConfig cfg;
  cfg.profile = config::Profile::kLocal;
  const size_t live = fdds::RecipientFilterFactory::live_filters();
  {
    fdds::Participant w(cfg, "filter-writer", "", /*shared_memory=*/false);
    fdds::Participant a(cfg, "filter-1", "", false), b(cfg, "filter-2", "", false), c(cfg, "filter-all", "", false);
    auto one = make_reader(a, 1u), two = make_reader(b, 2u), all = make_reader(c, std::nullopt);
    // A filter per filtering reader: made by its own participant.
    EXPECT_EQ(fdds::RecipientFilterFactory::live_filters(), live + 2);
    auto writer = make_writer(w);
    ASSERT_TRUE(eventually([&] { return writer->matched() == 3; }, std::chrono::seconds(15))) << writer->matched();
    ASSERT_TRUE(eventually([&] { return one->matched() == 1 && two->matched() == 1 && all->matched() == 1; },
                           std::chrono::seconds(15)));
    // ... and one in the writer for each of them that it sends to: it filters before it sends.
    EXPECT_TRUE(eventually([&] { return fdds::RecipientFilterFactory::live_filters() == live + 2 + writer_filters; },
                           std::chrono::seconds(5)))
        << fdds::RecipientFilterFactory::live_filters() - live << " filters";

    ASSERT_TRUE(writer->write(addressed(0, {1})));
    ASSERT_TRUE(writer->write(addressed(1, {2, 7})));
    ASSERT_TRUE(writer->write(addressed(2, {})));       // for everyone
    ASSERT_TRUE(writer->write(addressed(3, {7, 8})));   // for neither
    ASSERT_TRUE(writer->write(addressed(4, {2, 1})));
    ASSERT_TRUE(eventually([&] { return all->pending() == 5; }, std::chrono::seconds(10))) << all->pending();
    ASSERT_TRUE(eventually([&] { return one->pending() == 3 && two->pending() == 3; }, std::chrono::seconds(5)));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // anything late would show now
    EXPECT_EQ(rounds(*one), (std::vector<uint32_t>{0, 2, 4}));
    EXPECT_EQ(rounds(*two), (std::vector<uint32_t>{1, 2, 4}));
    EXPECT_EQ(rounds(*all), (std::vector<uint32_t>{0, 1, 2, 3, 4}));
  }
  EXPECT_EQ(fdds::RecipientFilterFactory::live_filters(), live);  // all deleted with their endpoints
}
}  // namespace

TEST(DdsFilter, ExportsReachOnlyTheAgentsTheyNameOnATopicPerAgent) {
  check(2, [](fdds::Participant& p) {
          return std::make_unique<fdds::Writer<Export>>(p, "", fdds::agent_topic<Export>(9), fdds::Delivery::kTransport);
        },
        [](fdds::Participant& p, std::optional<uint32_t> me) {
          return std::make_unique<fdds::Reader<Export>>(p, nullptr, nullptr, 100, "", fdds::agent_topic<Export>(9),
                                                        fdds::Delivery::kTransport, me);
        });
}

// In partitions over the transports, as the agents' exports go (agent_node.cpp,
// make_export_writer): the writer filters.
TEST(DdsFilter, ExportsReachOnlyTheAgentsTheyNameInPartitions) {
  check(2,
        [](fdds::Participant& p) {
          return std::make_unique<fdds::Writer<Export>>(p, fdds::export_partition(9), std::string(),
                                                        fdds::Delivery::kTransport);
        },
        [](fdds::Participant& p, std::optional<uint32_t> me) {
          return std::make_unique<fdds::Reader<Export>>(p, nullptr, nullptr, 100, fdds::export_partition(9), "",
                                                        fdds::Delivery::kTransport, me);
        });
}

// By data-sharing (the partitions' default on one host, which a reader of the coordinator's or
// the recorder's may take): the readers filter.
TEST(DdsFilter, ExportsReachOnlyTheAgentsTheyNameInPartitionsByDataSharing) {
  check(0, [](fdds::Participant& p) { return std::make_unique<fdds::Writer<Export>>(p, fdds::export_partition(9)); },
        [](fdds::Participant& p, std::optional<uint32_t> me) {
          return std::make_unique<fdds::Reader<Export>>(p, nullptr, nullptr, 100, fdds::export_partition(9), "",
                                                        fdds::Delivery::kAuto, me);
        });
}

TEST(DdsFilter, AReaderWithABadFilterIsRefusedByName) {
  ::setenv("FIRL_DOMAIN", "46", 1);
  config::DdsConfig cfg;
  cfg.profile = config::Profile::kLocal;
  fdds::Participant p(cfg, "filter-bad", "", false);
  try {
    fdds::Reader<Decision> r(p, nullptr, nullptr, 100, "", "", fdds::Delivery::kAuto, 3u);
    FAIL() << "a recipient filter on decisions was accepted";
  } catch (const fdds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("recipient filter of agent 3 on topic firl/decision"), std::string::npos) << e.what();
  }
}

// The writer's filters change (readers matched and unmatched) while a thread writes without a
// pause: no crash, each reader takes only what names it, and every change came in the order the
// gate expects (factory call, then the writer's matched callback): no wait gave up.
TEST(DdsFilter, ReadersComeAndGoWhileTheWriterWrites) {
  as_separate_processes();
  config::DdsConfig cfg;
  cfg.profile = config::Profile::kLocal;
  const uint64_t expired = fdds::FilterGate::expired();
  fdds::Participant w(cfg, "filter-writer", "", false), r(cfg, "filter-readers", "", false);
  fdds::Writer<Export> writer(w, "", fdds::agent_topic<Export>(9), fdds::Delivery::kTransport);
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> written{0};
  std::thread t([&] {
    for (uint32_t i = 0; !stop; ++i) {
      if (writer.write(addressed(i, {i % 2 == 0 ? 1u : 2u}))) ++written;
      std::this_thread::yield();  // without a pause: without the gate this crashed in 5 runs of 5
    }
  });
  uint64_t wrong = 0, right = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  int cycles = 0;
  for (int cycle = 0; std::chrono::steady_clock::now() < end; ++cycle, ++cycles) {
    const uint32_t me = 1 + cycle % 2;
    auto reader = std::make_unique<fdds::Reader<Export>>(r, nullptr, nullptr, 100000, "", fdds::agent_topic<Export>(9),
                                                         fdds::Delivery::kTransport, me);
    if (cycle % 3 == 0) {  // some live long enough to hear a few
      eventually([&] { return reader->pending() >= 3; }, std::chrono::seconds(2), std::chrono::milliseconds(5));
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5 * (cycle % 4)));
    }
    std::vector<Export> got;
    reader->take(got);
    for (const auto& e : got) (e.round % 2 == me - 1 ? right : wrong) += 1;
  }
  stop = true;
  t.join();
  EXPECT_EQ(wrong, 0u) << right << " right";
  EXPECT_GT(right, 0u);
  EXPECT_GT(written.load(), 1000u);
  EXPECT_GT(cycles, 20);
  EXPECT_EQ(fdds::FilterGate::expired(), expired) << "a gate wait gave up";
}

// Counts Fast DDS's error log entries (it logs from a thread of its own: Log::Flush() first).
struct ErrorCount : eprosima::fastdds::dds::LogConsumer {
  static inline std::atomic<int> errors{0};
  void Consume(const eprosima::fastdds::dds::Log::Entry& e) override {
    if (e.kind == eprosima::fastdds::dds::Log::Kind::Error) ++errors;
  }
};

// Every reader of an agent's export topic takes one entity id, in whatever participant
// (dds/reader_entity.hpp), so that the writer names it in its samples and a receiving participant
// hands each to that reader alone. A reader made while the id is taken in its participant (made
// again before the old one goes) takes one of Fast DDS's numbering, without an error from Fast
// DDS, and hears the same samples.
TEST(DdsFilter, ReadersOfAnAgentsExportsShareOneEntityId) {
  if (!fdds::shared_reader_ids_on()) GTEST_SKIP() << "shared reader ids are off (FIRL_SHARED_READER_IDS=1: the .SharedIds test)";
  as_separate_processes();
  eprosima::fastdds::dds::Log::Flush();  // earlier tests' entries, when the binary runs them all
  eprosima::fastdds::dds::Log::RegisterConsumer(std::make_unique<ErrorCount>());
  config::DdsConfig cfg;
  cfg.profile = config::Profile::kLocal;
  fdds::Participant w(cfg, "ids-writer", "", false), a(cfg, "ids-a", "", false), b(cfg, "ids-b", "", false);
  auto reader = [&](fdds::Participant& p, uint32_t me) {
    return std::make_unique<fdds::Reader<Export>>(p, nullptr, nullptr, 100, "", fdds::agent_topic<Export>(9),
                                                  fdds::Delivery::kTransport, me);
  };
  auto one = reader(a, 1), two = reader(b, 2);
  const eprosima::fastrtps::rtps::EntityId_t shared = one->guid().entityId;
  // 16384 + 9 in the id's three bytes, then a keyless user reader's kind (0x04).
  EXPECT_EQ(shared.value[0], 0x00);
  EXPECT_EQ(shared.value[1], 0x40);
  EXPECT_EQ(shared.value[2], 0x09);
  EXPECT_EQ(shared.value[3], 0x04);
  EXPECT_EQ(two->guid().entityId, shared);
  EXPECT_NE(one->guid().guidPrefix, two->guid().guidPrefix);
  auto again = reader(a, 1);  // the id is taken in `a`
  EXPECT_NE(again->guid().entityId, shared);
  eprosima::fastdds::dds::Log::Flush();
  EXPECT_EQ(ErrorCount::errors.load(), 0) << "Fast DDS logged an error making the readers";
  fdds::Reader<Perception> other(a, nullptr, nullptr, 100, "", fdds::agent_topic<Perception>(9));
  EXPECT_NE(other.guid().entityId, shared);

  fdds::Writer<Export> writer(w, "", fdds::agent_topic<Export>(9), fdds::Delivery::kTransport);
  ASSERT_TRUE(eventually([&] { return writer.matched() == 3; }, std::chrono::seconds(15))) << writer.matched();
  ASSERT_TRUE(eventually([&] { return one->matched() == 1 && two->matched() == 1 && again->matched() == 1; },
                         std::chrono::seconds(15)));
  for (uint32_t round = 0; round < 4; ++round) ASSERT_TRUE(writer.write(addressed(round, {1, 2})));
  ASSERT_TRUE(eventually([&] { return one->pending() == 4 && two->pending() == 4 && again->pending() == 4; },
                         std::chrono::seconds(10)))
      << one->pending() << " " << two->pending() << " " << again->pending();
  EXPECT_EQ(rounds(*one), (std::vector<uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(rounds(*two), (std::vector<uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(rounds(*again), (std::vector<uint32_t>{0, 1, 2, 3}));

  // Deleted and made again (a neighbour that left the scope and came back): not the same GUID (a
  // shared id is taken once in a participant), and the writer's next samples reach it.
  const auto former = one->guid();
  one.reset();
  one = reader(a, 1);
  EXPECT_NE(one->guid(), former);
  EXPECT_NE(one->guid().entityId, shared);
  ASSERT_TRUE(eventually([&] { return one->matched() == 1 && writer.matched() == 3; }, std::chrono::seconds(15)))
      << one->matched() << " " << writer.matched();
  std::vector<uint32_t> got;
  for (uint32_t round = 4; round < 40 && got.empty(); ++round) {  // until discovery has settled
    ASSERT_TRUE(writer.write(addressed(round, {1})));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    got = rounds(*one);
  }
  EXPECT_FALSE(got.empty()) << "the reader made again heard nothing";
}
