# Unit tests of dds/security: which files an identity uses (no DDS traffic).
firl_unit_test(test_security_files SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_security_files.cpp LIBS firl_dds)
