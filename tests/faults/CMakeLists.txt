# Fault injection and bad-input tests (see RELIABILITY.md): a junk injector, a probe that watches and drives the
# system and checks what it saw, a model-ingestion driver, and multi-process tests, each in its own private network
# namespace. Plus the fuzz corpus replay (fuzz/: the libFuzzer targets' entry points, run over every corpus file by a
# plain driver, so the normal gcc build exercises the corpus too).
include(${CMAKE_SOURCE_DIR}/tests/multiproc/CocarryNetnsTest.cmake)

foreach(tool junk fault-probe fault-models fault-logs)
  add_executable(cocarry-${tool} cocarry-${tool}.cpp)
  target_link_libraries(cocarry-${tool} PRIVATE cocarry_bus CLI11::CLI11 cocarry_warnings)
  target_include_directories(cocarry-${tool} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(cocarry-${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()

set(_F ${CMAKE_CURRENT_SOURCE_DIR})
set(_BIN ${CMAKE_BINARY_DIR}/bin)
# Tests that run a plant need the CPU: they never run at the same time as each other.
set(_rt_lock ${COCARRY_REALTIME_LOCK})  # CocarryNetnsTest.cmake: the lock of every real-time test

function(_fault_test name script timeout)
  cocarry_add_netns_test(NAME faults.${name} COMMAND ${_F}/${script} ${_BIN} ${ARGN} TIMEOUT ${timeout}
                         LABELS faults multiproc)
endfunction()

if(TARGET cocarry-plant AND TARGET cocarry-controller AND TARGET cocarry-observer)
  _fault_test(junk junk.sh 60)                          # junk on every channel, real-time plant, TRACK task
  _fault_test(stall_realtime stall.sh 60 realtime)      # SIGSTOP/SIGCONT of each process
  _fault_test(stall_lockstep stall.sh 60 lockstep)
  _fault_test(saturation saturation.sh 40)              # torque saturation / joint limit -> safe stop, object held
  _fault_test(model_ingest model_ingest.sh 40)          # GMM models over the bus: invalid refused, versions, burst
  _fault_test(bad_config bad_config.sh 60)              # bad scenario / CLI / config / URDF values refused
  _fault_test(ttl_refused ttl_refused.sh 40)            # traffic leaving the host needs --allow-network
  _fault_test(prefix_isolation prefix_isolation.sh 45)  # two robots, two prefixes, no crosstalk
  # Every test that runs a plant (real-time ones need their CPU on time; lockstep ones take all they can get).
  set_tests_properties(faults.junk faults.stall_realtime faults.stall_lockstep faults.prefix_isolation
                       faults.saturation faults.model_ingest PROPERTIES RESOURCE_LOCK "${_rt_lock}")
  # A NaN or negative link mass in the URDF: every process must refuse to start naming the link (common/model
  # validates the arm links' inertials since this test found that it did not).
  _fault_test(bad_urdf_mass bad_urdf_mass.sh 90)
  if(TARGET cocarry-launch)
    _fault_test(kill_restart kill_restart.sh 60)        # kill -9 of each process, restarted by cocarry-launch
    set_tests_properties(faults.kill_restart PROPERTIES RESOURCE_LOCK "${_rt_lock}")
  endif()
endif()
if(TARGET cocarry-learner)
  _fault_test(learner_bad_logs learner_bad_logs.sh 60)  # truncated / corrupted / empty / foreign logs
endif()

# ---- fuzz corpus replay (gcc, every build) -------------------------------------------------------------------
include(${CMAKE_SOURCE_DIR}/fuzz/FuzzTargets.cmake)
foreach(target ${COCARRY_FUZZ_TARGETS})
  if(COCARRY_FUZZ_TARGET_OK_${target})
    add_executable(replay_${target} ${CMAKE_SOURCE_DIR}/fuzz/replay_main.cpp ${COCARRY_FUZZ_SOURCES_${target}})
    target_link_libraries(replay_${target} PRIVATE ${COCARRY_FUZZ_LIBS_${target}} cocarry_warnings)
    target_include_directories(replay_${target} PRIVATE ${CMAKE_SOURCE_DIR}/fuzz ${_F})
    add_test(NAME fuzz.replay.${target}
             COMMAND replay_${target} ${CMAKE_SOURCE_DIR}/fuzz/corpus/${target})
    set_tests_properties(fuzz.replay.${target} PROPERTIES TIMEOUT 120 LABELS "fuzz")
  endif()
endforeach()
# Writes the seed corpus (valid messages of every type and the nasty cases) into fuzz/corpus/ (run by hand).
add_executable(cocarry-fuzz-seed ${CMAKE_SOURCE_DIR}/fuzz/seed_corpus.cpp)
target_link_libraries(cocarry-fuzz-seed PRIVATE cocarry_bus cocarry_warnings)
target_include_directories(cocarry-fuzz-seed PRIVATE ${_F})
set_target_properties(cocarry-fuzz-seed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
