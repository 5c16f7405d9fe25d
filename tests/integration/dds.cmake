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
# With shared reader ids (dds/reader_entity.hpp) each cycle's reader has the GUID of the one
# before: the filters also come and go under Fast DDS's own numbering, a new GUID each time.
add_test(NAME DdsFilter.ReadersComeAndGoWhileTheWriterWrites.FastDdsIds
         COMMAND test_dds_filter --gtest_filter=DdsFilter.ReadersComeAndGoWhileTheWriterWrites)
set_tests_properties(DdsFilter.ReadersComeAndGoWhileTheWriterWrites.FastDdsIds PROPERTIES
                     ENVIRONMENT FIRL_SHARED_READER_IDS=0 LABELS integration TIMEOUT 300)
