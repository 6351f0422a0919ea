# common/: the maths and the bus glue. Each concept is its own library; LCM is only in bus/.
foreach(sub util model learning lfd observer control bus)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt AND NOT sub IN_LIST COCARRY_SKIP_DIRS)
    add_subdirectory(${sub})
  endif()
endforeach()
