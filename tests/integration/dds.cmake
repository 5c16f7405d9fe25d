add_executable(dds_probe ${CMAKE_CURRENT_LIST_DIR}/dds_probe.cpp)
target_link_libraries(dds_probe PRIVATE firl_dds)
set_target_properties(dds_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
firl_integration_test(test_dds_exchange SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_dds_exchange.cpp
                      LIBS firl_process firl_dds)
add_dependencies(test_dds_exchange dds_probe)
firl_integration_test(test_dds_matches SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_dds_matches.cpp
                      LIBS firl_process firl_dds)
firl_integration_test(test_dds_filter SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_dds_filter.cpp
                      LIBS firl_process firl_dds)
# Shared reader ids (dds/reader_entity.hpp) are off by default: these run the tests that need them
# (the first skips without) and the filters coming and going under them too.
add_test(NAME DdsFilter.ReadersOfAnAgentsExportsShareOneEntityId.SharedIds
         COMMAND test_dds_filter --gtest_filter=DdsFilter.ReadersOfAnAgentsExportsShareOneEntityId)
add_test(NAME DdsFilter.ReadersComeAndGoWhileTheWriterWrites.SharedIds
         COMMAND test_dds_filter --gtest_filter=DdsFilter.ReadersComeAndGoWhileTheWriterWrites)
set_tests_properties(DdsFilter.ReadersOfAnAgentsExportsShareOneEntityId.SharedIds
                     DdsFilter.ReadersComeAndGoWhileTheWriterWrites.SharedIds PROPERTIES
                     ENVIRONMENT FIRL_SHARED_READER_IDS=1 LABELS integration TIMEOUT 300)
