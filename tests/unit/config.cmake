firl_unit_test(test_config SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_config.cpp LIBS firl_config)
target_compile_definitions(test_config PRIVATE FIRL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
