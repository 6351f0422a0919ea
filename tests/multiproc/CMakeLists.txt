# Multi-process tests: each runs in its own network namespace (see CocarryNetnsTest.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/CocarryNetnsTest.cmake)

foreach(tool test_publisher test_counter)
  string(REPLACE "_" "-" exe "cocarry-${tool}")
  add_executable(${exe} ${tool}.cpp)
  target_link_libraries(${exe} PRIVATE cocarry_bus CLI11::CLI11 cocarry_warnings)
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()

set(_multiproc_deps cocarry-test-publisher cocarry-test-counter)
foreach(t cocarry-logger cocarry-launch)
  if(TARGET ${t})
    list(APPEND _multiproc_deps ${t})
  endif()
endforeach()

if(TARGET cocarry-logger AND TARGET cocarry-launch)
  # Launcher starts logger (waits for its HEALTH) + publisher (N states + junk), --until the publisher; the log is
  # exported to CSV (N rows, junk counted) and replayed by lcm-logplayer to a counting subscriber.
  cocarry_add_netns_test(multiproc.logger_pipeline
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_pipeline.sh ${CMAKE_BINARY_DIR}/bin
    TIMEOUT 30 LABELS multiproc)
  # The same on mpudpm (the main job's transport): the logger reads every port of the range itself; lcm-logplayer
  # replays on mpudpm (about 1.5 s).
  cocarry_add_netns_test(multiproc.logger_pipeline_mpudpm
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_pipeline.sh ${CMAKE_BINARY_DIR}/bin
    ENVIRONMENT "LCM_DEFAULT_URL=mpudpm://239.255.76.67:7668?ttl=0"
    TIMEOUT 30 LABELS multiproc)
  # Throughput: 20 000 states at 20 kHz (20x the STATE rate) must all be recorded; an unthrottled burst may lose
  # some, but the logger's drop report must equal the loss.
  # REALTIME: a publisher paced at 20 kHz and a logger that must keep up need their CPU on time.
  cocarry_add_netns_test(multiproc.logger_burst_20khz REALTIME
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_burst.sh ${CMAKE_BINARY_DIR}/bin 20000 20000
    TIMEOUT 30 LABELS multiproc)
  cocarry_add_netns_test(multiproc.logger_burst_unthrottled REALTIME
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/logger_burst.sh ${CMAKE_BINARY_DIR}/bin 20000 0
    TIMEOUT 30 LABELS multiproc)
  # The launcher in a namespace: a critical process that dies makes it fail naming the process; restarts.
  cocarry_add_netns_test(multiproc.launch_failures
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/launch_failures.sh ${CMAKE_BINARY_DIR}/bin
    TIMEOUT 30 LABELS multiproc)
endif()

# cocarry-spy (lcm-spy + the types jar) starts headless under Xvfb, finds the types, prints no exception.
# Xvfb, x11-utils and Java are installed by tools/install-deps.sh: the test fails, never skips, without them.
if(TARGET cocarry_types_jar)
  cocarry_add_netns_test(multiproc.spy_headless
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/spy_headless.sh ${CMAKE_BINARY_DIR}/bin
    TIMEOUT 30 LABELS multiproc gui)
endif()

# The Bus constructor outside any multicast route: a namespace made WITHOUT the route (plain unshare -n), so the
# failure is deterministic whatever the host's routes. Checks the BusError text names the remedy.
find_program(UNSHARE unshare)
if(UNSHARE AND TARGET cocarry-test-counter)
  add_test(NAME multiproc.bus_error_without_route
           COMMAND ${UNSHARE} --net -- $<TARGET_FILE:cocarry-test-counter> --timeout 1)
  set_tests_properties(multiproc.bus_error_without_route PROPERTIES
    TIMEOUT 10 LABELS "netns;multiproc"
    PASS_REGULAR_EXPRESSION "multicast route is required.*cocarry-netns")
endif()
