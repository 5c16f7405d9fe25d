# firl_recorder: MCAP writer and reader, type-erased DDS endpoints, and the record / replay /
# rederive commands (commands.hpp). Tests: tests/integration/recorder.cmake (this folder is added
# before tests/, where the test helpers are defined).
find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
find_library(ZSTD_LIBRARY zstd REQUIRED)
find_path(LZ4_INCLUDE_DIR lz4frame.h REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)

# The IDL text, embedded as the MCAP schema data (omgidl); cmake re-runs when the IDL changes.
set(FIRL_IDL_FILE ${FIRL_INCLUDE_ROOT}/idl/firl.idl)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${FIRL_IDL_FILE})
file(READ ${FIRL_IDL_FILE} FIRL_IDL_TEXT)
configure_file(firl_idl.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/firl_idl.cpp @ONLY)

# The MCAP format alone (no DDS): writer and reader.
add_library(firl_mcap mcap_format.cpp mcap_writer.cpp mcap_reader.cpp)
target_include_directories(firl_mcap PUBLIC ${FIRL_INCLUDE_ROOT} PRIVATE ${ZSTD_INCLUDE_DIR} ${LZ4_INCLUDE_DIR})
target_link_libraries(firl_mcap PRIVATE ${ZSTD_LIBRARY} ${LZ4_LIBRARY})

add_library(firl_recorder
  dds_bridge.cpp
  recorder.cpp
  rederive.cpp
  commands.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/firl_idl.cpp
)
target_link_libraries(firl_recorder
  PUBLIC firl_mcap firl_dds firl_config
  PRIVATE firl_agent firl_policy firl_process CLI11::CLI11
)

# The commands as one executable for the tests (until `firl record|replay|rederive` exists).
add_executable(firl-record-tool firl_record_tool.cpp)
target_link_libraries(firl-record-tool PRIVATE firl_recorder)
