# Tests of the recorder (recorder/): MCAP unit tests, and multi-process record / replay /
# rederive tests checked with an independent MCAP reader (npm @mcap/core under Node.js).
firl_unit_test(test_mcap
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/../unit/test_mcap.cpp
  LIBS firl_mcap)

# The Node.js reader: package.json and script copied into the build folder; `npm install` runs
# there at build time (node_modules never in the source tree).
set(FIRL_MCAP_JS_DIR ${CMAKE_BINARY_DIR}/tests/mcap_reader)
find_program(NPM npm)
find_program(NODE node)
if(NPM AND NODE)
  add_custom_command(
    OUTPUT ${FIRL_MCAP_JS_DIR}/node_modules/.package-lock.json
    COMMAND ${CMAKE_COMMAND} -E make_directory ${FIRL_MCAP_JS_DIR}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_LIST_DIR}/mcap_reader/package.json
                                     ${CMAKE_CURRENT_LIST_DIR}/mcap_reader/check_mcap.js ${FIRL_MCAP_JS_DIR}
    COMMAND ${NPM} install --no-audit --no-fund --loglevel=error
    WORKING_DIRECTORY ${FIRL_MCAP_JS_DIR}
    DEPENDS ${CMAKE_CURRENT_LIST_DIR}/mcap_reader/package.json ${CMAKE_CURRENT_LIST_DIR}/mcap_reader/check_mcap.js
    COMMENT "npm install of the independent MCAP reader (@mcap/core)")
  add_custom_target(firl_mcap_js DEPENDS ${FIRL_MCAP_JS_DIR}/node_modules/.package-lock.json)
  set(FIRL_NODE_DEFS FIRL_NODE="${NODE}" FIRL_MCAP_JS="${FIRL_MCAP_JS_DIR}/check_mcap.js")
endif()

firl_integration_test(test_record
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_record.cpp
  LIBS firl_recorder firl_process
  TIMEOUT 400)
target_compile_definitions(test_record PRIVATE ${FIRL_NODE_DEFS})
add_dependencies(test_record firl-record-tool firl-agent firl-coordinator)
if(TARGET firl_mcap_js)
  add_dependencies(test_record firl_mcap_js)
endif()
