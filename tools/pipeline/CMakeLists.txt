add_executable(cocarry-run main.cpp pipeline.cpp stages.cpp process_runner.cpp partner_suite.cpp goal_set.cpp)
# ${CMAKE_SOURCE_DIR}/processes: the logger library's CSV export as "logger/csv_export.hpp".
target_link_libraries(cocarry-run PRIVATE cocarry_include)
target_link_libraries(cocarry-run PRIVATE cocarry_session cocarry_control cocarry_experiment cocarry_sim cocarry_logger nlohmann_json::nlohmann_json yaml-cpp cocarry_warnings)
target_compile_definitions(cocarry-run PRIVATE COCARRY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(cocarry-run PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
