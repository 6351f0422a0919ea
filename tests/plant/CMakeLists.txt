# The plant contract (docs/plant-contract.md): a conformance test that takes the plant's launch command, and
# multi-process tests of the simulated plant with the observer (statics, motion, lockstep determinism).
# Each test runs in its own private network namespace (real udpm, nothing leaves it).
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)

add_library(cocarry_plant_testing STATIC plant_client.cpp)
target_include_directories(cocarry_plant_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cocarry_plant_testing PUBLIC cocarry_bus cocarry_launch PRIVATE cocarry_warnings)

foreach(tool conformance statics determinism)
  set(exe cocarry-plant-${tool})
  add_executable(${exe} ${tool}.cpp)
  target_link_libraries(${exe} PRIVATE cocarry_plant_testing cocarry_model CLI11::CLI11 cocarry_warnings)
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()

if(TARGET cocarry-plant AND TARGET cocarry-observer)
  set(_plant $<TARGET_FILE:cocarry-plant>)
  # The contract, against the simulated plant in both clock modes (a hardware bridge runs the same program with
  # its own --plant-cmd). --payload-check uses SIM_CONTROL, so it is for simulated plants only.
  # REALTIME (the shared lock of every real-time test, CocarryNetnsTest.cmake): the watchdog checks are on the
  # wall clock, in lockstep too (its lockstep timeout).
  cocarry_add_netns_test(plant.conformance_lockstep REALTIME
    COMMAND $<TARGET_FILE:cocarry-plant-conformance> --plant-cmd "${_plant} --clock lockstep" --payload-check
    TIMEOUT 60 LABELS plant multiproc)
  cocarry_add_netns_test(plant.conformance_realtime REALTIME
    COMMAND $<TARGET_FILE:cocarry-plant-conformance> --plant-cmd "${_plant} --clock realtime" --payload-check
    TIMEOUT 60 LABELS plant multiproc)
  # The test must catch a plant that breaks the contract: a watchdog of 200 ms instead of 50 ms. Both must hold: the
  # conformance program exits 1 (a failed check) and the failed check is watchdog_holds. (A PASS_REGULAR_EXPRESSION
  # alone made ctest ignore the exit status, and its wall-clock window of 150-299 ms broke on a busy machine.)
  cocarry_add_netns_test(plant.conformance_detects_slow_watchdog REALTIME
    COMMAND sh -c "$<TARGET_FILE:cocarry-plant-conformance> --plant-cmd '${_plant} --clock realtime --watchdog-s 0.2' >slow_watchdog.txt 2>&1; rc=$?; cat slow_watchdog.txt; echo \"conformance exit status $rc (want 1)\"; test $rc -eq 1 && grep -q '^\\[FAIL\\] watchdog_holds: holding from state seq' slow_watchdog.txt"
    TIMEOUT 60 LABELS plant multiproc)
  # Statics at the paper's q0: no load and 1 kg, torques within 1e-3 N m (the constraint solver's residual), the
  # observer's force within the bound that implies through its pseudoinverse (~1e-2 N); 3 kg at the tool needs
  # -46.5 N m on joint 2 (limit 40): expected saturation, reported by the plant.
  cocarry_add_netns_test(plant.statics_q0
    COMMAND $<TARGET_FILE:cocarry-plant-statics> --label q0 --payloads 0,1 --expect-saturation 3
    TIMEOUT 60 LABELS plant multiproc)
  # A pose where 0-5 kg at the tool stay within every joint's limit ([0,0,0,130,0,-90,0] deg: tool 0.44 m in
  # front of and 0.74 m above the arm base; 5 kg needs 31.2 N m on joints 2 and 4 (limit 40), 12.2 on joint 6
  # (limit 16); the folded [0,15,0,130,0,-40,0] would need 43.2 N m on joint 2 with 5 kg).
  cocarry_add_netns_test(plant.statics_reach
    COMMAND $<TARGET_FILE:cocarry-plant-statics> --label reach --pose-deg 0,0,0,130,0,-90,0 --payloads 0,1,3,5
    TIMEOUT 60 LABELS plant multiproc)
  # Observer during motion: RMS (and peak) error against ground truth vs the RMS (and peak) of the per-sample bound
  # of what a quasi-static observer omits (arm inertia, filter lag), 2 kg, joint sinusoid, same pose.
  cocarry_add_netns_test(plant.observer_motion
    COMMAND $<TARGET_FILE:cocarry-plant-statics> --label motion --pose-deg 0,0,0,130,0,-90,0 --motion
            --motion-payload 2
    TIMEOUT 60 LABELS plant multiproc)
  cocarry_add_netns_test(plant.lockstep_determinism
    COMMAND $<TARGET_FILE:cocarry-plant-determinism> --out-dir ${CMAKE_CURRENT_BINARY_DIR}
    TIMEOUT 60 LABELS plant multiproc)
endif()
