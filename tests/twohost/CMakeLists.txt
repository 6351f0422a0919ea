# Two hosts (tools/netns/cocarry-twohost, docs/two-hosts.md): the link emulator's model (unit tests), the stock
# tools and the reduced pipeline across the link, and the link's faults (RELIABILITY.md, "Two hosts"). Every
# multi-process test runs inside its own private namespace (cocarry_add_netns_test), in which cocarry-twohost makes
# its robot, workstation and link namespaces with unique names; every real-time one is REALTIME (its loop rate is
# asserted); the pipeline across the link is lockstep (cocarry_lockstep_tests: its figures do not depend on its pace).
add_executable(test_link_model test_link_model.cpp)
target_link_libraries(test_link_model PRIVATE cocarry_link_model GTest::gtest_main cocarry_warnings)
include(GoogleTest)
gtest_discover_tests(test_link_model TEST_PREFIX "twohost." PROPERTIES TIMEOUT 30)

include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
set(_here ${CMAKE_CURRENT_SOURCE_DIR})
# The network is made and removed whole, on exit and on SIGTERM; its addresses exist only in its namespaces.
cocarry_add_netns_test(twohost.cleanup COMMAND ${_here}/cleanup.sh TIMEOUT 60 LABELS "twohost")
# tcpq:// with its hub on the robot, for links where multicast does not work.
cocarry_add_netns_test(twohost.tcpq COMMAND ${_here}/tcpq.sh TIMEOUT 90 REALTIME LABELS "twohost")
# Launch files per host (config/twohost/): lcm-logger and lcm-spy's decoder on the workstation see every channel the
# robot publishes.
cocarry_add_netns_test(twohost.stock_tools
  COMMAND ${_here}/stock_tools.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/cocarry_types.jar
          ${CMAKE_CURRENT_BINARY_DIR}/run
  TIMEOUT 120 REALTIME LABELS "twohost")
set_tests_properties(twohost.stock_tools PROPERTIES FIXTURES_REQUIRED twohost_run)
# The reduced pipeline across the link: demonstrations recorded and trained on the workstation, models shipped to
# the robot, reproduction on the robot, report on the workstation.
cocarry_add_netns_test(twohost.pipeline
  COMMAND ${_here}/pipeline.sh ${CMAKE_SOURCE_DIR}/tests/pipeline/scenario_short.yaml
  TIMEOUT 600 LABELS "twohost;pipeline")
set_tests_properties(twohost.pipeline PROPERTIES FIXTURES_SETUP twohost_run)
cocarry_lockstep_tests(twohost.pipeline)
# Faults across the link (faults.sh says what each asserts). The reproduction cases use the models twohost.pipeline
# trained.
foreach(case loss_1pct loss_10pct delay_20ms)
  cocarry_add_netns_test(twohost.${case}
    COMMAND ${_here}/faults.sh ${case} ${CMAKE_CURRENT_BINARY_DIR}/run
    TIMEOUT 120 REALTIME LABELS "twohost;faults")
endforeach()
foreach(case link_down model_while_down workstation_restart)
  cocarry_add_netns_test(twohost.${case}
    COMMAND ${_here}/faults.sh ${case} ${CMAKE_CURRENT_BINARY_DIR}/run
    TIMEOUT 180 REALTIME LABELS "twohost;faults")
  set_tests_properties(twohost.${case} PROPERTIES FIXTURES_REQUIRED twohost_run)
endforeach()
