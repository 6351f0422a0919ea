# cocarry-logger: a thin main over the recorder / log reader / CSV export library.
add_library(cocarry_logger STATIC recorder.cpp record_node.cpp multicast_source.cpp log_reader.cpp csv_export.cpp)
target_link_libraries(cocarry_logger PUBLIC cocarry_include)
target_link_libraries(cocarry_logger PUBLIC cocarry_bus cocarry_util PRIVATE cocarry_warnings)

add_executable(cocarry-logger main.cpp)
target_link_libraries(cocarry-logger PRIVATE cocarry_logger CLI11::CLI11 cocarry_warnings)
set_target_properties(cocarry-logger PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS cocarry-logger RUNTIME DESTINATION bin)
