// The recipient filter's reading of a serialized export (dds/recipient_filter.hpp), against
// fastddsgen's own serializer of idl/firl.idl's Export in both byte orders, its factory's checks
// of what a reader asks for, and the order dds::FilterGate keeps between writes and changes. No DDS traffic (tests/integration/test_dds_filter.cpp has it).
#include <gtest/gtest.h>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/dds/core/StackAllocatedSequence.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "dds/recipient_filter.hpp"
#include "dds/topics.hpp"

using namespace firl;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

std::vector<uint8_t> serialized(const Export& e, eprosima::fastcdr::Cdr::Endianness order) {
  msg::Export wire;
  dds::to_wire(e, wire);
  std::vector<uint8_t> bytes(8 + msg::Export::getCdrSerializedSize(wire));
  eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(bytes.data()), bytes.size());
  eprosima::fastcdr::Cdr cdr(buffer, order, eprosima::fastcdr::Cdr::DDS_CDR);
  cdr.serialize_encapsulation();
  wire.serialize(cdr);
  bytes.resize(cdr.getSerializedDataLength());
  return bytes;
}

Export sample(size_t features, std::vector<uint32_t> recipients) {
  Export e;
  e.agent_id = 5;
  e.episode = 3;
  e.round = 77;
  e.run = 0x123456789abcdefULL;
  e.position = {12.5, -3.0};
  e.zeta = 0.5;
  e.source = true;
  e.distance = 140.0;
  e.theta = {0.6, 0.8};
  e.features.assign(features, 0.125f);
  e.recipients = std::move(recipients);
  return e;
}

const eprosima::fastcdr::Cdr::Endianness kOrders[] = {eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS,
                                                      eprosima::fastcdr::Cdr::BIG_ENDIANNESS};
}  // namespace

TEST(RecipientFilter, AnExportIsForTheAgentsItNamesInEitherByteOrder) {
  for (auto order : kOrders)
    for (size_t features : {size_t{0}, size_t{7}, dds::kMaxFeatures}) {
      SCOPED_TRACE(std::to_string(features) + " features, order " + std::to_string(int(order)));
      const auto b = serialized(sample(features, {3, 17, 42}), order);
      for (uint32_t id : {3u, 17u, 42u}) EXPECT_TRUE(dds::export_is_for(b.data(), b.size(), id)) << id;
      for (uint32_t id : {0u, 5u, 16u, 18u, 43u, 4294967295u}) EXPECT_FALSE(dds::export_is_for(b.data(), b.size(), id)) << id;
    }
}

TEST(RecipientFilter, AnExportNamingNoOneIsForEveryone) {
  for (auto order : kOrders) {
    const auto b = serialized(sample(7, {}), order);
    for (uint32_t id : {0u, 5u, 99u}) EXPECT_TRUE(dds::export_is_for(b.data(), b.size(), id));
  }
}

TEST(RecipientFilter, AsManyRecipientsAsTheTypeHolds) {
  std::vector<uint32_t> many;
  for (uint32_t i = 0; i < dds::kMaxRecipients; ++i) many.push_back(1000 + 2 * i);
  const auto b = serialized(sample(dds::kMaxFeatures, many), eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS);
  EXPECT_TRUE(dds::export_is_for(b.data(), b.size(), many.back()));
  EXPECT_FALSE(dds::export_is_for(b.data(), b.size(), many.back() + 1));
  Export e = sample(1, many);
  e.recipients.push_back(7);
  msg::Export wire;
  EXPECT_THROW(dds::to_wire(e, wire), dds::WireBoundError);
  Export back;
  dds::to_wire(sample(2, {9, 4}), wire);
  dds::from_wire(wire, back);
  EXPECT_EQ(back.recipients, (std::vector<uint32_t>{9, 4}));
}

// Bytes that are not a whole export are delivered: the reader's deserialisation then decides.
TEST(RecipientFilter, WhatDoesNotParseIsDelivered) {
  const auto b = serialized(sample(7, {3, 17}), eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS);
  for (size_t len = 0; len < b.size(); ++len) EXPECT_TRUE(dds::export_is_for(b.data(), len, 99)) << len << " bytes";
  EXPECT_FALSE(dds::export_is_for(b.data(), b.size(), 99));
  EXPECT_TRUE(dds::export_is_for(nullptr, 0, 99));
  auto bad = b;
  bad[4 + 48] = 7;  // `source`, a boolean, neither 0 nor 1
  EXPECT_TRUE(dds::export_is_for(bad.data(), bad.size(), 99));
  bad = b;
  bad[4 + 80] = 0xff;  // features' length past the bound
  EXPECT_TRUE(dds::export_is_for(bad.data(), bad.size(), 99));
}

TEST(RecipientFilter, TheFactoryTakesAnAgentIdOnExportsOnly) {
  dds::FilterGate::OwnCalls own;  // as a reader's filtered topic calls it: no writer's change to gate
  auto& f = dds::recipient_filter_factory();
  fdds::StackAllocatedSequence<const char*, 1> none;
  fdds::StackAllocatedSequence<const char*, 1> one;
  one.length(1);
  one[0] = "3";
  const size_t live = dds::RecipientFilterFactory::live_filters();
  auto refused = [&](const char* cls, const char* type, const char* expr, const fdds::IContentFilterFactory::ParameterSeq& params) {
    fdds::IContentFilter* filter = nullptr;
    const bool bad = f.create_content_filter(cls, type, nullptr, expr, params, filter) == ReturnCode_t::RETCODE_BAD_PARAMETER;
    return bad && filter == nullptr;
  };
  EXPECT_TRUE(refused("DDSSQL", "firl::msg::Export", "3", none));
  EXPECT_TRUE(refused(dds::kRecipientFilterClass, "firl::msg::Decision", "3", none));
  EXPECT_TRUE(refused(dds::kRecipientFilterClass, "firl::msg::Export", "3", one));
  for (const char* expr : {"", "x1", "-1", "1 ", " 1", "3.0", "4294967296", "99999999999", "agent_id = 3"})
    EXPECT_TRUE(refused(dds::kRecipientFilterClass, "firl::msg::Export", expr, none)) << "'" << expr << "'";
  EXPECT_TRUE(refused(dds::kRecipientFilterClass, "firl::msg::Export", nullptr, none));
  EXPECT_EQ(dds::RecipientFilterFactory::live_filters(), live);

  fdds::IContentFilter* filter = nullptr;
  ASSERT_EQ(f.create_content_filter(dds::kRecipientFilterClass, "firl::msg::Export", nullptr, "17", none, filter),
            ReturnCode_t::RETCODE_OK);
  ASSERT_NE(filter, nullptr);
  EXPECT_EQ(dds::RecipientFilterFactory::live_filters(), live + 1);
  auto b = serialized(sample(7, {3, 17}), eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(b.size()));
  std::copy(b.begin(), b.end(), payload.data);
  payload.length = static_cast<uint32_t>(b.size());
  fdds::IContentFilter::FilterSampleInfo info;
  EXPECT_TRUE(filter->evaluate(payload, info, {}));
  // An update: a new expression moves it, none keeps it.
  ASSERT_EQ(f.create_content_filter(dds::kRecipientFilterClass, "firl::msg::Export", nullptr, "4", none, filter),
            ReturnCode_t::RETCODE_OK);
  EXPECT_FALSE(filter->evaluate(payload, info, {}));
  ASSERT_EQ(f.create_content_filter(dds::kRecipientFilterClass, "firl::msg::Export", nullptr, nullptr, none, filter),
            ReturnCode_t::RETCODE_OK);
  EXPECT_FALSE(filter->evaluate(payload, info, {}));
  EXPECT_EQ(dds::RecipientFilterFactory::live_filters(), live + 1);
  EXPECT_EQ(f.delete_content_filter(dds::kRecipientFilterClass, filter), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(dds::RecipientFilterFactory::live_filters(), live);
}

// dds::FilterGate: a write waits for a pending change of another thread to be made, and only
// that thread's matched callback makes it; a change nobody makes drops after kWaitMs, counted.
TEST(FilterGate, AWriteWaitsForTheChangeOfTheThreadThatMarkedIt) {
  using gate = dds::FilterGate;
  const uint64_t expired = gate::expired();
  std::atomic<bool> marked{false}, made{false}, go{false};
  std::thread discovery([&] {
    gate::change_coming();
    marked = true;
    while (!go) std::this_thread::yield();
    made = true;
    gate::change_made();
  });
  while (!marked) std::this_thread::yield();
  std::thread other([&] { gate::change_made(); });  // another thread's callback: not that change
  other.join();
  std::atomic<bool> wrote{false};
  std::thread writer([&] {
    dds::FilterGate::Writing w;
    wrote = true;
    EXPECT_TRUE(made.load()) << "the write began before the change was made";
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(wrote.load());
  go = true;
  writer.join();
  discovery.join();
  EXPECT_TRUE(wrote.load());
  EXPECT_EQ(gate::expired(), expired);
}

TEST(FilterGate, AChangeNoCallbackMakesDropsAfterTheWait) {
  using gate = dds::FilterGate;
  const uint64_t expired = gate::expired();
  std::thread([&] { gate::change_coming(); }).join();  // a QoS change without a match: no callback
  const auto t0 = std::chrono::steady_clock::now();
  { dds::FilterGate::Writing w; }
  const double waited_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited_ms, dds::FilterGate::kWaitMs - 5);
  EXPECT_EQ(gate::expired(), expired + 1);
  // Then writes go at once.
  { dds::FilterGate::Writing w; }
  EXPECT_EQ(gate::expired(), expired + 1);
}

// A change waits for the write under way to end, and holds back the writes after it.
TEST(FilterGate, AChangeWaitsForTheWriteUnderWay) {
  using gate = dds::FilterGate;
  const uint64_t expired = gate::expired();
  std::atomic<bool> writing{false}, end{false}, changed{false};
  std::thread writer([&] {
    dds::FilterGate::Writing w;
    writing = true;
    while (!end) std::this_thread::yield();
  });
  while (!writing) std::this_thread::yield();
  std::thread discovery([&] {
    gate::change_coming();
    changed = true;
    gate::change_made();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(changed.load()) << "the change went ahead while a write was under way";
  end = true;
  writer.join();
  discovery.join();
  EXPECT_TRUE(changed.load());
  EXPECT_EQ(gate::expired(), expired);
}
