# Reproductions against a partner who stops, lets go, stumbles, pushes or leads at another pace (issue 12,
# docs/partner.md): behaviour.sh runs one on the models of pipeline.reduced's run (fixture pipeline_run), with the
# controller following the partner and the monitor on, and check_behaviour.py asserts the issue's figures on the
# logged TASK_STATUS / GROUND_TRUTH / WRENCH_ESTIMATE (its docstring lists what is asserted and what is only
# printed).
# Time alone on the 2-core machine: ~12 s each in lockstep, ~45 s each in real time (the script's 37 s, 6 s after it
# and the processes' start; the sequence's 14 s after it: ~57 s).
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)
set(_short ${CMAKE_SOURCE_DIR}/tests/pipeline/scenario_short.yaml)
set(_run ${CMAKE_BINARY_DIR}/tests/pipeline/run)
# Real time for every behaviour in three runs (the suite's time budget): the sequence, one carry in which the partner
# stumbles, stops, pushes and lets go (re-grasping 5 s later), each asserted as its own lockstep test asserts it (and
# nothing raised before, between or after them: the normal reproduction's check over its lift, the carry's ends and
# the lowering, which is why none has no real-time run of its own; until session 13 the release had a real-time run
# of its own, ~56 s); the lead at pace 0.6 (the pace is the whole carry's: the fastest partner, the one a late loop
# would fall behind). Pace 1.5 runs in lockstep only: a slower partner asks less of the loop's timing, and its
# real-time run (~47 s alone) does not fit the suite's time budget. The third, the behaviours outside the carry at
# 1 kg, is at the end of this file.
# stop_lower / release_lift: the partner stops during the lowering, lets go during the lift (issue 12, section 1). The
# 3 kg release during the lift is not among them: joint 6 saturates for 0.4 s in the swing and the grasp drops 11.6 cm
# (docs/partner.md "Outside the carry").
# push_along: the partner pulling their end on along the carry (15 N, 3 s), which swings the box ahead through the pivot:
# a lead, no event (since session 20; before, partner_pushing by the swing rule).
# push_ahead: a push across the box towards the carry's side, whose swing looks like a lead's: still partner_pushing.
set(_behaviours_lockstep none stop release impulse push push_along push_ahead lead0.6 lead1.5 stop_lower)
set(_behaviours_realtime sequence lead0.6 lead1.5)
foreach(clock lockstep realtime)
  foreach(beh ${_behaviours_${clock}})
    if(clock STREQUAL "realtime")
      set(_rt REALTIME)
    else()
      set(_rt "")
    endif()
    cocarry_add_netns_test(partner.${beh}_${clock} ${_rt}
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short} ${_run} ${beh} ${clock}
              --repro-follow --repro-monitor
      TIMEOUT 300 LABELS "partner")
    set_tests_properties(partner.${beh}_${clock} PROPERTIES FIXTURES_REQUIRED pipeline_run)
    if(clock STREQUAL "realtime")
      set_tests_properties(partner.${beh}_${clock} PROPERTIES RUN_SERIAL TRUE)
    else()
      cocarry_lockstep_tests(partner.${beh}_${clock})
    endif()
  endforeach()
endforeach()
# Other payloads than pipeline.reduced's 3 kg, each trained by its own fixture (~20 s alone): 1 kg (the smallest
# support force, where a stumble reaches the flange weakest) and 5 kg (trained from the null-space optimum, the largest
# loads on the joints; a lighter box swings faster and puts less force on the flange, so naming depended on the
# payload). Every behaviour with its figures met at that payload runs; the 5 kg release mid-carry has its own cases
# below (its grasp drops 5.8 cm in the swing, over the 3 cm bound: docs/partner.md "The swing's peaks").
set(_cases_1kg none stop release impulse push push_along stop_lower release_lift lead1.3)
set(_cases_5kg none stop impulse push push_along stop_lower release_lift outside lead0.7)
foreach(kg 1 5)
  set(_run_kg ${CMAKE_CURRENT_BINARY_DIR}/run_${kg}kg)
  cocarry_add_netns_test(partner.train_${kg}kg
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_payload.sh ${CMAKE_BINARY_DIR}/bin ${_short} ${_run_kg} ${kg}
    TIMEOUT 900 LABELS "partner")
  set_tests_properties(partner.train_${kg}kg PROPERTIES FIXTURES_SETUP partner_run_${kg}kg)
  cocarry_lockstep_tests(partner.train_${kg}kg)
  foreach(beh ${_cases_${kg}kg})
    cocarry_add_netns_test(partner.${beh}_${kg}kg_lockstep
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short} ${_run_kg} ${beh} lockstep
              --repro-follow --repro-monitor
      TIMEOUT 300 LABELS "partner")
    set_tests_properties(partner.${beh}_${kg}kg_lockstep PROPERTIES FIXTURES_REQUIRED partner_run_${kg}kg)
    cocarry_lockstep_tests(partner.${beh}_${kg}kg_lockstep)
  endforeach()
endforeach()
# Stops where the robot moves slowly, at ~0.02 m/s (the carry's first and last fifth, the slow stop rule's
# displacements over 0.1 s windows: before it, named 0.9-1.3 s late or never): as the partner sees the carry begin at
# 1 kg (the robot accelerating), 15 s into it at 5 kg (the robot's carry ending). COCARRY_REQUIRE_OBSERVABLE: the
# robot moving above the rules' floor as the partner stops is asserted (the test's premise).
foreach(case "early;1;stop@carry:0:3" "late;5;stop@carry:15:5")
  list(GET case 0 when)
  list(GET case 1 kg)
  list(GET case 2 beh)
  cocarry_add_netns_test(partner.stop_${when}_${kg}kg_lockstep
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short}
            ${CMAKE_CURRENT_BINARY_DIR}/run_${kg}kg ${beh} lockstep --repro-follow --repro-monitor
    TIMEOUT 300 LABELS "partner" ENVIRONMENT "COCARRY_REQUIRE_OBSERVABLE=1")
  set_tests_properties(partner.stop_${when}_${kg}kg_lockstep PROPERTIES FIXTURES_REQUIRED partner_run_${kg}kg)
  cocarry_lockstep_tests(partner.stop_${when}_${kg}kg_lockstep)
endforeach()
# 3 kg trained from the null-space optimum as for a partner who may let go (cocarry-run --prepare-load full: q0 holds
# the robot's share, not the whole 3 kg, 1.16 of joint 2's limit): the releases during the lift and mid-carry are
# held, the grasp within 3 cm and at most 0.1 m/s (COCARRY_REQUIRE_HELD_SPEED), where from q0 the release during the
# lift sank 11.6 cm at 0.59 m/s and the one mid-carry 2.7 cm at 0.38 m/s (docs/partner.md).
set(_run_3kg_full ${CMAKE_CURRENT_BINARY_DIR}/run_3kg_full)
cocarry_add_netns_test(partner.train_3kg_full
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/train_payload.sh ${CMAKE_BINARY_DIR}/bin ${_short} ${_run_3kg_full} 3
          --prepare-load full
  TIMEOUT 900 LABELS "partner")
set_tests_properties(partner.train_3kg_full PROPERTIES FIXTURES_SETUP partner_run_3kg_full)
cocarry_lockstep_tests(partner.train_3kg_full)
foreach(beh release release_lift)
  cocarry_add_netns_test(partner.${beh}_3kg_full_lockstep
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short} ${_run_3kg_full} ${beh} lockstep
            --repro-follow --repro-monitor
    TIMEOUT 300 LABELS "partner" ENVIRONMENT "COCARRY_REQUIRE_HELD_SPEED=1")
  set_tests_properties(partner.${beh}_3kg_full_lockstep PROPERTIES FIXTURES_REQUIRED partner_run_3kg_full)
  cocarry_lockstep_tests(partner.${beh}_3kg_full_lockstep)
endforeach()
# 5 kg releases beyond the arm in the swing's peaks (the box pulls ~2.5 times its weight at each pass, joint 4 holds
# 1.28 times it): 8 s into the carry and 5 s into the lift. The drop and speed bounds are not met and are printed
# (COCARRY_RELEASE_BEYOND_MARGIN); asserted is what the controller decides: the grasp never thrown above where the
# release began, no safe stop, the task completed after the re-grasp (before session 14 the wound-up reference threw
# it 6 cm up and the saturation judge latched the safe stop; the late lift's carry waited for ever:
# docs/partner.md "The swing's peaks").
foreach(case "carry;release" "lift_late;release@lift:5:4")
  list(GET case 0 when)
  list(GET case 1 beh)
  cocarry_add_netns_test(partner.release_${when}_beyond_5kg_lockstep
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short}
            ${CMAKE_CURRENT_BINARY_DIR}/run_5kg ${beh} lockstep --repro-follow --repro-monitor
    TIMEOUT 300 LABELS "partner" ENVIRONMENT "COCARRY_RELEASE_BEYOND_MARGIN=1")
  set_tests_properties(partner.release_${when}_beyond_5kg_lockstep PROPERTIES FIXTURES_REQUIRED partner_run_5kg)
  cocarry_lockstep_tests(partner.release_${when}_beyond_5kg_lockstep)
endforeach()
# A stop in the lift: named by the lift's stop rule (the lowering's, upwards: the grasp rises, the partner's end
# stands; since session 17, before which nothing named it and the robot lifted its end alone), asserted as every
# stop is (check_behaviour.py: named within 0.3 s, the robot stopped within 0.5 s and standing until the partner
# lifts on, the task completed). 3 s into the lift at 1 kg (before session 17 the level the lowering follows was
# taken as the carry began, with the partner's end still 3 cm low from the stop, and the robot waited in the
# lowering for a partner who waited for it: docs/partner.md "Stops anywhere in the carry"), 2.5 s into it at 5 kg,
# and in real time at 1 kg.
foreach(case "1kg;run_1kg;stop@lift:3:2;partner_run_1kg" "5kg;run_5kg;stop@lift:2.5:2;partner_run_5kg")
  list(GET case 0 m)
  list(GET case 1 run)
  list(GET case 2 beh)
  list(GET case 3 fixture)
  cocarry_add_netns_test(partner.stop_lift_${m}_lockstep
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short}
            ${CMAKE_CURRENT_BINARY_DIR}/${run} ${beh} lockstep --repro-follow --repro-monitor
    TIMEOUT 300 LABELS "partner")
  set_tests_properties(partner.stop_lift_${m}_lockstep PROPERTIES FIXTURES_REQUIRED ${fixture})
  cocarry_lockstep_tests(partner.stop_lift_${m}_lockstep)
endforeach()
cocarry_add_netns_test(partner.stop_lift_1kg_realtime REALTIME
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short}
          ${CMAKE_CURRENT_BINARY_DIR}/run_1kg stop@lift:3:2 realtime --repro-follow --repro-monitor
  TIMEOUT 300 LABELS "partner")
set_tests_properties(partner.stop_lift_1kg_realtime PROPERTIES FIXTURES_REQUIRED partner_run_1kg RUN_SERIAL TRUE)
# Real time outside the carry: one run at 1 kg in which the partner lets go during the lift (re-grasping 4 s later)
# and stops during the lowering, each asserted as its lockstep test asserts it (~55 s alone, serial like the other
# real-time runs). At 1 kg because the 3 kg release during the lift misses its bound (above).
cocarry_add_netns_test(partner.outside_1kg_realtime REALTIME
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short}
          ${CMAKE_CURRENT_BINARY_DIR}/run_1kg outside realtime --repro-follow --repro-monitor
  TIMEOUT 300 LABELS "partner")
set_tests_properties(partner.outside_1kg_realtime PROPERTIES FIXTURES_REQUIRED partner_run_1kg RUN_SERIAL TRUE)
# ... and one in which the partner stumbles during the lift and pushes along the box during the lowering (since
# session 22: the lift's swing rules and the score's horizontal part outside the carry; ~55 s alone, serial).
cocarry_add_netns_test(partner.outside2_1kg_realtime REALTIME
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short}
          ${CMAKE_CURRENT_BINARY_DIR}/run_1kg outside2 realtime --repro-follow --repro-monitor
  TIMEOUT 300 LABELS "partner")
set_tests_properties(partner.outside2_1kg_realtime PROPERTIES FIXTURES_REQUIRED partner_run_1kg RUN_SERIAL TRUE)
# A stumble and a push across the box during the lowering (since session 21 the pivot encoder's swing rules act there
# too: a stumble 20 s into the 3 kg carry came as the robot's carry had ended and nothing raised it), on
# pipeline.reduced's 3 kg models: each named within 0.3 s, raised once, completed. The same two in the lift (since
# session 22, on the swing across the object: a 60 N stumble 3 s into the lift was raised by nothing before). And a
# 20 N push along the object's axis (the box along +x at the grasp) in each, back in the lift and on in the lowering:
# the pivot passes it whole to the flange and nothing swings; raised from the score's horizontal part since session 22
# (--repro-outside-horizontal-margin), by nothing before.
foreach(case "impulse_lower;impulse@lower:1" "push_lower;push@lower:1:2" "impulse_lift;impulse@lift:3"
        "push_lift;push@lift:2:2" "push_axis_lift;push@lift:2:2:20:-1,0" "push_axis_lower;push@lower:2:1:20:1,0")
  list(GET case 0 name)
  list(GET case 1 beh)
  cocarry_add_netns_test(partner.${name}_lockstep
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/behaviour.sh ${CMAKE_BINARY_DIR}/bin ${_short} ${_run} ${beh} lockstep
            --repro-follow --repro-monitor
    TIMEOUT 300 LABELS "partner")
  set_tests_properties(partner.${name}_lockstep PROPERTIES FIXTURES_REQUIRED pipeline_run)
  cocarry_lockstep_tests(partner.${name}_lockstep)
endforeach()
