# Generates C++ headers (namespace cocarry) and a Java jar (for lcm-spy) from every .lcm file.
file(GLOB COCARRY_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
find_program(LCM_GEN lcm-gen REQUIRED)

set(LCM_CPP_DIR ${CMAKE_CURRENT_BINARY_DIR}/cpp)
set(LCM_JAVA_DIR ${CMAKE_CURRENT_BINARY_DIR}/java)
set(cpp_headers "")
set(java_sources "")
foreach(lcm_file ${COCARRY_LCM_FILES})
  get_filename_component(type_name ${lcm_file} NAME_WE)
  list(APPEND cpp_headers ${LCM_CPP_DIR}/cocarry/${type_name}.hpp)
  list(APPEND java_sources ${LCM_JAVA_DIR}/cocarry/${type_name}.java)
endforeach()

add_custom_command(
  OUTPUT ${cpp_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_CPP_DIR}
  COMMAND ${LCM_GEN} -x --cpp-std c++11 --cpp-hpath ${LCM_CPP_DIR} ${COCARRY_LCM_FILES}
  DEPENDS ${COCARRY_LCM_FILES}
  COMMENT "lcm-gen: C++ headers")
add_custom_target(cocarry_lcmtypes_cpp DEPENDS ${cpp_headers})

# The generated headers alone, for the constants of the messages (util/vocabulary.hpp) in libraries off the bus:
# their only LCM dependency is the header-only lcm_coretypes.h.
add_library(cocarry_lcmtypes_headers INTERFACE)
add_dependencies(cocarry_lcmtypes_headers cocarry_lcmtypes_cpp)
target_include_directories(cocarry_lcmtypes_headers SYSTEM INTERFACE ${LCM_CPP_DIR} ${LCM_INCLUDE_DIRS})

add_library(cocarry_lcmtypes INTERFACE)
add_dependencies(cocarry_lcmtypes cocarry_lcmtypes_cpp)
target_link_libraries(cocarry_lcmtypes INTERFACE cocarry_lcmtypes_headers PkgConfig::LCM)

# Java jar for lcm-spy.
execute_process(COMMAND pkg-config --variable=classpath lcm-java
                OUTPUT_VARIABLE LCM_JAR OUTPUT_STRIP_TRAILING_WHITESPACE)
if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND EXISTS "${LCM_JAR}")
  set(TYPES_JAR ${CMAKE_BINARY_DIR}/cocarry_types.jar)
  add_custom_command(
    OUTPUT ${TYPES_JAR}
    COMMAND ${CMAKE_COMMAND} -E remove_directory ${LCM_JAVA_DIR}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_JAVA_DIR}/classes
    COMMAND ${LCM_GEN} -j --jpath ${LCM_JAVA_DIR} ${COCARRY_LCM_FILES}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${LCM_JAVA_DIR}/classes ${java_sources}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${TYPES_JAR} -C ${LCM_JAVA_DIR}/classes .
    DEPENDS ${COCARRY_LCM_FILES}
    COMMENT "lcm-gen + javac: cocarry_types.jar for lcm-spy")
  add_custom_target(cocarry_types_jar ALL DEPENDS ${TYPES_JAR})
else()
  message(WARNING "javac/jar or lcm.jar not found: cocarry_types.jar (for lcm-spy) will not be built")
endif()
