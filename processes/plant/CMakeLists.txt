# The plant node (a library, unit-tested without processes) and its thin main.
add_library(cocarry_plant_node STATIC plant_node.cpp)
target_link_libraries(cocarry_plant_node PUBLIC cocarry_include)
target_link_libraries(cocarry_plant_node PUBLIC cocarry_sim cocarry_bus PRIVATE cocarry_warnings)

add_executable(cocarry-plant main.cpp)
target_link_libraries(cocarry-plant PRIVATE cocarry_plant_node cocarry_warnings)
set_target_properties(cocarry-plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
