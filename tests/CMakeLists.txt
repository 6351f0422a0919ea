# One sub-folder per area, each with its own CMakeLists.txt.
# COCARRY_SKIP_DIRS (a CMake list, -DCOCARRY_SKIP_DIRS=pipeline;faults) leaves folders out on purpose: a user's
# choice, said at configure time, and never silent: CMake prints what is left out, and tools/run-tests.sh with CI set
# fails because the tests of tests/expected-tests.txt are missing.
file(GLOB _subdirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _subdirs)
foreach(sub ${_subdirs})
  get_filename_component(_name ${sub} NAME)
  if(IS_DIRECTORY ${sub} AND EXISTS ${sub}/CMakeLists.txt)
    if(_name IN_LIST COCARRY_SKIP_DIRS)
      message(WARNING "COCARRY_SKIP_DIRS: the tests of tests/${_name} are left out of this build")
    else()
      add_subdirectory(${sub})
    endif()
  endif()
endforeach()
