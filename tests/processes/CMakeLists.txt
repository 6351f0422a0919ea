# Unit tests of the process nodes (processes/*): each node on an in-process bus (memq://) with a ManualClock, so
# every timing rule is asserted deterministically, in milliseconds, without a network or a second process.
add_executable(test_processes test_controller_node.cpp test_plant_node.cpp test_observer_node.cpp
                              test_logger_node.cpp test_learner_nodes.cpp test_run_loop.cpp
                              test_log_loader.cpp test_perception_node.cpp test_multicast_source.cpp)
target_include_directories(test_processes PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests/model
                                              ${CMAKE_SOURCE_DIR}/tests/control)
target_link_libraries(test_processes PRIVATE cocarry_controller_node cocarry_plant_node cocarry_observer_node
                      cocarry_perception_node
                      cocarry_logger cocarry_learner_core cocarry_lfd_synthetic GTest::gtest_main
                      cocarry_warnings)
target_compile_definitions(test_processes PRIVATE COCARRY_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}")
include(GoogleTest)
# WriteBenchLogs is a generator for the training benchmark (COCARRY_LFD_BENCH_DIR), not a test.
# LcmWireNetns.* needs a multicast route: it runs as multiproc.logger_wire below, in a namespace of its own.
gtest_discover_tests(test_processes TEST_PREFIX "processes." TEST_FILTER "-*WriteBenchLogs*:*LcmWireNetns*"
                     DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
# liblcm publishes on udpm and mpudpm, small and fragmented messages; the recorder's reader gets each byte for byte
# in publication order; the stop's drain over the sockets (about 1 s).
cocarry_add_netns_test(multiproc.logger_wire
  COMMAND $<TARGET_FILE:test_processes> --gtest_filter=*LcmWireNetns*
  TIMEOUT 30 LABELS multiproc)
