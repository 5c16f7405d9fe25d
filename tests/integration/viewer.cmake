# Tests of the viewer (viewer/): the view state and the pictures (unit), and the page in real
# headless chromium against a running swarm (integration; skipped without chromium/node/npm;
# playwright-core is npm-installed at test time into <build>/tests/view_browser).
firl_unit_test(test_view_state
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_view_state.cpp
  LIBS firl_viewer firl_world firl_config)

firl_integration_test(test_view_browser
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_view_browser.cpp
  LIBS firl_process TIMEOUT 480)
add_dependencies(test_view_browser firl-view firl-agent firl-coordinator)
