# One sub-folder per area, each with its own CMakeLists.txt; every one is built (no folder is left out).
cocarry_add_subdirectories()
