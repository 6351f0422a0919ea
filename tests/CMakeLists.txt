# One sub-folder per area, each with its own CMakeLists.txt; every one is built (no folder is left out).
# The tests' own code (test cases, drivers, fault tools) at -O1 where the build optimises (the last -O wins): the
# libraries under test keep the project's flags, and no test is timed (performance is bench/'s), while the test files
# compile 25-47 % faster (test_guarded_decode.cpp 11.7 -> 6.2 s, test_viewer.cpp 12.1 -> 8.9 s): the 89 objects
# here (about half of a clean build's) in 205 s instead of 257 s at -j2 (the clean build: 563 s).
if(CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$")
  add_compile_options(-O1)
endif()
cocarry_add_subdirectories()
