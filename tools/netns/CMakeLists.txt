# cocarry-netns: a script, copied into the build tree's bin dir next to the binaries.
configure_file(cocarry-netns ${CMAKE_BINARY_DIR}/bin/cocarry-netns COPYONLY)
install(PROGRAMS cocarry-netns DESTINATION bin)
