# cocarry-viewer: the Foxglove-protocol server library (no bus, no transport: unit-tested directly), its civetweb
# transport, the bus node, the log player, a thin main, and the page with its npm assets (pinned by
# web/package-lock.json, installed by `npm ci` at build time, copied into the build's web folder: no CDN).
# Debian's civetweb CMake package also names the civetweb server binary (another package), so it fails when only
# libcivetweb-dev is installed: the library and header directly.
find_library(CIVETWEB_LIBRARY civetweb REQUIRED)
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_program(NODE_EXECUTABLE node REQUIRED)
find_program(NPM_EXECUTABLE npm REQUIRED)

# JSON Schemas and JSON encoders of every .lcm type, generated at build time.
file(GLOB VIEWER_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/lcmtypes/*.lcm)
# In the include tree (cmake/CocarryIncludes.cmake): included as "cocarry/generated/lcm_json.hpp".
set(VIEWER_GEN_DIR ${COCARRY_INCLUDE_ROOT}/cocarry/generated)
add_custom_command(
  OUTPUT ${VIEWER_GEN_DIR}/lcm_json.hpp
  COMMAND ${NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_lcm_json.js ${VIEWER_GEN_DIR}/lcm_json.hpp ${VIEWER_LCM_FILES}
  DEPENDS ${VIEWER_LCM_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/gen_lcm_json.js
  COMMENT "viewer: JSON Schemas and encoders from lcmtypes/*.lcm")
add_custom_target(cocarry_viewer_gen DEPENDS ${VIEWER_GEN_DIR}/lcm_json.hpp)

add_library(cocarry_viewer_core STATIC foxglove.cpp hub.cpp robot_frames.cpp scene.cpp channels.cpp viewer_core.cpp)
add_dependencies(cocarry_viewer_core cocarry_viewer_gen)
target_link_libraries(cocarry_viewer_core PUBLIC cocarry_include)
target_link_libraries(cocarry_viewer_core
  PUBLIC cocarry_model cocarry_lcmtypes_headers nlohmann_json::nlohmann_json Threads::Threads urdfdom::urdfdom_model
  PRIVATE cocarry_warnings)

add_library(cocarry_viewer_node STATIC viewer_node.cpp log_player.cpp web_server.cpp netns.cpp)
target_link_libraries(cocarry_viewer_node PUBLIC cocarry_include)
target_include_directories(cocarry_viewer_node PRIVATE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(cocarry_viewer_node PUBLIC cocarry_viewer_core cocarry_bus ${CIVETWEB_LIBRARY} PRIVATE cocarry_warnings)

# The page: index.html + viewer.js from here, three.js / urdf-loader / uPlot from node_modules.
set(VIEWER_WEB_SRC ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(VIEWER_WEB_DIR ${CMAKE_BINARY_DIR}/web)
set(VIEWER_NODE_MODULES ${CMAKE_CURRENT_BINARY_DIR}/npm/node_modules)
set(VIEWER_NPM_STAMP ${CMAKE_CURRENT_BINARY_DIR}/npm/.installed)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/npm)
add_custom_command(
  OUTPUT ${VIEWER_NPM_STAMP}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/npm
  COMMAND ${CMAKE_COMMAND} -E copy ${VIEWER_WEB_SRC}/package.json ${VIEWER_WEB_SRC}/package-lock.json
          ${CMAKE_CURRENT_BINARY_DIR}/npm/
  COMMAND ${NPM_EXECUTABLE} ci --prefer-offline --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${VIEWER_NPM_STAMP}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/npm
  DEPENDS ${VIEWER_WEB_SRC}/package.json ${VIEWER_WEB_SRC}/package-lock.json
  COMMENT "viewer: npm ci (three, urdf-loader, uPlot, ws, @foxglove/ws-protocol; pinned by package-lock.json)")
set(VIEWER_VENDOR_FILES
  three/build/three.module.js three/build/three.core.js
  three/examples/jsm/controls/OrbitControls.js
  three/examples/jsm/loaders/STLLoader.js three/examples/jsm/loaders/ColladaLoader.js
  three/examples/jsm/loaders/TGALoader.js
  urdf-loader/src/URDFLoader.js urdf-loader/src/URDFClasses.js
  uplot/dist/uPlot.esm.js uplot/dist/uPlot.min.css)
set(VIEWER_PAGE_FILES index.html viewer.js scene.js)
set(VIEWER_WEB_STAMP ${VIEWER_WEB_DIR}/.copied)
set(copy_cmds "")
foreach(f ${VIEWER_VENDOR_FILES})
  get_filename_component(d ${f} DIRECTORY)
  list(APPEND copy_cmds COMMAND ${CMAKE_COMMAND} -E make_directory ${VIEWER_WEB_DIR}/vendor/${d}
       COMMAND ${CMAKE_COMMAND} -E copy ${VIEWER_NODE_MODULES}/${f} ${VIEWER_WEB_DIR}/vendor/${f})
endforeach()
list(APPEND copy_cmds COMMAND ${CMAKE_COMMAND} -E copy_directory
     ${VIEWER_NODE_MODULES}/three/examples/jsm/loaders/collada ${VIEWER_WEB_DIR}/vendor/three/examples/jsm/loaders/collada)
set(page_deps "")
foreach(f ${VIEWER_PAGE_FILES})
  list(APPEND copy_cmds COMMAND ${CMAKE_COMMAND} -E copy ${VIEWER_WEB_SRC}/${f} ${VIEWER_WEB_DIR}/${f})
  list(APPEND page_deps ${VIEWER_WEB_SRC}/${f})
endforeach()
add_custom_command(
  OUTPUT ${VIEWER_WEB_STAMP}
  ${copy_cmds}
  COMMAND ${CMAKE_COMMAND} -E touch ${VIEWER_WEB_STAMP}
  DEPENDS ${VIEWER_NPM_STAMP} ${page_deps}
  COMMENT "viewer: the page and its vendor files into ${VIEWER_WEB_DIR}")
add_custom_target(cocarry_viewer_web ALL DEPENDS ${VIEWER_WEB_STAMP})
# For the node test clients (tests/viewer): where `ws` and @foxglove/ws-protocol are installed.
set(COCARRY_VIEWER_NODE_MODULES ${VIEWER_NODE_MODULES} CACHE INTERNAL "npm modules of the viewer")

add_executable(cocarry-viewer main.cpp)
target_compile_definitions(cocarry-viewer PRIVATE COCARRY_VIEWER_WEB_ROOT="${VIEWER_WEB_DIR}")
target_link_libraries(cocarry-viewer PRIVATE cocarry_viewer_node cocarry_warnings)
add_dependencies(cocarry-viewer cocarry_viewer_web)
set_target_properties(cocarry-viewer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
