# Reproductions against a partner who stops, lets go, stumbles, pushes or leads at another pace (issue 12,
# docs/partner.md), on the models of pipeline.reduced's run (fixture pipeline_run): each behaviour in lockstep and in
# real time (REALTIME: a real-time plant needs the CPU on time), the controller following the partner (--repro-follow).
# check_behaviour.py says what each asserts. Each takes the CPU for one reproduction (~1-2 min on the 2-core machine).
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
set(_short ${CMAKE_SOURCE_DIR}/tests/pipeline/scenario_short.yaml)
set(_run ${CMAKE_BINARY_DIR}/tests/pipeline/run)
foreach(beh none stop release impulse push lead0.6 lead1.5)
  foreach(clock lockstep realtime)
    if(clock STREQUAL realtime)
      set(_rt REALTIME)
    else()
      set(_rt)
    endif()
    cocarry_add_netns_test(partner.${beh}_${clock}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short} ${_run} ${beh} ${clock}
              --repro-follow --repro-monitor
      ${_rt} TIMEOUT 600 LABELS "partner")
    set_tests_properties(partner.${beh}_${clock} PROPERTIES FIXTURES_REQUIRED pipeline_run RUN_SERIAL TRUE)
  endforeach()
endforeach()
