add_executable(cocarry-plant main.cpp plant_node.cpp)
target_link_libraries(cocarry-plant PRIVATE cocarry_sim cocarry_bus cocarry_warnings)
set_target_properties(cocarry-plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
