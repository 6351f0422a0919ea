# Unit tests of the bus library; no network (memq:// and guardedDecode only) but multiproc.bus_direct. The binary sets a 1 GB
# address-space limit on itself (test_main.cpp) and fails if its peak RSS grows past a small bound.
add_executable(test_bus test_main.cpp test_guarded_decode.cpp test_bus_setup.cpp test_bus_no_route.cpp
                        test_tpgmm_convert.cpp test_sched.cpp test_direct_receive.cpp)
target_link_libraries(test_bus PRIVATE cocarry_bus GTest::gtest cocarry_warnings)
include(GoogleTest)
# BusNoRoute.* only means something without a multicast route: it runs as bus.no_route below, not here;
# DirectReceiveNetns.* needs one: multiproc.bus_direct below.
gtest_discover_tests(test_bus TEST_PREFIX "bus." TEST_FILTER "-BusNoRoute.*:*DirectReceiveNetns*" PROPERTIES TIMEOUT 30)

include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
# liblcm publishes on udpm and mpudpm; a bus reading the sockets itself hands each message to its Inbox byte for
# byte, in order, with liblcm's queue rule and mpudpm's kernel-side filtering (test_direct_receive.cpp).
cocarry_add_netns_test(multiproc.bus_direct
  COMMAND $<TARGET_FILE:test_bus> --gtest_filter=*DirectReceiveNetns*
  TIMEOUT 30 LABELS multiproc)

# The Bus constructor in a namespace without the multicast route: deterministic BusError.
find_program(UNSHARE_EXECUTABLE unshare)
if(UNSHARE_EXECUTABLE)
  add_test(NAME bus.no_route
           COMMAND ${UNSHARE_EXECUTABLE} --net -- $<TARGET_FILE:test_bus> --gtest_filter=BusNoRoute.*)
  set_tests_properties(bus.no_route PROPERTIES
    ENVIRONMENT "COCARRY_EXPECT_NO_ROUTE=1" TIMEOUT 30 LABELS "netns"
    FAIL_REGULAR_EXPRESSION "SKIPPED|FAILED")
endif()
