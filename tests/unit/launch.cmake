# Unit tests of the launch library: firl launch's clean-up of stale Fast DDS shared-memory port files.
firl_unit_test(test_shm_ports SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_shm_ports.cpp LIBS firl_process)
