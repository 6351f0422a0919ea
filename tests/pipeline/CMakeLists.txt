# End to end at reduced size: one payload, two demonstrations recorded by lcm-logger, offline training,
# reproduction, report, with lcm-spy's decoder on the bus throughout; then the reproduction's targets and the
# learned force are checked. lcm-logger, lcm-logplayer and Java are installed by tools/install-deps.sh: the tests are
# always defined, and fail (never vanish or skip) when a tool is missing.
# Every lockstep test here keeps about one core busy: two of them share the machine (cocarry_lockstep_tests), never
# beside a real-time test; the real-time one is RUN_SERIAL. Time on the 2-core machine, alone (ctest
# --timeout bounds): reduced ~1 min, replay_learner ~40 s, refusals ~1 min, reuse_demos ~50 s, bic ~1 min,
# logger_fails ~20 s, stage_timeout ~10 s, prepare_auto ~1.5 min.
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
set(_short ${CMAKE_CURRENT_SOURCE_DIR}/scenario_short.yaml)
set(_run ${CMAKE_CURRENT_BINARY_DIR}/run)
cocarry_add_netns_test(pipeline.reduced
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_reduced.sh ${_short} ${CMAKE_BINARY_DIR}/cocarry_types.jar
  TIMEOUT 900 LABELS "pipeline")
set_tests_properties(pipeline.reduced PROPERTIES FIXTURES_SETUP pipeline_run)
cocarry_lockstep_tests(pipeline.reduced)
# The captured demonstration logs, trained again offline and replayed through LCM's file:// provider to a live
# learner: the same models as cocarry-run's, always compared.
cocarry_add_netns_test(pipeline.replay_learner
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_learner.sh ${_run} 100
  TIMEOUT 600 LABELS "pipeline")
set_tests_properties(pipeline.replay_learner PROPERTIES FIXTURES_REQUIRED pipeline_run)
cocarry_lockstep_tests(pipeline.replay_learner)
# Scenarios the robot cannot do: a clear message, exit 1, nothing recorded.
cocarry_add_netns_test(pipeline.refusals
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/refusals.sh ${CMAKE_SOURCE_DIR}
  TIMEOUT 300 LABELS "pipeline")
cocarry_lockstep_tests(pipeline.refusals)
# cocarry-run --plan-only and --prepare-load auto (plan.sh says what it checks; nothing runs, ~1 s).
cocarry_add_netns_test(pipeline.plan
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plan.sh ${CMAKE_SOURCE_DIR}
  TIMEOUT 120 LABELS "pipeline")
# cocarry-run's options and failure paths (options.sh says what each checks).
foreach(case reuse bic pin_shared)
  cocarry_add_netns_test(pipeline.${case}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/options.sh ${case} ${_short} ${_run}
    TIMEOUT 600 LABELS "pipeline")
  set_tests_properties(pipeline.${case} PROPERTIES FIXTURES_REQUIRED pipeline_run)
  cocarry_lockstep_tests(pipeline.${case})
endforeach()
foreach(case logger_fails stage_timeout prepare)
  cocarry_add_netns_test(pipeline.${case}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/options.sh ${case} ${_short}
    TIMEOUT 900 LABELS "pipeline")
  cocarry_lockstep_tests(pipeline.${case})
endforeach()
# cocarry-run --partner on a copy of pipeline.reduced's run: two behaviours at one payload, the report's partner
# section (partner.sh says what it checks). The two cases run as workers of their own, at once (two lockstep loops):
# the test holds both cores' locks. ~15 s alone.
cocarry_add_netns_test(pipeline.partner
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/partner.sh ${_short} ${_run} ${CMAKE_CURRENT_SOURCE_DIR}/partner_suite_short.yaml
  TIMEOUT 900 REALTIME LABELS "pipeline")
set_tests_properties(pipeline.partner PROPERTIES FIXTURES_REQUIRED pipeline_run)
# cocarry-run --goals (goals.sh says what each checks): demonstrations to four goals, the TP carry, a reproduction to
# an undemonstrated goal and one whose marker jumps by 30 cm, cocarry-perception in the loop, the fault probe's step
# check throughout. Lockstep records the demonstrations (~2 min alone on the 2-core machine); real time reuses them
# and runs the jumping goal only (goals_short_jump.yaml; every reproduction and reference demonstration at wall-clock
# pace).
set(_goals_run ${CMAKE_CURRENT_BINARY_DIR}/goals_run)
set(_goals ${CMAKE_CURRENT_SOURCE_DIR}/goals_short.yaml)
cocarry_add_netns_test(pipeline.goals_lockstep
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/goals.sh lockstep ${_short} ${_goals} ${_goals_run}
  TIMEOUT 1200 LABELS "pipeline")
set_tests_properties(pipeline.goals_lockstep PROPERTIES FIXTURES_SETUP goals_run)
cocarry_lockstep_tests(pipeline.goals_lockstep)
cocarry_add_netns_test(pipeline.goals_realtime
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/goals.sh realtime ${_short} ${CMAKE_CURRENT_SOURCE_DIR}/goals_short_jump.yaml
          ${_goals_run}
  REALTIME TIMEOUT 1200 LABELS "pipeline")
set_tests_properties(pipeline.goals_realtime PROPERTIES RUN_SERIAL TRUE FIXTURES_REQUIRED goals_run)
# The limits, on pipeline.goals_lockstep's demonstrations in lockstep (goals_short_limits.yaml says which goal is
# which): placing surfaces 8 cm above and below the start
# height (3-D within 5 cm), the marker hidden for 7 s (the goal-lost rules with the perception in the loop), goals
# beyond the base's travel and the arm's height range (refused on TASK_STATUS, nothing moves).
cocarry_add_netns_test(pipeline.goals_limits
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/goals.sh reuse ${_short} ${CMAKE_CURRENT_SOURCE_DIR}/goals_short_limits.yaml
          ${_goals_run}
  TIMEOUT 1200 LABELS "pipeline")
set_tests_properties(pipeline.goals_limits PROPERTIES FIXTURES_REQUIRED goals_run)
cocarry_lockstep_tests(pipeline.goals_limits)
