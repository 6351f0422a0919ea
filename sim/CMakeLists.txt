if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/CMakeLists.txt AND NOT "sim" IN_LIST COCARRY_SKIP_DIRS)
  add_subdirectory(src)
endif()
