# The end-effector wrench observer (common/observer).
add_executable(test_observer test_observer.cpp)
target_include_directories(test_observer PRIVATE ${CMAKE_SOURCE_DIR}/tests/model)
target_link_libraries(test_observer PRIVATE cocarry_observer GTest::gtest_main cocarry_warnings)
include(GoogleTest)
gtest_discover_tests(test_observer)
