# cocarry-spy: lcm-spy with the project's types jar; a script configured with the jar's path, into build/bin
# (configure_file keeps the source's executable bit).
set(COCARRY_TYPES_JAR ${CMAKE_BINARY_DIR}/cocarry_types.jar)
configure_file(cocarry-spy.in ${CMAKE_BINARY_DIR}/bin/cocarry-spy @ONLY)
