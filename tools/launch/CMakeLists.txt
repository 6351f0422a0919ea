# cocarry-launch: a thin main over the process-group library (no LCM in the library).
add_library(cocarry_launch STATIC process_group.cpp launch_file.cpp supervisor.cpp cpu_lease.cpp)
target_link_libraries(cocarry_launch PUBLIC cocarry_include)
target_link_libraries(cocarry_launch PUBLIC cocarry_util PRIVATE yaml-cpp cocarry_warnings)

add_executable(cocarry-launch main.cpp)
target_link_libraries(cocarry-launch PRIVATE cocarry_launch cocarry_bus CLI11::CLI11 cocarry_warnings)
set_target_properties(cocarry-launch PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS cocarry-launch RUNTIME DESTINATION bin)
