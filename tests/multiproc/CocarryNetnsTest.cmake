# cocarry_add_netns_test(<name> COMMAND <cmd> [args...] [REALTIME]
#                        [TIMEOUT <s>] [WORKING_DIRECTORY <dir>] [LABELS <l>...] [ENVIRONMENT <VAR=value>...])
# (or NAME <name> ... as with add_test). Registers a ctest test whose command runs inside its own, fresh private
# network namespace (tools/netns/cocarry-netns --fresh): loopback with a multicast route and nothing else, so the
# LCM bus never touches a real interface and tests running in parallel (ctest -j) cannot hear each other.
# The build's bin dir is first on PATH; COCARRY_BIN names it. No namespace possible (not root, no unshare) is a
# FAILURE (netns-test.sh), unless the user sets COCARRY_ALLOW_NO_NETNS=1 (then ctest reports the test skipped;
# never when CI is set). Generator expressions ($<TARGET_FILE:...>) work in COMMAND.
# REALTIME: the test's checks depend on getting the CPU on time (a real-time plant, wall-clock watchdogs, a paced
# publisher) or it takes all the CPU (a lockstep plant): it holds both locks of ${COCARRY_REALTIME_LOCK} (one per
# core of the 2-core CI machine), so `ctest -j` never runs it beside another REALTIME or LOCKSTEP test (e.g.
# beside the 3 kHz junk test, faults.junk).
# cocarry_lockstep_tests(<name>...): tests whose figures do not depend on wall-clock timing (a lockstep pipeline:
# the plant waits for every command) but that keep about one core busy: each holds one of the two locks, in turn,
# so two of them can share the machine while no REALTIME test runs beside either.
#
# Other test folders: include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
include_guard(GLOBAL)

set(COCARRY_NETNS_SCRIPT "${CMAKE_SOURCE_DIR}/tools/netns/cocarry-netns" CACHE INTERNAL "cocarry-netns script")
set(COCARRY_NETNS_TEST_DEFAULT_TIMEOUT 30 CACHE STRING "Default TIMEOUT [s] of cocarry_add_netns_test tests")
set(COCARRY_NETNS_WRAPPER "${CMAKE_CURRENT_LIST_DIR}/netns-test.sh" CACHE INTERNAL "netns test wrapper")
set(COCARRY_REALTIME_LOCK "cocarry_core_a;cocarry_core_b" CACHE INTERNAL "RESOURCE_LOCK of every real-time test")
set_property(GLOBAL PROPERTY COCARRY_LOCKSTEP_TURN 0)

function(cocarry_add_netns_test)
  cmake_parse_arguments(PARSE_ARGV 0 T "REALTIME" "NAME;TIMEOUT;WORKING_DIRECTORY" "COMMAND;LABELS;ENVIRONMENT")
  if(NOT T_NAME)
    list(POP_FRONT T_UNPARSED_ARGUMENTS T_NAME)
  endif()
  if(NOT T_NAME OR NOT T_COMMAND)
    message(FATAL_ERROR "cocarry_add_netns_test: need a name and COMMAND ...")
  endif()
  if(T_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "cocarry_add_netns_test(${T_NAME}): unexpected arguments: ${T_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT ${COCARRY_NETNS_TEST_DEFAULT_TIMEOUT})
  endif()
  if(NOT T_WORKING_DIRECTORY)
    set(T_WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  add_test(NAME ${T_NAME}
           COMMAND ${COCARRY_NETNS_WRAPPER} ${COCARRY_NETNS_SCRIPT} ${T_COMMAND}
           WORKING_DIRECTORY ${T_WORKING_DIRECTORY})
  set_tests_properties(${T_NAME} PROPERTIES
    TIMEOUT ${T_TIMEOUT}
    SKIP_RETURN_CODE 77
    LABELS "netns;${T_LABELS}"
    ENVIRONMENT "PATH=${CMAKE_BINARY_DIR}/bin:$ENV{PATH};COCARRY_BIN=${CMAKE_BINARY_DIR}/bin;${T_ENVIRONMENT}")
  if(T_REALTIME)
    set_tests_properties(${T_NAME} PROPERTIES RESOURCE_LOCK "${COCARRY_REALTIME_LOCK}")
  endif()
endfunction()

function(cocarry_lockstep_tests)
  foreach(t ${ARGN})
    get_property(turn GLOBAL PROPERTY COCARRY_LOCKSTEP_TURN)
    list(GET COCARRY_REALTIME_LOCK ${turn} lock)
    set_tests_properties(${t} PROPERTIES RESOURCE_LOCK ${lock})
    math(EXPR turn "(${turn} + 1) % 2")
    set_property(GLOBAL PROPERTY COCARRY_LOCKSTEP_TURN ${turn})
  endforeach()
endfunction()
