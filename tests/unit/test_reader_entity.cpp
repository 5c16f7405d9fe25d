// Which topics' readers share one entity id (dds/reader_entity.hpp; no DDS traffic).
#include <gtest/gtest.h>

#include "dds/reader_entity.hpp"

using firl::dds::kSharedReaderBase;
using firl::dds::shared_reader_entity_id;

TEST(SharedReaderEntityId, AnAgentsExportTopicHasOne) {
  EXPECT_EQ(shared_reader_entity_id("firl/export/0"), kSharedReaderBase);
  EXPECT_EQ(shared_reader_entity_id("firl/export/9"), kSharedReaderBase + 9);
  EXPECT_EQ(shared_reader_entity_id("firl/export/199"), kSharedReaderBase + 199);
  EXPECT_EQ(shared_reader_entity_id("firl/export/16383"), 32767);  // the last that fits RTPSEndpointQos's int16_t
}

TEST(SharedReaderEntityId, OtherTopicsAndMalformedIdsHaveNone) {
  for (const char* topic : {"firl/export", "firl/export/", "firl/export/16384", "firl/export/99999", "firl/export/123456",
                            "firl/export/007", "firl/export/3x", "firl/export/-1", "firl/export/ 3", "firl/export/*",
                            "firl/perception/3", "firl/decision", "firl/exports/3", "xfirl/export/3"})
    EXPECT_FALSE(shared_reader_entity_id(topic).has_value()) << topic;
}
