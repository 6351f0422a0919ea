# Learning-from-demonstration tests (common/lfd): synthetic demonstrations (segmentation, training, reproduction
# errors). The synthetic demonstrations are a library, also used by the learner's log-loader tests (tests/processes).
add_library(cocarry_lfd_synthetic STATIC synthetic.cpp)
target_include_directories(cocarry_lfd_synthetic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cocarry_lfd_synthetic PUBLIC cocarry_lfd PRIVATE cocarry_warnings)

add_executable(test_lfd test_segmentation.cpp test_segmentation_paths.cpp test_training.cpp
  test_anomaly_calibration.cpp test_tp_training.cpp)
target_link_libraries(test_lfd PRIVATE cocarry_lfd_synthetic cocarry_control GTest::gtest_main cocarry_warnings)
target_compile_definitions(test_lfd PRIVATE COCARRY_HAVE_CONTROL=1 COCARRY_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}")
include(GoogleTest)
gtest_discover_tests(test_lfd TEST_PREFIX "lfd." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
