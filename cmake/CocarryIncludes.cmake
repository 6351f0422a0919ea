# The project's include tree: every project header is included with the "cocarry/" prefix,
#   #include "cocarry/model/robot_model.hpp"          common/model/robot_model.hpp
#   #include "cocarry/sim/plant.hpp"                  sim/src/plant.hpp
#   #include "cocarry/processes/controller/..."       processes/controller/...
#   #include "cocarry/tools/pipeline/..."             tools/pipeline/...
# The tree is made of symbolic links in the build folder (<build>/include/cocarry/...), so the sources stay where
# they are and no header exists twice. Targets get it through the INTERFACE library cocarry_include. The LCM types'
# generated headers keep their own root (lcmtypes/CMakeLists.txt) and are included as "cocarry/<type>.hpp" too:
# their package is cocarry. tools/dev/prefix-includes.py rewrites unprefixed includes to this form.
include_guard(GLOBAL)

set(COCARRY_INCLUDE_ROOT "${CMAKE_BINARY_DIR}/include")
set(_cocarry_tree "${COCARRY_INCLUDE_ROOT}/cocarry")
file(MAKE_DIRECTORY "${_cocarry_tree}")

function(_cocarry_link_tree name target)
  set(_link "${_cocarry_tree}/${name}")
  if(IS_SYMLINK "${_link}")
    file(READ_SYMLINK "${_link}" _old)
    if(_old STREQUAL target)
      return()
    endif()
    file(REMOVE "${_link}")
  endif()
  file(CREATE_LINK "${target}" "${_link}" SYMBOLIC)
endfunction()

file(GLOB _common_libs LIST_DIRECTORIES true "${CMAKE_SOURCE_DIR}/common/*")
foreach(_lib ${_common_libs})
  if(IS_DIRECTORY "${_lib}")
    get_filename_component(_name "${_lib}" NAME)
    _cocarry_link_tree(${_name} "${_lib}")
  endif()
endforeach()
_cocarry_link_tree(sim "${CMAKE_SOURCE_DIR}/sim/src")
_cocarry_link_tree(processes "${CMAKE_SOURCE_DIR}/processes")
_cocarry_link_tree(tools "${CMAKE_SOURCE_DIR}/tools")

add_library(cocarry_include INTERFACE)
target_include_directories(cocarry_include INTERFACE "${COCARRY_INCLUDE_ROOT}")
