# cocarry-bench-loop: closed-loop speed over udpm (lockstep ticks/s and real-time factor; real-time rate, jitter
# and state -> command latency). Not a test: build it, then `cmake --build <build> --target bench-loop`
# (or bench/loop/run-bench-loop.sh <build>/bin), which runs it inside a private network namespace.
if(TARGET cocarry_session AND TARGET cocarry_sim)
  add_executable(cocarry-bench-loop bench_loop.cpp)
  target_link_libraries(cocarry-bench-loop PRIVATE cocarry_session cocarry_sim cocarry_bus nlohmann_json::nlohmann_json
                        CLI11::CLI11 cocarry_warnings)
  set_target_properties(cocarry-bench-loop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  set(_deps cocarry-bench-loop)
  foreach(t cocarry-plant cocarry-observer cocarry-controller)
    if(TARGET ${t})
      list(APPEND _deps ${t})
    endif()
  endforeach()
  add_custom_target(bench-loop
    COMMAND ${CMAKE_SOURCE_DIR}/tools/netns/cocarry-netns --fresh -- $<TARGET_FILE:cocarry-bench-loop>
            --out ${CMAKE_BINARY_DIR}/bench_loop.json
    DEPENDS ${_deps}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    COMMENT "cocarry-bench-loop (results in ${CMAKE_BINARY_DIR}/bench_loop.json)"
    USES_TERMINAL)
endif()
