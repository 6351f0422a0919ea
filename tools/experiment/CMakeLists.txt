add_library(cocarry_experiment STATIC force_capability.cpp)
target_link_libraries(cocarry_experiment PUBLIC cocarry_include)
target_link_libraries(cocarry_experiment PUBLIC cocarry_session cocarry_model PRIVATE cocarry_sim nlohmann_json::nlohmann_json
                                                                                      cocarry_warnings)
target_compile_definitions(cocarry_experiment PRIVATE COCARRY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_executable(cocarry-experiment main.cpp)
target_link_libraries(cocarry-experiment PRIVATE cocarry_experiment cocarry_warnings)
set_target_properties(cocarry-experiment PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
