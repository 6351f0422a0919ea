# The fuzz targets: each is one LLVMFuzzerTestOneInput in fuzz/fuzz_<name>.cpp. Included by fuzz/CMakeLists.txt
# (libFuzzer binaries, clang only) and by tests/faults/CMakeLists.txt (the corpus replay driver, every build).
#   COCARRY_FUZZ_TARGETS             the names
#   COCARRY_FUZZ_SOURCES_<name>      the target's source
#   COCARRY_FUZZ_LIBS_<name>         the project libraries it links
#   COCARRY_FUZZ_TARGET_OK_<name>    TRUE if those libraries exist in this build
set(_fz ${CMAKE_SOURCE_DIR}/fuzz)
set(COCARRY_FUZZ_TARGETS bus_decode gmm_model model_json scenario)
set(COCARRY_FUZZ_SOURCES_bus_decode ${_fz}/fuzz_bus_decode.cpp)
set(COCARRY_FUZZ_LIBS_bus_decode cocarry_bus)
set(COCARRY_FUZZ_SOURCES_gmm_model ${_fz}/fuzz_gmm_model.cpp)
set(COCARRY_FUZZ_LIBS_gmm_model cocarry_bus cocarry_control cocarry_learning)
set(COCARRY_FUZZ_SOURCES_model_json ${_fz}/fuzz_model_json.cpp)
set(COCARRY_FUZZ_LIBS_model_json cocarry_learning)
set(COCARRY_FUZZ_SOURCES_scenario ${_fz}/fuzz_scenario.cpp)
set(COCARRY_FUZZ_LIBS_scenario cocarry_sim)
foreach(t ${COCARRY_FUZZ_TARGETS})
  set(COCARRY_FUZZ_TARGET_OK_${t} TRUE)
  foreach(lib ${COCARRY_FUZZ_LIBS_${t}})
    if(NOT TARGET ${lib})
      set(COCARRY_FUZZ_TARGET_OK_${t} FALSE)
    endif()
  endforeach()
endforeach()
# gmm_model needs the learning half of the bus library (gmm_convert.cpp).
if(NOT TARGET cocarry_learning)
  set(COCARRY_FUZZ_TARGET_OK_gmm_model FALSE)
endif()
