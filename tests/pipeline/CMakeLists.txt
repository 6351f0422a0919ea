# End to end at reduced size: one payload, two demonstrations recorded by lcm-logger, offline training,
# reproduction, report, with lcm-spy's decoder on the bus throughout; then the reproduction's targets and the
# learned force are checked.
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
find_program(LCM_LOGGER lcm-logger)
if(LCM_LOGGER)
  cocarry_add_netns_test(pipeline.reduced
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_reduced.sh ${CMAKE_CURRENT_SOURCE_DIR}/scenario_short.yaml
            ${CMAKE_BINARY_DIR}/cocarry_types.jar
    TIMEOUT 900 LABELS "pipeline")
  set_tests_properties(pipeline.reduced PROPERTIES RUN_SERIAL TRUE FIXTURES_SETUP pipeline_run)
  # The captured demonstration logs, trained again offline and replayed by lcm-logplayer to a live learner: the same
  # models as cocarry-run's.
  find_program(LCM_LOGPLAYER lcm-logplayer)
  if(LCM_LOGPLAYER)
    cocarry_add_netns_test(pipeline.replay_learner
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_learner.sh ${CMAKE_CURRENT_BINARY_DIR}/run 100
      TIMEOUT 600 LABELS "pipeline")
    set_tests_properties(pipeline.replay_learner PROPERTIES FIXTURES_REQUIRED pipeline_run RUN_SERIAL TRUE)
  endif()
  # Scenarios the robot cannot do: a clear message, exit 1, nothing recorded.
  cocarry_add_netns_test(pipeline.refusals
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/refusals.sh ${CMAKE_SOURCE_DIR}
    TIMEOUT 300 LABELS "pipeline")
endif()
