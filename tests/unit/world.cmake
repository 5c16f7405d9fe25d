# Unit tests of the world library (coordinator/world, coverage, neighbourhood).
firl_unit_test(test_world SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_world.cpp LIBS firl_world)
firl_unit_test(test_coverage SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_coverage.cpp LIBS firl_world)
# The coordinator's run-folder files (CSV rows written whole, --resume).
firl_unit_test(test_run_files SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_run_files.cpp LIBS firl_coordinator)
