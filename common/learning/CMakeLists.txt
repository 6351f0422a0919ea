# cocarry_learning: GMM/EM, k-means, GMR, stiffness estimation, metrics, model files, CSV reading.
# Pure C++ + Eigen + nlohmann_json (no LCM).
set(COCARRY_LEARNING_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/csv.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/kmeans.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gmm.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gmm_kernels.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/parallel_for.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gmr.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/stiffness.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/metrics.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/model_io.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/anomaly.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tpgmm.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/tp_carry_gmr.cpp)
# Exported so a test can rebuild the sources with EIGEN_RUNTIME_NO_MALLOC (allocation-free query check).
set(COCARRY_LEARNING_SOURCES ${COCARRY_LEARNING_SOURCES} CACHE INTERNAL "cocarry_learning sources")

add_library(cocarry_learning STATIC ${COCARRY_LEARNING_SOURCES})
target_link_libraries(cocarry_learning PUBLIC cocarry_include)
target_link_libraries(cocarry_learning
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json cocarry_util Threads::Threads
  PRIVATE cocarry_warnings)
# -fopenmp-simd: honour `#pragma omp simd` on the E-step row loops (no OpenMP runtime involved).
# -fno-trapping-math: lets the vectoriser turn the selects of the E-step's exp and k-means' nearest-centre kernels into
# blends (with trapping math GCC keeps a branch for a compare that could raise an FP exception). No value changes:
# nothing here reads FP exception flags.
target_compile_options(cocarry_learning PRIVATE -fopenmp-simd -fno-trapping-math $<$<CONFIG:Release>:-O3>)
set_target_properties(cocarry_learning PROPERTIES POSITION_INDEPENDENT_CODE ON)
