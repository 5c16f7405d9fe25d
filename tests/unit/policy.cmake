# firl_policy unit tests (no libtorch). The Eigen-vs-libtorch equality test is in learner.cmake.
firl_unit_test(test_policy
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_policy.cpp
  LIBS firl_policy
)
