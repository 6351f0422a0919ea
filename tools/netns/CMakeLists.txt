# cocarry-netns, cocarry-twohost: scripts, copied into the build tree's bin dir next to the binaries.
configure_file(cocarry-netns ${CMAKE_BINARY_DIR}/bin/cocarry-netns COPYONLY)
configure_file(cocarry-twohost ${CMAKE_BINARY_DIR}/bin/cocarry-twohost COPYONLY)
install(PROGRAMS cocarry-netns cocarry-twohost DESTINATION bin)

# cocarry-linkem: the link emulator cocarry-twohost puts between the two hosts (this kernel has no sch_netem).
add_library(cocarry_link_model STATIC link_model.cpp)
target_link_libraries(cocarry_link_model PUBLIC cocarry_include)
target_link_libraries(cocarry_link_model PRIVATE cocarry_warnings)
add_executable(cocarry-linkem linkem.cpp)
target_link_libraries(cocarry-linkem PRIVATE cocarry_link_model CLI11::CLI11 cocarry_warnings)
set_target_properties(cocarry-linkem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
install(TARGETS cocarry-linkem RUNTIME DESTINATION bin)
