add_executable(test_sim
  test_inertia.cpp
  test_people.cpp
  test_scenario.cpp
  test_plant.cpp
  test_plant_contact.cpp
  test_partner.cpp)
target_link_libraries(test_sim PRIVATE cocarry_sim cocarry_model GTest::gtest_main cocarry_warnings)
include(GoogleTest)
gtest_discover_tests(test_sim DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
