add_executable(test_learning
  test_csv.cpp test_gmm.cpp test_gmm_paths.cpp test_gmr.cpp test_stiffness.cpp test_model_io.cpp test_metrics.cpp
  test_anomaly.cpp test_tpgmm.cpp)
target_link_libraries(test_learning PRIVATE cocarry_learning GTest::gtest_main cocarry_warnings)
target_compile_definitions(test_learning PRIVATE COCARRY_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}")
include(GoogleTest)
gtest_discover_tests(test_learning DISCOVERY_TIMEOUT 60)

# Allocation-free queries: the learning sources rebuilt with EIGEN_RUNTIME_NO_MALLOC for this binary only,
# so Eigen aborts on any heap allocation while Eigen::internal::set_is_malloc_allowed(false) is in effect.
add_executable(test_learning_nomalloc test_nomalloc.cpp ${COCARRY_LEARNING_SOURCES})
target_link_libraries(test_learning_nomalloc PRIVATE cocarry_include)
target_compile_definitions(test_learning_nomalloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# Eigen reports a forbidden allocation through eigen_assert: keep assertions on in every build type.
target_compile_options(test_learning_nomalloc PRIVATE -UNDEBUG -fopenmp-simd -fno-trapping-math)
target_link_libraries(test_learning_nomalloc PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json cocarry_util Threads::Threads
  GTest::gtest_main cocarry_warnings)
gtest_discover_tests(test_learning_nomalloc DISCOVERY_TIMEOUT 60)

# Comparison against scikit-learn's GaussianMixture (Debian's python3 with sklearn).
if(EXISTS /usr/bin/python3)
  add_test(NAME learning.compare_sklearn
    COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/compare_sklearn.py $<TARGET_FILE:cocarry-gmm>)
  set_tests_properties(learning.compare_sklearn PROPERTIES TIMEOUT 120)
endif()
