# cocarry-viewer: library unit tests (no bus, no browser), and multi-process tests in a private namespace with the
# page in headless Chromium, @foxglove/ws-protocol's client, and bad input.
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)

add_executable(test_viewer test_viewer.cpp)
target_link_libraries(test_viewer PRIVATE cocarry_viewer_core GTest::gtest_main cocarry_warnings)
include(GoogleTest)
gtest_discover_tests(test_viewer)

set(_V ${CMAKE_CURRENT_SOURCE_DIR})
set(_BIN ${CMAKE_BINARY_DIR}/bin)
set(_ART ${CMAKE_BINARY_DIR}/artefacts/viewer)
# REALTIME: a real-time plant, a browser drawing at >= 20 fps and a latency bound need their CPU on time.
cocarry_add_netns_test(NAME viewer.browser_live REALTIME
  COMMAND ${_V}/browser.sh ${_BIN} live ${_ART} ${COCARRY_VIEWER_NODE_MODULES} TIMEOUT 200 LABELS viewer multiproc)
cocarry_add_netns_test(NAME viewer.browser_log REALTIME
  COMMAND ${_V}/browser.sh ${_BIN} log ${_ART} ${COCARRY_VIEWER_NODE_MODULES} TIMEOUT 200 LABELS viewer multiproc)
cocarry_add_netns_test(NAME viewer.foxglove_client REALTIME
  COMMAND ${_V}/foxglove_client.sh ${_BIN} ${COCARRY_VIEWER_NODE_MODULES} TIMEOUT 90 LABELS viewer multiproc)
cocarry_add_netns_test(NAME viewer.bad_input REALTIME
  COMMAND ${_V}/bad_input.sh ${_BIN} ${COCARRY_VIEWER_NODE_MODULES} TIMEOUT 150 LABELS viewer multiproc)
# The main job with the viewer, at reduced size, watched by a Foxglove client and the page for the whole job
# (run_main.sh says what it checks). RUN_SERIAL: a lockstep pipeline takes both cores. ~2 min alone.
cocarry_add_netns_test(NAME viewer.run_main
  COMMAND ${_V}/run_main.sh ${CMAKE_SOURCE_DIR} ${_BIN} ${COCARRY_VIEWER_NODE_MODULES} ${_ART}
  TIMEOUT 900 LABELS viewer multiproc pipeline)
set_tests_properties(viewer.run_main PROPERTIES RUN_SERIAL TRUE)
