# One sub-folder per area, each with its own CMakeLists.txt.
cocarry_add_subdirectories()
