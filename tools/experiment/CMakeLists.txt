add_executable(cocarry-experiment main.cpp force_capability.cpp)
target_link_libraries(cocarry-experiment PRIVATE cocarry_session cocarry_model nlohmann_json::nlohmann_json cocarry_warnings)
target_compile_definitions(cocarry-experiment PRIVATE COCARRY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(cocarry-experiment PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
