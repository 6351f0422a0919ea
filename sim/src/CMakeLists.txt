# cocarry_sim: the Bullet (Featherstone) plant of the WMM, the simulated people and the scenario file.
# No LCM here: the bus process wraps this library. Bullet stays a private, SYSTEM dependency (pimpl).
add_library(cocarry_sim STATIC
  inertia.cpp
  people.cpp
  plant.cpp
  plant_model_builder.cpp
  plant_people.cpp
  plant_sensors.cpp
  scenario.cpp)
target_link_libraries(cocarry_sim PUBLIC cocarry_include)
target_include_directories(cocarry_sim SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_libraries(cocarry_sim
  PUBLIC cocarry_model cocarry_util Eigen3::Eigen
  PRIVATE BulletDynamics BulletCollision LinearMath urdfdom::urdfdom_model yaml-cpp cocarry_warnings)
set_target_properties(cocarry_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
