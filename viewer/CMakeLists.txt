# firl_viewer: `firl view` (a local web page fed by the swarm's DDS topics) and `firl pictures`
# (SVG/PNG pictures and a GIF of an episode from positions.csv). See viewer/README.md.
# The HTTP server is Debian's cpp-httplib (libcpp-httplib-dev, a shared library built with
# OpenSSL, zlib and brotli support: its pkg-config flags must be used so the class layout matches).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# The page, embedded as a string; cmake re-runs when it changes.
set(FIRL_VIEW_PAGE ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${FIRL_VIEW_PAGE})
file(READ ${FIRL_VIEW_PAGE} FIRL_VIEW_PAGE_TEXT)
configure_file(page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/page.cpp @ONLY)

add_library(firl_viewer
  view_state.cpp
  view_server.cpp
  pictures.cpp
  commands.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/page.cpp
)
target_link_libraries(firl_viewer
  PUBLIC firl_world firl_dds firl_config nlohmann_json::nlohmann_json
  PRIVATE firl_process CLI11::CLI11 PkgConfig::CPP_HTTPLIB Threads::Threads
)

# The commands as one executable for the tests (until `firl view|pictures` dispatches here).
add_executable(firl-view firl_view_tool.cpp)
target_link_libraries(firl-view PRIVATE firl_viewer)
