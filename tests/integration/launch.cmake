firl_integration_test(test_launch SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_launch.cpp LIBS firl_process TIMEOUT 400)
add_dependencies(test_launch firl firl-agent firl-coordinator)
