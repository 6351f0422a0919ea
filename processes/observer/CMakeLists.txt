add_executable(cocarry-observer main.cpp)
target_link_libraries(cocarry-observer PRIVATE cocarry_observer cocarry_bus cocarry_warnings)
set_target_properties(cocarry-observer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
