# libFuzzer targets (configure with clang: -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang
# -DCOCARRY_BUILD_FUZZERS=ON). Each target is fuzz/fuzz_<name>.cpp; its corpus is fuzz/corpus/<name>/ (kept in the
# repository, replayed by every build through tests/faults: fuzz.replay.<name>). Here, in addition:
#   fuzz_<name>            the libFuzzer binary (ASan + UBSan + libFuzzer)
#   ctest fuzz.run.<name>  a short bounded run (-runs, -max_total_time) starting from the corpus; new inputs go to a
#                          scratch folder in the build tree, never into the repository.
# The project libraries the targets exercise are compiled with coverage instrumentation and the sanitizers in this
# build (so libFuzzer sees their branches); every executable that links them gets the sanitizer runtimes.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "COCARRY_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "-DCMAKE_C_COMPILER=clang (Debian: clang, libclang-rt-14-dev)")
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/FuzzTargets.cmake)

set(COCARRY_FUZZ_SANITIZERS "address,undefined" CACHE STRING "sanitizers of the fuzz build")
set(COCARRY_FUZZ_RUNS 20000 CACHE STRING "fuzz.run.* tests: -runs")
set(COCARRY_FUZZ_MAX_TIME 20 CACHE STRING "fuzz.run.* tests: -max_total_time [s]")
set(_san -fsanitize=${COCARRY_FUZZ_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)

# Instrument the libraries under test (they are built by the rest of the project; their consumers link the runtimes).
foreach(lib cocarry_bus cocarry_learning cocarry_control cocarry_sim cocarry_util cocarry_model)
  if(TARGET ${lib})
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${_san})
    target_link_options(${lib} INTERFACE -fsanitize=${COCARRY_FUZZ_SANITIZERS})
  endif()
endforeach()

foreach(t ${COCARRY_FUZZ_TARGETS})
  if(NOT COCARRY_FUZZ_TARGET_OK_${t})
    message(STATUS "fuzz: ${t} skipped (needs ${COCARRY_FUZZ_LIBS_${t}})")
    continue()
  endif()
  add_executable(fuzz_${t} ${COCARRY_FUZZ_SOURCES_${t}})
  target_link_libraries(fuzz_${t} PRIVATE ${COCARRY_FUZZ_LIBS_${t}} cocarry_warnings)
  target_include_directories(fuzz_${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests/faults)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer ${_san})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer ${_san})
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  add_test(NAME fuzz.run.${t}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${t}>
                   ${CMAKE_CURRENT_BINARY_DIR}/scratch/${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
                   -runs=${COCARRY_FUZZ_RUNS} -max_total_time=${COCARRY_FUZZ_MAX_TIME})
  set_tests_properties(fuzz.run.${t} PROPERTIES TIMEOUT 180 LABELS "fuzz")
endforeach()
