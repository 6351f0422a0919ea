# One sub-folder per area, each with its own CMakeLists.txt.
file(GLOB _subdirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _subdirs)
foreach(sub ${_subdirs})
  get_filename_component(_name ${sub} NAME)
  if(IS_DIRECTORY ${sub} AND EXISTS ${sub}/CMakeLists.txt AND NOT _name IN_LIST COCARRY_SKIP_DIRS)
    add_subdirectory(${sub})
  endif()
endforeach()
