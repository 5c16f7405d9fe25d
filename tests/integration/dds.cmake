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
