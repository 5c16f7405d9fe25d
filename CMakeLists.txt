cmake_minimum_required(VERSION 3.16)
project(firl VERSION 0.1.0 LANGUAGES CXX)

# Options
option(FIRL_WITH_TORCH "Build the learner and everything that links libtorch" ON)
option(FIRL_BUILD_TESTS "Build the tests" ON)
option(FIRL_BUILD_BENCH "Build the benchmarks" ON)
option(FIRL_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FIRL_BUILD_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; implies FIRL_SANITIZE)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  if(FIRL_SANITIZE OR FIRL_BUILD_FUZZ)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
  else()
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
add_compile_options(-Wall -Wextra -Wpedantic)

# Sanitizers: every firl target is instrumented (third-party libraries are not); any report
# aborts the process, so a test with undefined behaviour fails. See fuzz/README.md.
if(FIRL_SANITIZE OR FIRL_BUILD_FUZZ)
  set(FIRL_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                          -fno-omit-frame-pointer)
  add_compile_options(${FIRL_SANITIZE_FLAGS})
  add_link_options(${FIRL_SANITIZE_FLAGS})
endif()
if(FIRL_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FIRL_BUILD_FUZZ needs clang (libFuzzer), but the C++ compiler is "
                        "${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}): configure a fresh build "
                        "folder with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,address,undefined")
  set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer,address,undefined")
  check_cxx_source_compiles([[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }
  ]] FIRL_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT FIRL_HAVE_LIBFUZZER)
    message(FATAL_ERROR "FIRL_BUILD_FUZZ: ${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer,address,"
                        "undefined; install the clang runtime libraries (Debian: libclang-rt-14-dev)")
  endif()
  # Coverage feedback for libFuzzer in every firl library; the fuzz targets link the driver.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Dependencies (Debian 12 packages; scripts/install_deps.sh installs them)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(OpenSSL REQUIRED)  # DDS-Security files are checked before Fast DDS reads them
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
if(FIRL_WITH_TORCH)
  find_package(Torch REQUIRED)
endif()

# The repository root is the include root: #include "agent/agent_core.hpp"
set(FIRL_INCLUDE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})
add_library(firl_protocol INTERFACE)
target_include_directories(firl_protocol INTERFACE ${FIRL_INCLUDE_ROOT})

# Where the executables find the XML profiles and the default configs
set(FIRL_SHARE_DIR_BUILD ${CMAKE_CURRENT_SOURCE_DIR})
set(FIRL_SHARE_DIR_INSTALL ${CMAKE_INSTALL_PREFIX}/share/firl)

add_subdirectory(config)
add_subdirectory(idl)
add_subdirectory(dds)
add_subdirectory(recorder)
add_subdirectory(policy)
add_subdirectory(agent)
add_subdirectory(coordinator)
add_subdirectory(viewer)
if(FIRL_WITH_TORCH)
  add_subdirectory(learner)
endif()
add_subdirectory(launch)

if(FIRL_BUILD_TESTS OR FIRL_BUILD_FUZZ)
  enable_testing()
endif()
if(FIRL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(FIRL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(FIRL_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
