# Helpers shared by the project's CMakeLists.

# Adds every sub-folder of the current folder that has a CMakeLists.txt, in name order. Nothing is left out: a
# library's or a test folder's presence never depends on the machine or a cache variable.
function(cocarry_add_subdirectories)
  file(GLOB _subdirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT _subdirs)
  foreach(_sub ${_subdirs})
    if(IS_DIRECTORY ${_sub} AND EXISTS ${_sub}/CMakeLists.txt)
      add_subdirectory(${_sub})
    endif()
  endforeach()
endfunction()
